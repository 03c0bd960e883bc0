use crate::geometry::{CellList, ContactGeometry};
use crate::law::{ContactLaw, FrictionModel};
use crate::math::{Real, Vec2};
use crate::pile::Disk;

/// One neighbour pair of the Verlet list, with its spring history.
#[derive(Clone, Copy, Debug)]
struct Pair<S> {
    i: u32,
    j: u32,
    /// Periodic shift of j, image * L, fixed between rebuilds (a disk moves
    /// less than half the skin, far less than L/2, in that time).
    shift: Real,
    s: S,
}

/// The reference separation and spring of one pair in an anchored system.
#[derive(Clone, Copy, Debug)]
struct PairOrigin<S> {
    /// $r_0 = x_i^0 - x_j^0 - \text{shift}$ (sigma0).
    r0: Vec2,
    /// $l_0 = |r_0|$ (sigma0).
    l0: Real,
    /// Reference overlap $\delta_0 = R_i + R_j - l_0$ (sigma0).
    delta0: Real,
    /// Tangential spring when anchored (sigma0); the pair's own spring
    /// holds the increment since, so the whole spring is `s0 + s`.
    s0: S,
}

/// The small-displacement frame of [`System::anchor`]: every disk sits at
/// `origin + disp`, and contact geometry is evaluated from the pair's
/// reference separation and the difference of the (small) displacements.
#[derive(Clone, Debug)]
struct Frame<S> {
    /// Centres when anchored, all disks (sigma0).
    origin: Vec<Vec2>,
    /// Displacement from `origin`, all disks (sigma0).
    disp: Vec<Vec2>,
    /// One entry per pair of the Verlet list, in its order.
    pairs: Vec<PairOrigin<S>>,
}

/// Overlap geometry of a pair from its reference separation and the
/// relative displacement `du` $= u_i - u_j$ (sigma0): the separation
/// $r = r_0 + du$, its length $l$ and the overlap $\delta = R_i + R_j - l$.
///
/// $l - l_0 = (2 r_0 \cdot du + |du|^2)/(l + l_0)$ is computed without
/// subtracting nearly equal numbers, so $\delta$ carries a round-off
/// proportional to $|du|$, not to the coordinates.
#[inline(always)]
fn anchored_overlap<S>(a: &PairOrigin<S>, du: Vec2) -> (Vec2, Real, Real) {
    let e = 2.0 * a.r0.dot(&du) + du.norm_squared();
    let l_rounded = (a.l0 * a.l0 + e).sqrt();
    let dl = e / (a.l0 + l_rounded);
    (a.r0 + du, a.l0 + dl, a.delta0 - dl)
}

/// The state of a settling pile: mobile disks `0..n_mobile` followed by the
/// fixed floor disks, a Verlet neighbour list with one spring per pair
/// (zero-sized for frictionless disks), and the force and torque of the
/// last evaluation.
///
/// Positions are kept unwrapped in x (the minimum image is taken pair by
/// pair) and wrapped into $[0, L)$ when a pile is written.
#[derive(Clone)]
pub struct System<F: FrictionModel> {
    /// Strip width L (sigma0).
    pub width: Real,
    /// Number of mobile disks; disks from this index on are the floor.
    pub n_mobile: usize,
    /// Centres of all disks (sigma0).
    pub pos: Vec<Vec2>,
    /// Radii of all disks (sigma0).
    pub radius: Vec<Real>,
    /// Masses of the mobile disks (m0).
    pub mass: Vec<Real>,
    /// Velocities of the mobile disks. Newtonian: the velocity; viscous: the
    /// last drift rate $F/\gamma$.
    pub vel: Vec<Vec2>,
    /// Angular velocities of the mobile disks (`()` when frictionless).
    pub spin: Vec<F::Spin>,
    /// Velocities of the floor disks: zero, except for a floor disk being
    /// pushed (it enters the contact damping and the spring increments).
    pub floor_vel: Vec<Vec2>,
    /// Force on each mobile disk at the last evaluation, gravity included.
    pub force: Vec<Vec2>,
    /// Torque on each mobile disk at the last evaluation.
    pub torque: Vec<F::Spin>,
    /// The contact law integrated.
    pub law: ContactLaw,
    /// Verlet skin (sigma0).
    pub skin: Real,
    /// Gravitational acceleration in units of g (1 for every pile; 0 in
    /// tests of collisions and energy conservation).
    pub gravity: Real,
    pairs: Vec<Pair<F::Spring>>,
    scratch_pairs: Vec<(u32, u32)>,
    next_pairs: Vec<Pair<F::Spring>>,
    cells: CellList,
    ref_pos: Vec<Vec2>,
    frame: Option<Frame<F::Spring>>,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
}

