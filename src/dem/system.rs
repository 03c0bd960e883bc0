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
    /// Contact distance $R_i + R_j$ (sigma0).
    sum: Real,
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
    /// Radii of all disks (sigma0). The step uses the inverse inertias
    /// taken from radii and masses in [`System::new`]: read these, but
    /// make a new system to change a disk.
    pub radius: Vec<Real>,
    /// Masses of the mobile disks (m0); see `radius`.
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
    /// The Verlet list in two runs: mobile-mobile pairs `..n_mm`, then
    /// mobile-floor pairs, each sorted by (i, j), so each run has its own
    /// loop and no pair asks whether j is mobile.
    pairs: Vec<Pair<F::Spring>>,
    n_mm: usize,
    /// (mobile disks, all disks) when the list was built.
    list_sizes: (usize, usize),
    /// $1/m$ of the mobile disks, and $1/I = 2/(m R^2)$.
    inv_mass: Vec<Real>,
    inv_inertia: Vec<Real>,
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
    /// `count` steps in a row, the same as calling [`Integrator::step`]
    /// `count` times up to round-off (an integrator may merge work between
    /// steps that no one observes).
    fn steps<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real, count: u64) {
        for _ in 0..count {
            self.step(sys, dt);
        }
    }
    /// Kinetic energy of mobile disk i, translational plus rotational
    /// (m0 g sigma0).
    fn kinetic_energy<F: FrictionModel>(&self, sys: &System<F>, i: usize) -> Real {
        let m = sys.mass[i];
        let w = F::value(sys.spin[i]);
        0.5 * m * sys.vel[i].norm_squared() + 0.5 * sys.inertia(i) * w * w
    }
    /// A bound no disk's kinetic energy can pass while the integration is
    /// sound, from the state `sys` is in now (m0 g sigma0), or `None` when
    /// the equation has none. Exceeding it means the step gains energy.
    fn energy_bound<F: FrictionModel>(&self, _sys: &System<F>) -> Option<Real> {
        None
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
        // kick, drift and reset the forces to gravity, in one pass
        let moved = sys.move_disks::<false>(half, dt);
        sys.rebuild_if_moved(moved);
        sys.add_contact_forces(dt);
        sys.kick(half);
    }

    /// The closing half kick of a step and the opening one of the next
    /// become one kick by dt, so a run of steps costs one pass over the
    /// disks per step instead of two.
    #[inline]
    fn steps<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real, count: u64) {
        if count == 0 {
            return;
        }
        let half = 0.5 * dt;
        let mut kick = half;
        for _ in 0..count {
            let moved = sys.move_disks::<false>(kick, dt);
            sys.rebuild_if_moved(moved);
            sys.add_contact_forces(dt);
            kick = dt;
        }
        sys.kick(half);
    }

    /// Newton's equation with dashpots dissipates: the mechanical energy
    /// $E = U_{el} + \sum_i (\tfrac12 m_i v_i^2 + \tfrac12 I_i \omega_i^2 +
    /// m_i g y_i)$ never grows, so no disk's kinetic energy exceeds the $E$
    /// of the start (the floor at $y \ge 0$). The bound taken is ten times
    /// $E$ without $U_{el}$ (small at a start without overlaps) plus
    /// $1\,m_0 g\sigma_0$.
    fn energy_bound<F: FrictionModel>(&self, sys: &System<F>) -> Option<Real> {
        let e: Real = (0..sys.n_mobile)
            .map(|i| {
                self.kinetic_energy(sys, i) + sys.mass[i] * sys.gravity * sys.pos[i].y.max(0.0)
            })
            .sum();
        Some(10.0 * e + 1.0)
    }
}

impl Integrator for Viscous {
    #[inline]
    fn step<F: FrictionModel>(&self, sys: &mut System<F>, dt: Real) {
        // drift rates from the forces, drift and reset the forces to
        // gravity, in one pass
        let moved = sys.move_disks::<true>(1.0 / self.gamma, dt);
        sys.rebuild_if_moved(moved);
        sys.add_contact_forces(dt);
    }
}

