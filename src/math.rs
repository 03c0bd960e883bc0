//! Scalar and vector aliases, and the periodic minimum image.
//!
//! Units throughout the crate (PHYSICS.md § Units): lengths in sigma0 (the
//! largest diameter), masses in m0 (the mass of a disk of diameter sigma0),
//! accelerations in g, so time is in sqrt(sigma0 / g) and stiffness in
//! m0 g / sigma0.

/// The floating-point type of every physical quantity.
pub type Real = f64;

/// A 2D vector (position, velocity, force), x horizontal and y up.
pub type Vec2 = nalgebra::Vector2<Real>;

/// Minimum image of a horizontal separation `dx` in a strip periodic in x
/// with width `width`: the representative of `dx` modulo `width` in
/// $[-L/2, L/2)$, returned together with the number of widths added.
///
/// `x_i - (x_j + image * width)` is the minimum-image separation, so `image`
/// is the periodic image of disk j that touches disk i.
#[inline]
pub fn min_image(dx: Real, width: Real) -> (Real, i32) {
    let k = (dx / width + 0.5).floor();
    (dx - k * width, k as i32)
}

/// Wrap a horizontal coordinate into $[0, L)$.
#[inline]
pub fn wrap_x(x: Real, width: Real) -> Real {
    let w = x - width * (x / width).floor();
    // NOTE: for x a tiny negative number, x - L*floor(x/L) rounds to exactly L.
    if w >= width { w - width } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_image_is_the_same_whichever_way_you_wrap() {
        let l = 20.0;
        for &dx in &[0.3, -0.3, 9.9, -9.9, 10.1, -10.1, 19.7, -19.7, 40.2] {
            let (a, _) = min_image(dx, l);
            let (b, _) = min_image(dx + 3.0 * l, l);
            let (c, _) = min_image(dx - 2.0 * l, l);
            assert!((a - b).abs() < 1e-12 && (a - c).abs() < 1e-12);
            assert!((-l / 2.0..l / 2.0).contains(&a), "{dx} -> {a}");
        }
        let (d, k) = min_image(19.5, l);
        assert!((d + 0.5).abs() < 1e-12);
        assert_eq!(k, 1);
    }

    #[test]
    fn wrap_stays_in_range() {
        for &x in &[-1e-18, -0.5, 0.0, 19.999, 20.0, 41.0] {
            let w = wrap_x(x, 20.0);
            assert!((0.0..20.0).contains(&w), "{x} -> {w}");
        }
    }
}