/// A time integrator: the equation of motion, resolved at compile time.
pub trait Integrator {
    /// Advance the system by one step `dt`. On entry `sys.force` holds the
    /// force at the current positions; on exit, at the new ones.
    fn step<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real);
    /// Kinetic energy of mobile disk i, translational plus rotational
    /// (m0 g sigma0).
    fn kinetic_energy<F: FrictionModel>(&self, sys: &System<F>, i: usize) -> Real {
        let m = sys.mass[i];
        let w = F::value(sys.spin[i]);
        0.5 * m * sys.vel[i].norm_squared() + 0.5 * sys.inertia(i) * w * w
    }
}

/// Newton's equation $m\ddot x = F$, $I\dot\omega = \tau$ (paper eq. 1), by
/// velocity Verlet: contact damping and spring increments use the half-step
/// velocity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Newtonian;

/// The viscous equation $\gamma\dot x = F$ (paper eq. 2) and its rotational
/// analogue $\gamma (R^2/2)\dot\theta = \tau$ (PHYSICS.md, our choice), by
/// explicit Euler. No inertia: the velocity array holds the drift rate.
#[derive(Clone, Copy, Debug)]
pub struct Viscous {
    /// Drag $\gamma$ (m0 sqrt(g/sigma0)).
    pub gamma: Real,
}

impl Integrator for Newtonian {
    #[inline]
    fn step<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real) {
        let half = 0.5 * dt;
        sys.kick(half);
        let mut moved: Real = 0.0;
        for i in 0..sys.n_mobile {
            let v = sys.vel[i];
            moved = moved.max(sys.drift(i, v * dt));
        }
        sys.rebuild_if_moved(moved);
        sys.compute_forces(dt);
        sys.kick(half);
    }
}

impl Integrator for Viscous {
    #[inline]
    fn step<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real) {
        let inv = 1.0 / self.gamma;
        let mut moved: Real = 0.0;
        for i in 0..sys.n_mobile {
            let v = sys.force[i] * inv;
            sys.vel[i] = v;
            moved = moved.max(sys.drift(i, v * dt));
            let r = sys.radius[i];
            // gamma (R^2/2) dtheta/dt = tau
            sys.spin[i] = F::axpy(F::Spin::default(), 2.0 * inv / (r * r), sys.torque[i]);
        }
        sys.rebuild_if_moved(moved);
        sys.compute_forces(dt);
    }
}

impl<F: FrictionModel> System<F> {
    /// A system of `mobile` disks at rest above `floor`, with springs at 0.
    /// Forces are evaluated once, so the first step can start.
    pub fn new(width: Real, mobile: &[Disk], floor: &[Disk], law: ContactLaw, skin: Real) -> Self {
        let n = mobile.len();
        let pos: Vec<Vec2> = mobile.iter().chain(floor).map(|d| d.center()).collect();
        let radius = mobile.iter().chain(floor).map(|d| d.radius).collect();
        let mut sys = Self {
            width,
            n_mobile: n,
            pos,
            radius,
            mass: mobile.iter().map(|d| d.mass).collect(),
            vel: vec![Vec2::zeros(); n],
            spin: vec![F::Spin::default(); n],
            floor_vel: vec![Vec2::zeros(); floor.len()],
            force: vec![Vec2::zeros(); n],
            torque: vec![F::Spin::default(); n],
            law,
            skin,
            gravity: 1.0,
            pairs: Vec::new(),
            scratch_pairs: Vec::new(),
            next_pairs: Vec::new(),
            cells: CellList::new(),
            ref_pos: Vec::new(),
            frame: None,
            rebuilds: 0,
        };
        sys.rebuild_neighbours();
        sys.compute_forces(0.0);
        sys
    }