impl<F: FrictionModel> System<F> {
    /// A system of `mobile` disks at rest above `floor`, with springs at 0.
    /// Forces are evaluated once, so the first step can start.
    pub fn new(width: Real, mobile: &[Disk], floor: &[Disk], law: ContactLaw, skin: Real) -> Self {
        let n = mobile.len();
        let pos: Vec<Vec2> = mobile.iter().chain(floor).map(|d| d.center()).collect();
        let radius: Vec<Real> = mobile.iter().chain(floor).map(|d| d.radius).collect();
        let inv_mass = mobile.iter().map(|d| 1.0 / d.mass).collect();
        // I = m R^2 / 2
        let inv_inertia = mobile
            .iter()
            .map(|d| 2.0 / (d.mass * d.radius * d.radius))
            .collect();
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
            n_mm: 0,
            list_sizes: (0, 0),
            inv_mass,
            inv_inertia,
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
        let n = self.n_mobile as u32;
        let key = |p: &Pair<F::Spring>| (p.j >= n, p.i, p.j);
        match self.pairs.binary_search_by(|p| key(p).cmp(&(j >= n, i, j))) {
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

    /// Kick: $v \mathrel{+}= (h/m) F$, $\omega \mathrel{+}= (h/I) \tau$.
    #[inline]
    fn kick(&mut self, h: Real) {
        let n = self.n_mobile;
        let (vel, force, inv_mass) = (&mut self.vel[..n], &self.force[..n], &self.inv_mass[..n]);
        for ((v, f), &w) in vel.iter_mut().zip(force).zip(inv_mass) {
            *v += f * (h * w);
        }
        let (spin, torque, inv_inertia) = (
            &mut self.spin[..n],
            &self.torque[..n],
            &self.inv_inertia[..n],
        );
        for ((w, t), &c) in spin.iter_mut().zip(torque).zip(inv_inertia) {
            *w = F::axpy(*w, h * c, *t);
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
        // mobile-mobile pairs first, then mobile-floor: a stable partition,
        // so both runs stay sorted by (i, j), and the whole list is sorted
        // by (j is floor, i, j) as the old one is
        let n = self.n_mobile as u32;
        let mm: Vec<(u32, u32)> = self
            .scratch_pairs
            .iter()
            .copied()
            .filter(|&(_, j)| j < n)
            .collect();
        self.n_mm = mm.len();
        self.list_sizes = (self.n_mobile, self.pos.len());
        self.scratch_pairs.retain(|&(_, j)| j >= n);
        self.scratch_pairs.splice(0..0, mm);
        self.next_pairs.clear();
        let mut old = self.pairs.iter().peekable();
        for &(i, j) in &self.scratch_pairs {
            let mut s = F::Spring::default();
            while let Some(p) = old.peek() {
                match (p.j >= n, p.i, p.j).cmp(&(j >= n, i, j)) {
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
                sum: self.radius[i as usize] + self.radius[j as usize],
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
    /// `anchored_overlap`: the same law, evaluated without the round-off
    /// of the absolute coordinates.
    #[inline]
    pub fn compute_forces(&mut self, dt: Real) {
        let n = self.n_mobile;
        let g = self.gravity;
        for (f, m) in self.force[..n].iter_mut().zip(&self.mass[..n]) {
            *f = Vec2::new(0.0, -g * m);
        }
        self.torque[..n].fill(F::Spin::default());
        self.add_contact_forces(dt);
    }

    /// Add every contact force to `force` and `torque` (which hold gravity
    /// alone), advancing the springs: the second half of
    /// [`System::compute_forces`].
    #[inline]
    fn add_contact_forces(&mut self, dt: Real) {
        let n = self.n_mobile;
        // the contact loops index without bounds checks: the pair list
        // holds indices below the lengths it was built for, so those must
        // still be the lengths (the fields are public)
        assert!(
            self.list_sizes == (n, self.pos.len())
                && self.radius.len() == self.pos.len()
                && self.floor_vel.len() == self.pos.len() - n
                && [
                    self.vel.len(),
                    self.spin.len(),
                    self.force.len(),
                    self.torque.len()
                ] == [n; 4],
            "the disk arrays changed length since the neighbour list was built; \
             rebuild it (System::rebuild_neighbours) after resizing them"
        );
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
        let (mm, mf) = self.pairs.split_at_mut(self.n_mm);
        match &mut self.frame {
            None => {
                let (pos, radius) = (&self.pos[..], &self.radius[..]);
                absolute_contacts::<F, false>(&mut acc, mm, pos, radius);
                absolute_contacts::<F, true>(&mut acc, mf, pos, radius);
            }
            Some(frame) => {
                let (a_mm, a_mf) = frame.pairs.split_at_mut(mm.len());
                let (disp, radius) = (&frame.disp[..], &self.radius[..]);
                anchored_contacts::<F, false>(&mut acc, mm, a_mm, disp, radius);
                anchored_contacts::<F, true>(&mut acc, mf, a_mf, disp, radius);
            }
        }
    }

    /// Use the current positions as the origin of a small-displacement
    /// frame: from now on every disk is `origin + displacement`, the
    /// displacements are integrated, and each contact's overlap is computed
    /// from its reference separation and the difference of the two
    /// displacements (`anchored_overlap`).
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

    /// One pass over the mobile disks: update the velocities from the
    /// forces, move every disk by `vel * dt` (sigma0), and reset force and
    /// torque to gravity alone for the next evaluation. Returns the largest
    /// squared displacement since the last neighbour-list build.
    ///
    /// Newtonian (`VISCOUS = false`): a kick by `c` = h, $v \mathrel{+}=
    /// (h/m) F$, $\omega \mathrel{+}= (h/I)\tau$. Viscous: `c` = $1/\gamma$,
    /// $v = F/\gamma$, $\omega = \tau / (\gamma R^2/2)$.
    #[inline]
    fn move_disks<const VISCOUS: bool>(&mut self, c: Real, dt: Real) -> Real {
        let n = self.n_mobile;
        let g = self.gravity;
        let arrays = Disks {
            pos: &mut self.pos[..n],
            vel: &mut self.vel[..n],
            spin: &mut self.spin[..n],
            force: &mut self.force[..n],
            torque: &mut self.torque[..n],
            mass: &self.mass[..n],
            inv_mass: &self.inv_mass[..n],
            inv_inertia: &self.inv_inertia[..n],
            ref_pos: &self.ref_pos[..n],
        };
        match &mut self.frame {
            None => move_loop::<F, VISCOUS, false>(arrays, &mut [], &[], c, dt, g),
            Some(f) => {
                move_loop::<F, VISCOUS, true>(arrays, &mut f.disp[..n], &f.origin[..n], c, dt, g)
            }
        }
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
        let mut out = self.touching_in_list_order();
        out.sort_unstable_by_key(|&(i, j, _)| (i, j));
        out
    }

    /// [`System::touching`] in the order of the neighbour list (mobile
    /// pairs, then floor pairs), unsorted.
    pub fn touching_in_list_order(&self) -> Vec<(u32, u32, Real)> {
        self.pairs
            .iter()
            .enumerate()
            .filter(|&(k, _)| self.pair_touches(k))
            .map(|(k, p)| {
                let s = match &self.frame {
                    Some(f) => spring_sum::<F>(f.pairs[k].s0, p.s),
                    None => p.s,
                };
                (p.i, p.j, F::spring_value(s))
            })
            .collect()
    }

    /// The pairs of the neighbour list as (i, j), in list order (the
    /// indices of [`System::pair_touches`]).
    pub fn listed_pairs(&self) -> impl ExactSizeIterator<Item = (u32, u32)> + '_ {
        self.pairs.iter().map(|p| (p.i, p.j))
    }

    /// Whether the `k`-th pair of the neighbour list overlaps now
    /// (delta > 0), as [`System::touching`] decides it.
    pub fn pair_touches(&self, k: usize) -> bool {
        let p = &self.pairs[k];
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
        e + self.spring_energy()
    }

    /// The neighbour list's pairs `(i, j)`, i mobile, j any disk (floor
    /// disks from `n_mobile` on): every pair that can touch before the
    /// list is rebuilt.
    pub fn neighbour_pairs(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.pairs.iter().map(|p| (p.i, p.j))
    }

    /// Elastic energy of the contacts at the current positions,
    /// $\sum_{\delta > 0} rac12 k_n \delta^2 + rac12 k_t s^2$
    /// (m0 g sigma0), the springs as they are; not anchored systems only
    /// (an anchored one returns the energy of its absolute positions).
    pub fn spring_energy(&self) -> Real {
        let mut e = 0.0;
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

/// The per-disk arrays of the mobile disks, each `n_mobile` long.
struct Disks<'a, F: FrictionModel> {
    pos: &'a mut [Vec2],
    vel: &'a mut [Vec2],
    spin: &'a mut [F::Spin],
    force: &'a mut [Vec2],
    torque: &'a mut [F::Spin],
    mass: &'a [Real],
    inv_mass: &'a [Real],
    inv_inertia: &'a [Real],
    ref_pos: &'a [Vec2],
}

/// The loop of [`System::move_disks`]; `ANCHORED`: positions are
/// `origin + disp` and `disp` is what moves (both empty otherwise).
#[inline(always)]
fn move_loop<F: FrictionModel, const VISCOUS: bool, const ANCHORED: bool>(
    d: Disks<'_, F>,
    disp: &mut [Vec2],
    origin: &[Vec2],
    c: Real,
    dt: Real,
    gravity: Real,
) -> Real {
    let n = d.pos.len();
    let (vel, spin, force, torque) = (
        &mut d.vel[..n],
        &mut d.spin[..n],
        &mut d.force[..n],
        &mut d.torque[..n],
    );
    let (mass, inv_mass, inv_inertia, ref_pos) = (
        &d.mass[..n],
        &d.inv_mass[..n],
        &d.inv_inertia[..n],
        &d.ref_pos[..n],
    );
    let mut moved: Real = 0.0;
    for i in 0..n {
        if VISCOUS {
            vel[i] = force[i] * c;
            // gamma (R^2/2) dtheta/dt = tau, and R^2/2 = I/m
            spin[i] = F::axpy(F::Spin::default(), c * mass[i] * inv_inertia[i], torque[i]);
        } else {
            vel[i] += force[i] * (c * inv_mass[i]);
            spin[i] = F::axpy(spin[i], c * inv_inertia[i], torque[i]);
        }
        let step = vel[i] * dt;
        let x = if ANCHORED {
            disp[i] += step;
            origin[i] + disp[i]
        } else {
            d.pos[i] + step
        };
        d.pos[i] = x;
        let dx = x - ref_pos[i];
        let d2 = dx.x * dx.x + dx.y * dx.y;
        if d2 > moved {
            moved = d2;
        }
        force[i] = Vec2::new(0.0, -gravity * mass[i]);
        torque[i] = F::Spin::default();
    }
    moved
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
    /// Contact of i and j with separation `r` (from j to i) of squared
    /// length `l2` < `sum`$^2$, `sum` $= R_i + R_j$ (sigma0).
    ///
    /// $l = \sqrt{l_2}$ and $1/l = l \cdot (1/l_2)$: the square root and the
    /// division both start from $l_2$, so they run at the same time
    /// instead of one after the other (the pair's latency is what limits
    /// the loop).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add<const FLOOR: bool>(
        &mut self,
        i: usize,
        j: usize,
        r: Vec2,
        l2: Real,
        sum: Real,
        ri: Real,
        rj: Real,
        s0: F::Spring,
        s: &mut F::Spring,
    ) {
        let l = l2.sqrt();
        let inv_l = l * (1.0 / l2);
        self.add_geometry::<FLOOR>(i, j, r, l, inv_l, sum - l, ri, rj, s0, s);
    }

    /// Contact of i and j with separation `r` (from j to i), length `l`
    /// and overlap `delta` > 0 (sigma0).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add_with_length<const FLOOR: bool>(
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
        self.add_geometry::<FLOOR>(i, j, r, l, 1.0 / l, delta, ri, rj, s0, s);
    }

    /// Contact of i and j with separation `r`, length `l`, its inverse
    /// `inv_l` and overlap `delta` > 0, radii `ri`, `rj`, spring `s0 + s`
    /// of which `s` advances. `FLOOR`: j is a floor disk (its velocity from
    /// `floor_vel`, no spin, nothing added to it).
    ///
    /// The caller guarantees i < `n`, and j < `n` (mobile) or
    /// `n <= j < n + floor_vel.len()` (`FLOOR`), as the pair list does
    /// ([`System::compute_forces`] checks the lengths it was built for).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add_geometry<const FLOOR: bool>(
        &mut self,
        i: usize,
        j: usize,
        r: Vec2,
        l: Real,
        inv_l: Real,
        delta: Real,
        ri: Real,
        rj: Real,
        s0: F::Spring,
        s: &mut F::Spring,
    ) {
        let n_vec = Vec2::new(r.x * inv_l, r.y * inv_l);
        let g = ContactGeometry {
            n: n_vec,
            t: Vec2::new(-n_vec.y, n_vec.x),
            l,
            delta,
            arm_i: ri - 0.5 * delta,
            arm_j: rj - 0.5 * delta,
            image: 0,
        };
        debug_assert!(i < self.n && i < self.vel.len() && i < self.force.len());
        debug_assert!(if FLOOR {
            j >= self.n && j - self.n < self.floor_vel.len()
        } else {
            j < self.n && j < self.vel.len() && j < self.force.len()
        });
        // SAFETY: the indices are in range by the guarantee above; vel,
        // spin, force and torque have n entries (checked with the list).
        unsafe {
            let (vj, wj) = if FLOOR {
                (
                    *self.floor_vel.get_unchecked(j - self.n),
                    F::Spin::default(),
                )
            } else {
                (*self.vel.get_unchecked(j), *self.spin.get_unchecked(j))
            };
            let (f, ti, tj) = F::contact(
                &g,
                *self.vel.get_unchecked(i) - vj,
                *self.spin.get_unchecked(i),
                wj,
                s0,
                s,
                self.dt,
                self.law,
            );
            *self.force.get_unchecked_mut(i) += f;
            let t = self.torque.get_unchecked_mut(i);
            *t = F::axpy(*t, 1.0, ti);
            if !FLOOR {
                *self.force.get_unchecked_mut(j) -= f;
                let t = self.torque.get_unchecked_mut(j);
                *t = F::axpy(*t, 1.0, tj);
            }
        }
    }
}

/// Contacts of one run of the pair list (`FLOOR`: the mobile-floor run)
/// from the absolute positions; a spring resets when its contact opens.
#[inline(always)]
fn absolute_contacts<F: FrictionModel, const FLOOR: bool>(
    acc: &mut Accumulator<'_, F>,
    pairs: &mut [Pair<F::Spring>],
    pos: &[Vec2],
    radius: &[Real],
) {
    for p in pairs.iter_mut() {
        let (i, j) = (p.i as usize, p.j as usize);
        debug_assert!(i < pos.len() && j < pos.len() && pos.len() == radius.len());
        // SAFETY: i, j < pos.len() = radius.len() for every pair of the
        // list (checked by compute_forces against the build)
        let (xi, xj, ri, rj) = unsafe {
            (
                *pos.get_unchecked(i),
                *pos.get_unchecked(j),
                *radius.get_unchecked(i),
                *radius.get_unchecked(j),
            )
        };
        let dx = xi.x - xj.x - p.shift;
        let dy = xi.y - xj.y;
        let sum = p.sum;
        let l2 = dx * dx + dy * dy;
        if l2 >= sum * sum {
            p.s = F::Spring::default();
            continue;
        }
        let s0 = F::Spring::default();
        acc.add::<FLOOR>(i, j, Vec2::new(dx, dy), l2, sum, ri, rj, s0, &mut p.s);
    }
}

/// Contacts of one run of the pair list in an anchored system, from the
/// displacements and each pair's reference separation.
#[inline(always)]
fn anchored_contacts<F: FrictionModel, const FLOOR: bool>(
    acc: &mut Accumulator<'_, F>,
    pairs: &mut [Pair<F::Spring>],
    origins: &mut [PairOrigin<F::Spring>],
    disp: &[Vec2],
    radius: &[Real],
) {
    for (p, a) in pairs.iter_mut().zip(origins.iter_mut()) {
        let (i, j) = (p.i as usize, p.j as usize);
        let (r, l, delta) = anchored_overlap(a, disp[i] - disp[j]);
        if delta <= 0.0 {
            p.s = F::Spring::default();
            a.s0 = F::Spring::default();
            continue;
        }
        let (ri, rj) = (radius[i], radius[j]);
        acc.add_with_length::<FLOOR>(i, j, r, l, delta, ri, rj, a.s0, &mut p.s);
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
