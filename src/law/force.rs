use serde::{Deserialize, Serialize};

use super::model::Friction;
use crate::geometry::ContactGeometry;
use crate::math::{Real, Vec2};

/// The contact model: which friction the contacts have, and the spring and
/// damping constants of the linear spring-dashpot contact.
///
/// `friction` is the one place a pile's friction is recorded: it says
/// whether the disks carry a spin and their contacts a tangential spring
/// (the degrees of freedom and the friction model the DEM integrates),
/// and $k_t$, $\gamma_t$ are the constants of that spring. It is a field,
/// not a rule read off $k_t$: a frictional scene may set $k_t = 0$ (spins
/// and tangential damping, no tangential spring), and a frictionless one
/// ignores any $k_t$ it is given, so $k_t > 0$ does not decide it.
///
/// Units: stiffness in m0 g / sigma0, damping in m0 sqrt(g / sigma0).
/// [`ContactLaw::frictionless`] and [`ContactLaw::frictional`] give the
/// paper's values (Sec. 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactLaw {
    /// Frictionless, or infinite friction (tangential springs, no slip);
    /// `"none"` or `"infinite"` in files.
    pub friction: Friction,
    /// Normal stiffness $k_n$.
    pub k_n: Real,
    /// Tangential stiffness $k_t$ (0 for frictionless disks; read only
    /// when `friction` is frictional).
    pub k_t: Real,
    /// Normal damping $\gamma_n$.
    pub gamma_n: Real,
    /// Tangential damping $\gamma_t$.
    pub gamma_t: Real,
}

/// Accepted normal stiffness $k_n$, m0 g / sigma0. Below it a pile of a
/// few layers overlaps by more than a radius; above it the overlaps
/// ($< 10^{-11}$ sigma0 per unit load) sink into the round-off of the
/// positions.
pub const K_N_RANGE: (Real, Real) = (1e-2, 1e12);

/// A contact law's parameter outside what isopile accepts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("law.{field} = {value:?} {reason}")]
pub struct LawError {
    /// The parameter (`k_n`, `k_t`, `gamma_n`, `gamma_t`).
    pub field: &'static str,
    /// Its value.
    pub value: Real,
    /// What it must be.
    pub reason: String,
}

impl ContactLaw {
    /// Refuse a law no pile file could hold: $k_n$ outside [`K_N_RANGE`]
    /// or not finite; $k_t$, $\gamma_n$, $\gamma_t$ negative, not finite or
    /// above the range; a frictional law without tangential springs
    /// ($k_t = 0$) or a frictionless one with them.
    pub fn validate(&self) -> Result<(), LawError> {
        let (k_lo, k_hi) = K_N_RANGE;
        if !(self.k_n.is_finite() && (k_lo..=k_hi).contains(&self.k_n)) {
            return Err(LawError {
                field: "k_n",
                value: self.k_n,
                reason: format!("must lie in [{k_lo:e}, {k_hi:e}] m0 g/sigma0"),
            });
        }
        for (field, value) in [
            ("k_t", self.k_t),
            ("gamma_n", self.gamma_n),
            ("gamma_t", self.gamma_t),
        ] {
            if !(value.is_finite() && (0.0..=k_hi).contains(&value)) {
                return Err(LawError {
                    field,
                    value,
                    reason: format!("must be non-negative and at most {k_hi:e}"),
                });
            }
        }
        // the law's friction and its tangential springs go together: a
        // frictional law without springs (or a frictionless one with them)
        // would be analysed with a stiffness nobody asked for
        match self.friction {
            Friction::Frictional if self.k_t <= 0.0 => Err(LawError {
                field: "k_t",
                value: self.k_t,
                reason: "must be positive for a frictional law: its tangential springs carry \
                         the friction"
                    .into(),
            }),
            Friction::Frictionless if self.k_t != 0.0 => Err(LawError {
                field: "k_t",
                value: self.k_t,
                reason: "must be 0 for a frictionless law: it has no tangential springs".into(),
            }),
            _ => Ok(()),
        }
    }

    /// Frictionless Newtonian: $\gamma_n = 2\sqrt{k_n}$, critical damping of
    /// a unit mass on a spring $k_n$; no tangential force.
    pub fn frictionless(k_n: Real) -> Self {
        Self {
            friction: Friction::Frictionless,
            k_n,
            k_t: 0.0,
            gamma_n: 2.0 * k_n.sqrt(),
            gamma_t: 0.0,
        }
    }

    /// Frictional Newtonian: $k_t = 0.2 k_n$, $\gamma_n = \gamma_t = 2\sqrt{k_n}$.
    pub fn frictional(k_n: Real) -> Self {
        let g = 2.0 * k_n.sqrt();
        Self {
            friction: Friction::Frictional,
            k_n,
            k_t: 0.2 * k_n,
            gamma_n: g,
            gamma_t: g,
        }
    }