    /// Set the tangential spring of the pair (i, j), i < j (indices in the
    /// system's numbering: floor disks follow the mobile ones). Returns
    /// `false` if the pair is not in the neighbour list.
    pub fn set_spring(&mut self, i: u32, j: u32, s: Real) -> bool {
        match self.pairs.binary_search_by(|p| (p.i, p.j).cmp(&(i, j))) {
            Ok(k) => {
                match &mut self.frame {
                    Some(f) => {
                        f.pairs[k].s0 = F::spring_from(s);
                        self.pairs[k].s = F::Spring::default();
                    }
                    None => self.pairs[k].s = F::spring_from(s),
                }
                true
            }
            Err(_) => false,
        }
    }

    /// Moment of inertia of mobile disk i, $I = m R^2 / 2$.
    #[inline]
    pub fn inertia(&self, i: usize) -> Real {
        0.5 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    #[inline]
    fn kick(&mut self, h: Real) {
        for i in 0..self.n_mobile {
            let m = self.mass[i];
            self.vel[i] += self.force[i] * (h / m);
            let r = self.radius[i];
            // I = m R^2 / 2
            self.spin[i] = F::axpy(self.spin[i], 2.0 * h / (m * r * r), self.torque[i]);
        }
    }

    /// Rebuild the neighbour list if the largest squared displacement since
    /// the last build, `moved`, exceeds (skin/2)^2.
    #[inline]
    fn rebuild_if_moved(&mut self, moved: Real) {
        if moved > 0.25 * self.skin * self.skin {
            self.rebuild_neighbours();
        }
    }

    /// Rebuild the Verlet list; springs of pairs that stay in the list are
    /// carried over (both lists are sorted by (i, j)).
    ///
    /// Anchored, the pairs' reference separations are recomputed from the
    /// origin and each spring is folded into `s0` again (one rounding of
    /// the spring per rebuild; none happen while displacements stay below
    /// half the skin).
    pub fn rebuild_neighbours(&mut self) {
        self.rebuilds += 1;
        if let Some(f) = &self.frame {
            for (p, a) in self.pairs.iter_mut().zip(&f.pairs) {
                p.s = spring_sum::<F>(a.s0, p.s);
            }
        }
        self.cells.pairs(
            &self.pos,
            &self.radius,
            self.width,
            self.skin,
            self.n_mobile,
            &mut self.scratch_pairs,
        );
        self.next_pairs.clear();
        let mut old = self.pairs.iter().peekable();
        for &(i, j) in &self.scratch_pairs {
            let mut s = F::Spring::default();
            while let Some(p) = old.peek() {
                match (p.i, p.j).cmp(&(i, j)) {
                    std::cmp::Ordering::Less => {
                        old.next();
                    }
                    std::cmp::Ordering::Equal => {
                        s = p.s;
                        old.next();
                        break;
                    }
                    std::cmp::Ordering::Greater => break,
                }
            }
            let (_, image) =
                crate::math::min_image(self.pos[i as usize].x - self.pos[j as usize].x, self.width);
            self.next_pairs.push(Pair {
                i,
                j,
                shift: image as Real * self.width,
                s,
            });
        }
        std::mem::swap(&mut self.pairs, &mut self.next_pairs);
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&self.pos[..self.n_mobile]);
        self.anchor_pairs();
    }

