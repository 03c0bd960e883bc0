use crate::math::{Real, Vec2, min_image};

/// Broad phase: a uniform grid of square cells over the strip, periodic in x.
///
/// [`CellList::pairs`] returns every pair (i, j), i < j, whose centres are
/// closer than $R_i + R_j + \mathrm{skin}$ (minimum image in x), sorted by
/// (i, j), so the result does not depend on how disks fall into cells. Pairs
/// of two fixed disks (index `>= first_fixed`) are skipped.
///
/// The cell side is at least $2 R_{max} + \mathrm{skin}$, so a disk's partners
/// lie in its own cell or the eight around it.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    candidates: Vec<u32>,
}

impl CellList {
    /// A new, empty cell list (buffers grow on first use and are reused).
    pub fn new() -> Self {
        Self::default()
    }

    /// Candidate pairs within $R_i + R_j + \mathrm{skin}$, written to `out`
    /// (cleared first), sorted by (i, j).
    pub fn pairs(
        &mut self,
        pos: &[Vec2],
        radius: &[Real],
        width: Real,
        skin: Real,
        first_fixed: usize,
        out: &mut Vec<(u32, u32)>,
    ) {
        out.clear();
        let n = pos.len();
        if n == 0 {
            return;
        }
        let r_max = radius.iter().cloned().fold(0.0, Real::max);
        let reach = 2.0 * r_max + skin;
        // NOTE: at most about n columns and 2n + 2 rows, whatever the
        // coordinates: a sparse or huge configuration gets larger cells
        // (still at least `reach`, so the 3x3 stencil stays complete)
        // rather than an allocation in proportion to its extent.
        let nx = ((width / reach).floor().min((n + 3) as Real) as usize).max(1);
        if nx < 3 || !(reach > 0.0 && reach.is_finite() && width.is_finite()) {
            // NOTE: with fewer than 3 columns the 3x3 stencil would visit a
            // column twice; such narrow strips are cheap to do by brute force.
            brute_force_into(pos, radius, width, skin, first_fixed, out);
            return;
        }
        let cell_w = width / nx as Real;
        let (y_min, y_max) = pos
            .iter()
            .filter(|p| p.y.is_finite())
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), p| {
                (a.min(p.y), b.max(p.y))
            });
        let (y_min, span) = if y_min <= y_max {
            (y_min, y_max - y_min)
        } else {
            (0.0, 0.0)
        };
        let max_rows = 2 * n + 2;
        let row_h = reach.max(span / (max_rows - 1) as Real);
        let ny = ((span / row_h).floor() as usize).min(max_rows - 1) + 1;
        let n_cells = nx * ny;
        let column = |x: Real| -> usize {
            let c = ((x / cell_w).floor() as isize).rem_euclid(nx as isize);
            c as usize
        };
        // (a non-finite y falls in row 0; `within` rejects its pairs)
        let row = |y: Real| -> usize { (((y - y_min) / row_h).floor() as usize).min(ny - 1) };

        // counting sort of disks into cells
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let c = row(p.y) * nx + column(p.x);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start[..n_cells].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.cell_items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }

        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let (ci, cj) = (c % nx, c / nx);
            self.candidates.clear();
            for dy in -1isize..=1 {
                let rj = cj as isize + dy;
                if rj < 0 || rj >= ny as isize {
                    continue;
                }
                for dx in -1isize..=1 {
                    let rc = (ci as isize + dx).rem_euclid(nx as isize) as usize;
                    let cell = rj as usize * nx + rc;
                    let (a, b) = (self.cell_start[cell], self.cell_start[cell + 1]);
                    for &j in &self.cell_items[a as usize..b as usize] {
                        let ju = j as usize;
                        if ju <= i || (i >= first_fixed && ju >= first_fixed) {
                            continue;
                        }
                        if within(pos[i], radius[i], pos[ju], radius[ju], width, skin) {
                            self.candidates.push(j);
                        }
                    }
                }
            }
            self.candidates.sort_unstable();
            out.extend(self.candidates.iter().map(|&j| (i as u32, j)));
        }
    }
}

#[inline]
fn within(a: Vec2, ra: Real, b: Vec2, rb: Real, width: Real, skin: Real) -> bool {
    let (dx, _) = min_image(a.x - b.x, width);
    let dy = a.y - b.y;
    let cut = ra + rb + skin;
    dx * dx + dy * dy < cut * cut
}

fn brute_force_into(
    pos: &[Vec2],
    radius: &[Real],
    width: Real,
    skin: Real,
    first_fixed: usize,
    out: &mut Vec<(u32, u32)>,
) {
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if i >= first_fixed && j >= first_fixed {
                continue;
            }
            if within(pos[i], radius[i], pos[j], radius[j], width, skin) {
                out.push((i as u32, j as u32));
            }
        }
    }
}

/// All-pairs reference for [`CellList::pairs`] (same contract, $O(N^2)$).
pub fn brute_force_pairs(
    pos: &[Vec2],
    radius: &[Real],
    width: Real,
    skin: Real,
    first_fixed: usize,
) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    brute_force_into(pos, radius, width, skin, first_fixed, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn cell_list_equals_brute_force_including_periodic_pairs() {
        for seed in 0..20u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let width = [5.0, 7.3, 20.0, 3.0][seed as usize % 4];
            let n = 30 + (seed as usize * 13) % 200;
            let mut pos: Vec<Vec2> = (0..n)
                .map(|_| {
                    Vec2::new(
                        rng.random::<f64>() * width,
                        rng.random::<f64>() * 12.0 - 1.0,
                    )
                })
                .collect();
            // two disks straddling the periodic boundary, so every seed
            // has at least one pair across it
            pos[0] = Vec2::new(0.1, 5.0);
            pos[1] = Vec2::new(width - 0.2, 5.3);
            let radius: Vec<Real> = (0..n).map(|_| 0.45 + 0.05 * rng.random::<f64>()).collect();
            let first_fixed = n - 5;
            let mut cl = CellList::new();
            let mut got = Vec::new();
            cl.pairs(&pos, &radius, width, 0.1, first_fixed, &mut got);
            let want = brute_force_pairs(&pos, &radius, width, 0.1, first_fixed);
            assert_eq!(got, want, "seed {seed}");
            let across = want
                .iter()
                .any(|&(i, j)| (pos[i as usize].x - pos[j as usize].x).abs() > width / 2.0);
            assert!(across, "seed {seed}: test should include periodic pairs");
        }
    }
}
