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
///   projected Gauss-Seidel sweeps without gravity (random sequential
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

/// Extra gap the relaxation aims for: radii are inflated by half of it, so
/// every corrected pair ends at least `MARGIN / 2` apart (sigma0).
const MARGIN: Real = 1e-3;

/// Push overlapping disks apart without gravity, keeping every disk above
/// the floor ($y \ge 1/2 + R_i$), until no overlap is left.
///
/// Projected Gauss-Seidel on the pair constraints $l_{ij} \ge R_i + R_j +
/// \epsilon$: pair by pair in (i, j) order, an overlapping pair is moved
/// apart along its normal, half the overlap each, and a disk pushed into
/// the floor is put back on it. Candidate pairs come from a Verlet list
/// (skin `SKIN`) rebuilt only when a disk has moved half the skin since
/// the last build, so a sweep costs a pass over the list, not a cell-list
/// build. The run ends after a sweep that corrected nothing: then every
/// pair of the list, hence every pair, is at least `MARGIN / 2` apart.
///
/// This replaces damped Jacobi sweeps with a cell-list rebuild each (up to
/// 100,000 of them; the overlap of a pair only halved per sweep, so the
/// last ones took long to vanish). The placement and the target are the
/// same; the relaxed positions differ, so a given seed gives another pile.
fn remove_overlaps(disks: &mut [Disk], width: Real) {
    const SKIN: Real = 0.3;
    const MAX_SWEEPS: usize = 100_000;
    let n = disks.len();
    let mut pos: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
    let radius: Vec<Real> = disks.iter().map(|d| d.radius + 0.5 * MARGIN).collect();
    for (p, r) in pos.iter_mut().zip(&radius) {
        p.y = p.y.max(0.5 + r);
    }
    // a corrected pair ends exactly at the inflated contact; accept pairs
    // within half the margin of it, so a sweep can correct nothing
    let tolerance = 0.5 * MARGIN;
    let mut cells = CellList::new();
    let mut pairs = Vec::new();
    let mut ref_pos = pos.clone();
    let mut stale = true;
    for _ in 0..MAX_SWEEPS {
        if stale {
            cells.pairs(&pos, &radius, width, SKIN, n, &mut pairs);
            ref_pos.copy_from_slice(&pos);
        }
        let mut corrected = false;
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (dx, _) = min_image(pos[i].x - pos[j].x, width);
            let dy = pos[i].y - pos[j].y;
            let sum = radius[i] + radius[j];
            let l2 = dx * dx + dy * dy;
            if l2 >= (sum - tolerance) * (sum - tolerance) {
                continue;
            }
            corrected = true;
            let l = l2.sqrt().max(1e-12);
            let push = 0.5 * (sum - l) / l;
            let step = Vec2::new(dx * push, dy * push);
            pos[i] += step;
            pos[j] -= step;
            pos[i].y = pos[i].y.max(0.5 + radius[i]);
            pos[j].y = pos[j].y.max(0.5 + radius[j]);
        }
        if !corrected {
            break;
        }
        let moved = pos
            .iter()
            .zip(&ref_pos)
            .map(|(p, q)| (p - q).norm_squared())
            .fold(0.0, Real::max);
        stale = moved > 0.25 * SKIN * SKIN;
    }
    for (d, p) in disks.iter_mut().zip(&pos) {
        d.x = crate::math::wrap_x(p.x, width);
        d.y = p.y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::brute_force_pairs;

    #[test]
    fn random_start_has_no_overlap_and_fills_about_sixty_percent() {
        for (n, width, seed) in [(400, 20, 7), (400, 20, 8), (1200, 60, 1), (200, 10, 3)] {
            let scene = Scene {
                n,
                width,
                seed,
                ..Scene::default()
            };
            let w = width as Real;
            let disks = initial_disks(&scene);
            let pos: Vec<Vec2> = disks.iter().map(|d| d.center()).collect();
            let r: Vec<Real> = disks.iter().map(|d| d.radius).collect();
            // no overlap, and every pair at least half the margin apart
            assert!(brute_force_pairs(&pos, &r, w, 0.0, disks.len()).is_empty());
            assert!(brute_force_pairs(&pos, &r, w, 0.499 * MARGIN, disks.len()).is_empty());
            assert!(
                disks
                    .iter()
                    .all(|d| d.y >= 0.5 + d.radius && (0.0..w).contains(&d.x))
            );
            let area: Real = disks
                .iter()
                .map(|d| std::f64::consts::PI * d.radius * d.radius)
                .sum();
            let top = disks.iter().map(|d| d.y + d.radius).fold(0.0, Real::max);
            let phi = area / (w * (top - 0.5));
            assert!((0.5..0.62).contains(&phi), "N = {n}: area fraction {phi}");
            // the same seed, the same start
            let again = initial_disks(&scene);
            assert!(
                disks
                    .iter()
                    .zip(&again)
                    .all(|(a, b)| a.x == b.x && a.y == b.y)
            );
        }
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