    /// Evaluate gravity and every contact force at the current positions;
    /// springs first advance by $ds = v_t\,dt$ with the current velocities
    /// (PHYSICS.md § Contact law), and reset when their contact opens.
    ///
    /// In an anchored system ([`System::anchor`]) the overlap comes from
    /// [`anchored_overlap`]: the same law, evaluated without the round-off
    /// of the absolute coordinates.
    #[inline]
    pub fn compute_forces(&mut self, dt: Real) {
        let n = self.n_mobile;
        for i in 0..n {
            self.force[i] = Vec2::new(0.0, -self.gravity * self.mass[i]);
            self.torque[i] = F::Spin::default();
        }
        let law = self.law;
        let mut acc: Accumulator<'_, F> = Accumulator {
            n,
            vel: &self.vel,
            spin: &self.spin,
            floor_vel: &self.floor_vel,
            force: &mut self.force,
            torque: &mut self.torque,
            dt,
            law: &law,
        };
        match &mut self.frame {
            None => {
                for p in self.pairs.iter_mut() {
                    let (i, j) = (p.i as usize, p.j as usize);
                    let xi = self.pos[i];
                    let xj = self.pos[j];
                    let dx = xi.x - xj.x - p.shift;
                    let dy = xi.y - xj.y;
                    let (ri, rj) = (self.radius[i], self.radius[j]);
                    let sum = ri + rj;
                    let l2 = dx * dx + dy * dy;
                    if l2 >= sum * sum {
                        p.s = F::Spring::default();
                        continue;
                    }
                    let l = l2.sqrt();
                    let s0 = F::Spring::default();
                    acc.add(i, j, Vec2::new(dx, dy), l, sum - l, ri, rj, s0, &mut p.s);
                }
            }
            Some(frame) => {
                for (p, a) in self.pairs.iter_mut().zip(frame.pairs.iter_mut()) {
                    let (i, j) = (p.i as usize, p.j as usize);
                    let (r, l, delta) = anchored_overlap(a, frame.disp[i] - frame.disp[j]);
                    if delta <= 0.0 {
                        p.s = F::Spring::default();
                        a.s0 = F::Spring::default();
                        continue;
                    }
                    let (ri, rj) = (self.radius[i], self.radius[j]);
                    acc.add(i, j, r, l, delta, ri, rj, a.s0, &mut p.s);
                }
            }
        }
    }

    /// Use the current positions as the origin of a small-displacement
    /// frame: from now on every disk is `origin + displacement`, the
    /// displacements are integrated, and each contact's overlap is computed
    /// from its reference separation and the difference of the two
    /// displacements ([`anchored_overlap`]).
    ///
    /// Absolute coordinates of order L carry a round-off of about
    /// 1e-15 sigma0, which the stiff contacts turn into force noise
    /// $k_n \cdot 10^{-15}$ that keeps the softest modes of a pile moving; in
    /// the frame the round-off scales with the displacements instead. The
    /// origin is rounded once, which changes the geometry by ~1e-15 sigma0
    /// once and for all (a fixed, not a fluctuating, error). Positions
    /// (`pos`) stay valid for readers. Calling it again re-anchors.
    pub fn anchor(&mut self) {
        if let Some(f) = self.frame.take() {
            for (p, a) in self.pairs.iter_mut().zip(&f.pairs) {
                p.s = spring_sum::<F>(a.s0, p.s);
            }
        }
        let origin = self.pos.clone();
        let disp = vec![Vec2::zeros(); origin.len()];
        self.frame = Some(Frame {
            origin,
            disp,
            pairs: Vec::new(),
        });
        self.anchor_pairs();
    }

    /// Whether [`System::anchor`] was called.
    pub fn is_anchored(&self) -> bool {
        self.frame.is_some()
    }

    /// Displacement of every disk (mobile, then floor) from the origin of
    /// the frame (sigma0), or `None` if the system is not anchored.
    pub fn displacements(&self) -> Option<&[Vec2]> {
        self.frame.as_ref().map(|f| f.disp.as_slice())
    }

    /// Place disk `k` (any disk; a floor disk to push it) at
    /// `origin + u` of the frame. Returns `false`, changing nothing, if the
    /// system is not anchored or `k` is out of range.
    pub fn set_displacement(&mut self, k: usize, u: Vec2) -> bool {
        match &mut self.frame {
            Some(f) if k < f.disp.len() => {
                f.disp[k] = u;
                self.pos[k] = f.origin[k] + u;
                true
            }
            _ => false,
        }
    }

    /// Move mobile disk i by `dx` (sigma0); returns its squared displacement
    /// since the last neighbour-list build.
    #[inline(always)]
    fn drift(&mut self, i: usize, dx: Vec2) -> Real {
        match &mut self.frame {
            None => self.pos[i] += dx,
            Some(f) => {
                f.disp[i] += dx;
                self.pos[i] = f.origin[i] + f.disp[i];
            }
        }
        (self.pos[i] - self.ref_pos[i]).norm_squared()
    }

    /// Reference separations of the current pair list from the frame's
    /// origin (with each pair's fixed periodic shift); each pair's whole
    /// spring moves into `s0`.
    fn anchor_pairs(&mut self) {
        let Some(f) = &mut self.frame else { return };
        f.pairs.clear();
        f.pairs.extend(self.pairs.iter_mut().map(|p| {
            let (i, j) = (p.i as usize, p.j as usize);
            let r0 = Vec2::new(
                f.origin[i].x - f.origin[j].x - p.shift,
                f.origin[i].y - f.origin[j].y,
            );
            let l0 = r0.norm();
            let s0 = std::mem::take(&mut p.s);
            PairOrigin {
                r0,
                l0,
                delta0: self.radius[i] + self.radius[j] - l0,
                s0,
            }
        }));
    }

    /// Every touching pair (overlap > 0) with its spring, in the system's
    /// numbering: `(i, j, s)`, i < j. Anchored systems use the overlap of
    /// the force routine.
    pub fn touching(&self) -> Vec<(u32, u32, Real)> {
        let touch = |k: usize, p: &Pair<F::Spring>| {
            let (i, j) = (p.i as usize, p.j as usize);
            match &self.frame {
                Some(f) => anchored_overlap(&f.pairs[k], f.disp[i] - f.disp[j]).2 > 0.0,
                None => {
                    let (dx, _) = crate::math::min_image(self.pos[i].x - self.pos[j].x, self.width);
                    let dy = self.pos[i].y - self.pos[j].y;
                    let sum = self.radius[i] + self.radius[j];
                    dx * dx + dy * dy < sum * sum
                }
            }
        };
        self.pairs
            .iter()
            .enumerate()
            .filter(|(k, p)| touch(*k, p))
            .map(|(k, p)| {
                let s = match &self.frame {
                    Some(f) => spring_sum::<F>(f.pairs[k].s0, p.s),
                    None => p.s,
                };
                (p.i, p.j, F::spring_value(s))
            })
            .collect()
    }

    /// Total energy: kinetic + gravitational + spring (normal and tangential)
    /// in m0 g sigma0. Meaningful for Newtonian dynamics.
    pub fn total_energy(&self) -> Real {
        let mut e = 0.0;
        for i in 0..self.n_mobile {
            let w = F::value(self.spin[i]);
            e += 0.5 * self.mass[i] * self.vel[i].norm_squared() + 0.5 * self.inertia(i) * w * w;
            e += self.gravity * self.mass[i] * self.pos[i].y;
        }
        for p in &self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let (dx, _) = crate::math::min_image(self.pos[i].x - self.pos[j].x, self.width);
            let l = (dx * dx + (self.pos[i].y - self.pos[j].y).powi(2)).sqrt();
            let delta = self.radius[i] + self.radius[j] - l;
            if delta > 0.0 {
                let s = F::spring_value(p.s);
                e += 0.5 * self.law.k_n * delta * delta + 0.5 * self.law.k_t * s * s;
            }
        }
        e
    }
}

