use crate::math::{Real, Vec2, min_image};

/// The frame of a touching (or nearly touching) pair i, j.
///
/// With $r = x_i - x_j$ (minimum image), $l = |r|$, $n = r / l$ (from j to
/// i), $t = (-n_y, n_x)$, overlap $\delta = R_i + R_j - l$ and contact arms
/// $a_i = R_i - \delta/2$, $a_j = R_j - \delta/2$ (so $a_i + a_j = l$; a
/// rigid rotation of the pair creates no tangential displacement).
/// PHYSICS.md § Contact law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Unit normal, from j to i.
    pub n: Vec2,
    /// Unit tangent, $n$ rotated by +90 degrees.
    pub t: Vec2,
    /// Centre distance $l$ (sigma0).
    pub l: Real,
    /// Overlap $\delta = R_i + R_j - l$ (sigma0); in contact while positive.
    pub delta: Real,
    /// Contact arm of i, $a_i = R_i - \delta/2$ (sigma0).
    pub arm_i: Real,
    /// Contact arm of j, $a_j = R_j - \delta/2$ (sigma0).
    pub arm_j: Real,
    /// Periodic image of j used: $r = x_i - (x_j + \mathrm{image}\,L\,\hat x)$.
    pub image: i32,
}

/// Geometry of the pair (i, j) in a strip of width `width` periodic in x.
///
/// Returns `None` when the centres coincide (no normal is defined).
#[inline]
pub fn contact_geometry(
    x_i: Vec2,
    r_i: Real,
    x_j: Vec2,
    r_j: Real,
    width: Real,
) -> Option<ContactGeometry> {
    let (dx, image) = min_image(x_i.x - x_j.x, width);
    let r = Vec2::new(dx, x_i.y - x_j.y);
    let l = r.norm();
    if l == 0.0 || !l.is_finite() {
        return None;
    }
    let n = r / l;
    let delta = r_i + r_j - l;
    Some(ContactGeometry {
        n,
        t: Vec2::new(-n.y, n.x),
        l,
        delta,
        arm_i: r_i - 0.5 * delta,
        arm_j: r_j - 0.5 * delta,
        image,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swapping_i_and_j_flips_n_and_keeps_delta() {
        let a = Vec2::new(0.2, 1.0);
        let b = Vec2::new(19.7, 0.4);
        let g = contact_geometry(a, 0.5, b, 0.45, 20.0).unwrap();
        let h = contact_geometry(b, 0.45, a, 0.5, 20.0).unwrap();
        assert!((g.n + h.n).norm() < 1e-15);
        assert!((g.delta - h.delta).abs() < 1e-15);
        assert!((g.arm_i + g.arm_j - g.l).abs() < 1e-15);
        assert_eq!(g.image, -1);
        assert_eq!(h.image, 1);
        // across the boundary: dx = 0.5, dy = 0.6
        assert!((g.l - (0.25f64 + 0.36).sqrt()).abs() < 1e-12);
        assert!((g.t.dot(&g.n)).abs() < 1e-15);
    }
}