    /// The paper's frictional law for the frictional response of a
    /// frictionless pile (Fig. 6, open squares): this law with tangential
    /// springs of stiffness `k_t` (m0 g/sigma0; the paper's is $0.2 k_n$)
    /// and tangential damping as the normal one, $\gamma_t = \gamma_n$
    /// (m0 sqrt(g/sigma0)), the frictional Newtonian law's choice. The
    /// law is frictional: it has tangential springs.
    pub fn frictional_response(self, k_t: Real) -> Self {
        Self {
            friction: Friction::Frictional,
            k_t,
            gamma_t: self.gamma_n,
            ..self
        }
    }

    /// The same springs without contact damping (the viscous equation's law,
    /// and the static law the stiffness matrix linearizes).
    pub fn undamped(self) -> Self {
        Self {
            gamma_n: 0.0,
            gamma_t: 0.0,
            ..self
        }
    }
}

/// Relative motion of the pair: $v_i - v_j$ and the two angular velocities
/// (counter-clockwise positive; 0 for frictionless disks).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RelativeMotion {
    /// $v_i - v_j$ (sigma0 per time unit).
    pub dv: Vec2,
    /// $\omega_i$ (rad per time unit).
    pub w_i: Real,
    /// $\omega_j$.
    pub w_j: Real,
}

/// Force and torques of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Normal force magnitude $k_n \delta - \gamma_n v_n$ (positive = repulsive).
    pub f_n: Real,
    /// Tangential force component $f_t = -k_t s - \gamma_t v_t$ along $t$.
    pub f_t: Real,
    /// Force on i, $f_n n + f_t t$; j receives its negative.
    pub force_i: Vec2,
    /// Torque on i, $\tau_i = -a_i f_t$.
    pub torque_i: Real,
    /// Torque on j, $\tau_j = -a_j f_t$.
    pub torque_j: Real,
    /// Tangential slip rate $v_t$, the rate of the spring $ds/dt$.
    pub v_t: Real,
}

/// Tangential slip rate $v_t = (v_i - v_j)\cdot t - (a_i \omega_i + a_j \omega_j)$
/// of the contact points (PHYSICS.md § Contact law).
#[inline]
pub fn slip_rate(g: &ContactGeometry, rel: &RelativeMotion) -> Real {
    rel.dv.dot(&g.t) - (g.arm_i * rel.w_i + g.arm_j * rel.w_j)
}

/// Normal force on i, paper eq. (5): $F_n = (k_n \delta - \gamma_n v_n) n$ with
/// $v_n = (v_i - v_j) \cdot n$. Returns the magnitude $f_n$ and the vector.
#[inline]
pub fn normal_force(g: &ContactGeometry, dv: Vec2, law: &ContactLaw) -> (Real, Vec2) {
    let f_n = law.k_n * g.delta - law.gamma_n * dv.dot(&g.n);
    (f_n, f_n * g.n)
}

/// The whole contact law, paper eqs. (5)-(6), for a pair in contact with
/// tangential spring `s` (sigma0): normal force, tangential force
/// $f_t = -k_t s - \gamma_t v_t$ along $t$, torques $\tau_i = -a_i f_t$,
/// $\tau_j = -a_j f_t$. With `law.k_t = law.gamma_t = 0` it is the
/// frictionless law (`law.friction` is not read here: the friction model
/// that calls it decides). The caller advances the spring, $ds = v_t\,dt$.
#[inline]
pub fn pair_force(
    g: &ContactGeometry,
    rel: &RelativeMotion,
    s: Real,
    law: &ContactLaw,
) -> PairForce {
    let (f_n, fn_vec) = normal_force(g, rel.dv, law);
    let v_t = slip_rate(g, rel);
    let f_t = -law.k_t * s - law.gamma_t * v_t;
    PairForce {
        f_n,
        f_t,
        force_i: fn_vec + f_t * g.t,
        torque_i: -g.arm_i * f_t,
        torque_j: -g.arm_j * f_t,
        v_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::contact_geometry;

    #[test]
    fn rigid_rotation_of_the_pair_makes_no_slip() {
        // Two disks rotating rigidly about their common centre with rate w:
        // v_i - v_j = w z x (x_i - x_j) = w l t, w_i = w_j = w.
        let g =
            contact_geometry(Vec2::new(1.0, 0.9), 0.5, Vec2::new(0.4, 0.1), 0.48, 20.0).unwrap();
        let w = 0.7;
        let rel = RelativeMotion {
            dv: w * g.l * g.t,
            w_i: w,
            w_j: w,
        };
        assert!(slip_rate(&g, &rel).abs() < 1e-15);
    }

    #[test]
    fn newton_third_law_for_torque_about_the_contact_point() {
        // The total angular momentum change about any point vanishes:
        // tau_i + tau_j + (x_i - x_j) x F_i = 0.
        let g =
            contact_geometry(Vec2::new(1.0, 0.9), 0.5, Vec2::new(0.4, 0.1), 0.48, 20.0).unwrap();
        let law = ContactLaw::frictional(1e4);
        let rel = RelativeMotion {
            dv: Vec2::new(0.1, -0.3),
            w_i: 0.2,
            w_j: -0.5,
        };
        let p = pair_force(&g, &rel, 1e-4, &law);
        let r = g.l * g.n;
        let cross = r.x * p.force_i.y - r.y * p.force_i.x;
        assert!((p.torque_i + p.torque_j + cross).abs() < 1e-12 * law.k_n);
    }
}