/// Adds one contact's force and torques to the per-disk sums.
struct Accumulator<'a, F: FrictionModel> {
    n: usize,
    vel: &'a [Vec2],
    spin: &'a [F::Spin],
    floor_vel: &'a [Vec2],
    force: &'a mut [Vec2],
    torque: &'a mut [F::Spin],
    dt: Real,
    law: &'a ContactLaw,
}

impl<F: FrictionModel> Accumulator<'_, F> {
    /// Contact of i and j with separation `r` (from j to i), length `l`
    /// and overlap `delta` > 0 (sigma0), radii `ri`, `rj`, spring
    /// `s0 + s` of which `s` advances.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        i: usize,
        j: usize,
        r: Vec2,
        l: Real,
        delta: Real,
        ri: Real,
        rj: Real,
        s0: F::Spring,
        s: &mut F::Spring,
    ) {
        let n = self.n;
        let n_vec = Vec2::new(r.x / l, r.y / l);
        let g = ContactGeometry {
            n: n_vec,
            t: Vec2::new(-n_vec.y, n_vec.x),
            l,
            delta,
            arm_i: ri - 0.5 * delta,
            arm_j: rj - 0.5 * delta,
            image: 0,
        };
        let mobile_j = j < n;
        let (vj, wj) = if mobile_j {
            (self.vel[j], self.spin[j])
        } else {
            (self.floor_vel[j - n], F::Spin::default())
        };
        let (f, ti, tj) = F::contact(
            &g,
            self.vel[i] - vj,
            self.spin[i],
            wj,
            s0,
            s,
            self.dt,
            self.law,
        );
        self.force[i] += f;
        self.torque[i] = F::axpy(self.torque[i], 1.0, ti);
        if mobile_j {
            self.force[j] -= f;
            self.torque[j] = F::axpy(self.torque[j], 1.0, tj);
        }
    }
}

