use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::CellList;
use crate::math::{Real, Vec2, min_image};
use crate::pile::{Disk, Init, Scene};

/// The floor: L fixed disks of diameter sigma0 centred at
/// $x = (k + 1/2)\sigma_0$, $y = 0$ (PHYSICS.md § The pile).
pub fn floor_disks(width: u32) -> Vec<Disk> {
    (0..width)
        .map(|k| Disk {
            x: k as Real + 0.5,
            y: 0.0,
            radius: 0.5,
            mass: 1.0,
        })
        .collect()
}

/// Mobile disks at the start of settling, zero velocity implied.
///
/// Diameters are uniform in $[0.9, 1.0]\sigma_0$ and masses $m_0 d^2$, drawn
/// from ChaCha8 seeded with `scene.seed` (portable across platforms).
/// - [`Init::Lattice`]: rows of L sites with spacing sigma0, alternate rows
///   shifted by sigma0/2, row spacing $\sqrt 3/2$; row 0 sits in the
///   hollows of the floor at $y = \sqrt3/2$, so no pair overlaps.
/// - [`Init::Random`]: uniform positions in a box of width L above the
///   floor whose height gives area fraction 0.6, then overlaps removed by
///   a soft-repulsion relaxation without gravity (random sequential
///   addition would jam near 0.55).
pub fn initial_disks(scene: &Scene) -> Vec<Disk> {
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let width = scene.width as Real;
    let mut disks: Vec<Disk> = (0..scene.n)
        .map(|_| {
            let d = 0.9 + 0.1 * rng.random::<Real>();
            Disk {
                x: 0.0,
                y: 0.0,
                radius: 0.5 * d,
                mass: d * d,
            }
        })
        .collect();
    match scene.init {
        Init::Lattice => {
            let per_row = scene.width as usize;
            let dy = 0.75f64.sqrt();
            for (k, d) in disks.iter_mut().enumerate() {
                let (row, col) = (k / per_row, k % per_row);
                let shift = if row % 2 == 0 { 0.0 } else { 0.5 };
                d.x = col as Real + shift;
                d.y = (row + 1) as Real * dy;
            }
        }
        Init::Random => {
            let area: Real = disks
                .iter()
                .map(|d| std::f64::consts::PI * d.radius * d.radius)
                .sum();
            let height = area / (0.6 * width);
            let y0 = 1.0;
            for d in disks.iter_mut() {
                d.x = rng.random::<Real>() * width;
                d.y = y0 + rng.random::<Real>() * height;
            }
            remove_overlaps(&mut disks, width);
        }
    }
    disks
}

/// Push overlapping disks apart (Jacobi steps on the overlap energy
/// $\sum \frac12 (R_i + R_j + \epsilon - l)^2$, no gravity), keeping every
/// disk above the floor ($y \ge 1/2 + R_i$), until no overlap is left.
fn remove_overlaps(disks: &mut [Disk], width: Real) {
    const MARGIN: Real = 1e-3; // relax with slightly inflated radii
    let n = disks.len();
    let mut pos: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
    let radius: Vec<Real> = disks.iter().map(|d| d.radius + 0.5 * MARGIN).collect();
    let mut cells = CellList::new();
    let mut pairs = Vec::new();
    let mut shift = vec![Vec2::zeros(); n];
    for _ in 0..100_000 {
        cells.pairs(&pos, &radius, width, 0.0, n, &mut pairs);
        if pairs.is_empty() {
            break;
        }
        shift.iter_mut().for_each(|s| *s = Vec2::zeros());
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (dx, _) = min_image(pos[i].x - pos[j].x, width);
            let r = Vec2::new(dx, pos[i].y - pos[j].y);
            let l = r.norm().max(1e-12);
            let overlap = radius[i] + radius[j] - l;
            // half the overlap each way, damped by 0.5 for Jacobi stability
            let push = 0.25 * overlap * r / l;
            shift[i] += push;
            shift[j] -= push;
        }
        for i in 0..n {
            pos[i] += shift[i];
            pos[i].x = crate::math::wrap_x(pos[i].x, width);
            pos[i].y = pos[i].y.max(0.5 + radius[i]);
        }
    }
    for (d, p) in disks.iter_mut().zip(&pos) {
        d.x = p.x;
        d.y = p.y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::brute_force_pairs;

    #[test]
    fn random_start_has_no_overlap_and_fills_about_sixty_percent() {
        let scene = Scene {
            n: 400,
            width: 20,
            seed: 7,
            ..Scene::default()
        };
        let disks = initial_disks(&scene);
        let pos: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
        let r: Vec<Real> = disks.iter().map(|d| d.radius).collect();
        assert!(brute_force_pairs(&pos, &r, 20.0, 0.0, disks.len()).is_empty());
        assert!(
            disks
                .iter()
                .all(|d| d.y >= 0.5 + d.radius && (0.0..20.0).contains(&d.x))
        );
        let area: Real = disks
            .iter()
            .map(|d| std::f64::consts::PI * d.radius * d.radius)
            .sum();
        let top = disks.iter().map(|d| d.y + d.radius).fold(0.0, Real::max);
        let phi = area / (20.0 * (top - 0.5));
        assert!((0.5..0.62).contains(&phi), "area fraction {phi}");
    }

    #[test]
    fn lattice_start_has_no_overlap() {
        let scene = Scene {
            n: 410,
            width: 20,
            init: Init::Lattice,
            ..Scene::default()
        };
        let disks = initial_disks(&scene);
        let mut all: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
        let mut r: Vec<Real> = disks.iter().map(|d| d.radius).collect();
        for f in floor_disks(20) {
            all.push(f.center());
            r.push(f.radius);
        }
        assert!(brute_force_pairs(&all, &r, 20.0, -1e-12, disks.len()).is_empty());
    }
}
