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
            sys.pos[i] += v * dt;
            moved = moved.max((sys.pos[i] - sys.ref_pos[i]).norm_squared());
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
            sys.pos[i] += v * dt;
            moved = moved.max((sys.pos[i] - sys.ref_pos[i]).norm_squared());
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
                self.pairs[k].s = F::spring_from(s);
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
    pub fn rebuild_neighbours(&mut self) {
        self.rebuilds += 1;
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
    }

    /// Evaluate gravity and every contact force at the current positions;
    /// springs first advance by $ds = v_t\,dt$ with the current velocities
    /// (PHYSICS.md § Contact law), and reset when their contact opens.
    #[inline]
    pub fn compute_forces(&mut self, dt: Real) {
        let n = self.n_mobile;
        for i in 0..n {
            self.force[i] = Vec2::new(0.0, -self.gravity * self.mass[i]);
            self.torque[i] = F::Spin::default();
        }
        let law = self.law;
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
            let n_vec = Vec2::new(dx / l, dy / l);
            let delta = sum - l;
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
            let (f, ti, tj) =
                F::contact(&g, self.vel[i] - vj, self.spin[i], wj, &mut p.s, dt, &law);
            self.force[i] += f;
            self.torque[i] = F::axpy(self.torque[i], 1.0, ti);
            if mobile_j {
                self.force[j] -= f;
                self.torque[j] = F::axpy(self.torque[j], 1.0, tj);
            }
        }
    }

    /// Every touching pair (overlap > 0) with its spring, in the system's
    /// numbering: `(i, j, s)`, i < j.
    pub fn touching(&self) -> Vec<(u32, u32, Real)> {
        self.pairs
            .iter()
            .filter(|p| {
                let (i, j) = (p.i as usize, p.j as usize);
                let (dx, _) = crate::math::min_image(self.pos[i].x - self.pos[j].x, self.width);
                let dy = self.pos[i].y - self.pos[j].y;
                let sum = self.radius[i] + self.radius[j];
                dx * dx + dy * dy < sum * sum
            })
            .map(|p| (p.i, p.j, F::spring_value(p.s)))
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
