use serde::{Deserialize, Serialize};

use super::force::{ContactLaw, RelativeMotion, normal_force, pair_force};
use crate::geometry::ContactGeometry;
use crate::math::{Real, Vec2};

/// Whether contacts carry a tangential spring (infinite friction coefficient)
/// or not. In scene files and flags (`--friction`): `"none"` or
/// `"infinite"`.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    PartialOrd,
    Ord,
    clap::ValueEnum,
)]
pub enum Friction {
    /// No tangential force, no rotational degree of freedom.
    #[serde(rename = "none")]
    #[value(name = "none", help = None::<&str>)]
    Frictionless,
    /// Tangential spring with no slip threshold (paper Sec. 2).
    #[serde(rename = "infinite")]
    #[value(name = "infinite", help = None::<&str>)]
    Frictional,
}

impl Friction {
    /// The scene-file spelling, `none` or `infinite`.
    pub fn as_str(self) -> &'static str {
        match self {
            Friction::Frictionless => "none",
            Friction::Frictional => "infinite",
        }
    }
}

/// A friction model resolved at compile time.
///
/// `Spin` is the per-disk angular velocity (or torque) and `Spring` the
/// per-contact history; both are `()` for [`Frictionless`].
pub trait FrictionModel: Copy + Default + Send + Sync + 'static {
    /// Angular velocity or torque of a disk: `()` or [`Real`].
    type Spin: Copy + Default + Send + Sync + std::fmt::Debug;
    /// Tangential spring $s$ of a contact: `()` or [`Real`].
    type Spring: Copy + Default + Send + Sync + std::fmt::Debug;
    /// The run-time name of this model.
    const FRICTION: Friction;

    /// Advance the spring by $ds = v_t\,dt$ and return the contact force on i
    /// and the torques on i and j (the law of [`pair_force`]).
    ///
    /// The spring is `s0 + s` (sigma0) and only `s` advances: a caller that
    /// keeps a large stored spring in `s0` accumulates small increments in
    /// `s` without losing them to the round-off of `s0`. Pass
    /// `Default::default()` as `s0` for a spring held whole in `s`.
    #[allow(clippy::too_many_arguments)]
    fn contact(
        g: &ContactGeometry,
        dv: Vec2,
        w_i: Self::Spin,
        w_j: Self::Spin,
        s0: Self::Spring,
        s: &mut Self::Spring,
        dt: Real,
        law: &ContactLaw,
    ) -> (Vec2, Self::Spin, Self::Spin);

    /// `w + c * tau`.
    fn axpy(w: Self::Spin, c: Real, tau: Self::Spin) -> Self::Spin;
    /// The spin as a number (0 for frictionless).
    fn value(w: Self::Spin) -> Real;
    /// The spring as a number (0 for frictionless).
    fn spring_value(s: Self::Spring) -> Real;
    /// A spring holding `s` (ignored for frictionless).
    fn spring_from(s: Real) -> Self::Spring;
    /// A spin (angular velocity or torque) of value `w` (ignored for
    /// frictionless).
    fn spin_from(w: Real) -> Self::Spin;
}

/// Frictionless disks: normal force only.
#[derive(Clone, Copy, Debug, Default)]
pub struct Frictionless;

/// Disks with a tangential spring and infinite friction coefficient.
#[derive(Clone, Copy, Debug, Default)]
pub struct Frictional;

impl FrictionModel for Frictionless {
    type Spin = ();
    type Spring = ();
    const FRICTION: Friction = Friction::Frictionless;

    #[inline(always)]
    fn contact(
        g: &ContactGeometry,
        dv: Vec2,
        _: (),
        _: (),
        _: (),
        _: &mut (),
        _: Real,
        law: &ContactLaw,
    ) -> (Vec2, (), ()) {
        (normal_force(g, dv, law).1, (), ())
    }
    #[inline(always)]
    fn axpy(_: (), _: Real, _: ()) {}
    #[inline(always)]
    fn value(_: ()) -> Real {
        0.0
    }
    #[inline(always)]
    fn spring_value(_: ()) -> Real {
        0.0
    }
    #[inline(always)]
    fn spring_from(_: Real) {}
    #[inline(always)]
    fn spin_from(_: Real) {}
}

impl FrictionModel for Frictional {
    type Spin = Real;
    type Spring = Real;
    const FRICTION: Friction = Friction::Frictional;

    #[inline(always)]
    fn contact(
        g: &ContactGeometry,
        dv: Vec2,
        w_i: Real,
        w_j: Real,
        s0: Real,
        s: &mut Real,
        dt: Real,
        law: &ContactLaw,
    ) -> (Vec2, Real, Real) {
        let rel = RelativeMotion { dv, w_i, w_j };
        *s += super::force::slip_rate(g, &rel) * dt;
        let p = pair_force(g, &rel, s0 + *s, law);
        (p.force_i, p.torque_i, p.torque_j)
    }
    #[inline(always)]
    fn axpy(w: Real, c: Real, tau: Real) -> Real {
        w + c * tau
    }
    #[inline(always)]
    fn value(w: Real) -> Real {
        w
    }
    #[inline(always)]
    fn spring_value(s: Real) -> Real {
        s
    }
    #[inline(always)]
    fn spring_from(s: Real) -> Real {
        s
    }
    #[inline(always)]
    fn spin_from(w: Real) -> Real {
        w
    }
}