/// The spring `a + b` (sigma0).
#[inline]
fn spring_sum<F: FrictionModel>(a: F::Spring, b: F::Spring) -> F::Spring {
    F::spring_from(F::spring_value(a) + F::spring_value(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn origin(r0: Vec2, sum: Real) -> PairOrigin<()> {
        let l0 = r0.norm();
        PairOrigin {
            r0,
            l0,
            delta0: sum - l0,
            s0: (),
        }
    }

    /// $l - l_0$ for $r_0 = (1, 0)$ and $R_i + R_j = l_0$ (so $\delta = -(l - l_0)$
    /// exactly): a displacement along n changes the length by exactly
    /// $\epsilon$, one across it by $\epsilon^2 / (1 + \sqrt{1 + \epsilon^2})$,
    /// which direct subtraction of lengths rounds to 0 below
    /// $\epsilon \approx 10^{-8}$.
    #[test]
    fn anchored_overlap_keeps_tiny_length_changes() {
        let a = origin(Vec2::new(1.0, 0.0), 1.0);
        for eps in [1e-3, 1e-9, 1e-14] {
            let (_, _, delta) = anchored_overlap(&a, Vec2::new(eps, 0.0));
            assert!((-delta / eps - 1.0).abs() < 1e-15, "{eps}: {delta}");
            let (_, _, delta) = anchored_overlap(&a, Vec2::new(0.0, eps));
            let dl = eps * eps / (1.0 + (1.0 + eps * eps).sqrt());
            assert!((-delta / dl - 1.0).abs() < 1e-14, "{eps}: {delta} vs {dl}");
        }
        // the direct way loses it
        let direct = 1.0 - Vec2::new(1.0, 1e-9).norm();
        assert_eq!(direct, 0.0);
    }

    /// For displacements large enough that subtraction is exact enough,
    /// the anchored overlap is $R_i + R_j - |r_0 + du|$.
    #[test]
    fn anchored_overlap_is_the_overlap_of_the_displaced_pair() {
        let r0 = Vec2::new(0.6, -0.77);
        let a = origin(r0, 0.99);
        let du = Vec2::new(-3e-3, 2e-3);
        let (r, l, delta) = anchored_overlap(&a, du);
        assert!((r - (r0 + du)).norm() < 1e-16);
        assert!((l - (r0 + du).norm()).abs() < 1e-15);
        assert!((delta - (0.99 - (r0 + du).norm())).abs() < 1e-15);
    }
}
