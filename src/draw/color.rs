//! Colours: the paper's response classes, a colour scale for continuous
//! quantities, and a palette for rigid clusters.

use plotters::style::RGBColor;

use crate::math::Real;

/// Red, for $|d| \ge 1$ and the pushed disk (paper Fig. 5).
pub const RED: RGBColor = RGBColor(220, 20, 20);
/// Green, for $0.5 \le |d| < 1$ (paper Fig. 5).
pub const GREEN: RGBColor = RGBColor(20, 160, 40);
/// Black, for $0.1 \le |d| < 0.5$ (paper Fig. 5) and frictionless force chains.
pub const BLACK: RGBColor = RGBColor(0, 0, 0);
/// Outline of a mobile disk.
pub const OUTLINE: RGBColor = RGBColor(150, 150, 150);
/// Fill of a floor disk.
pub const FLOOR: RGBColor = RGBColor(110, 110, 110);
/// A contact drawn without a quantity on it.
pub const CONTACT: RGBColor = RGBColor(90, 90, 90);
/// Hatching of a rattler.
pub const HATCH: RGBColor = RGBColor(150, 60, 20);
/// Arrows of a soft mode.
pub const MODE: RGBColor = RGBColor(30, 70, 170);
/// Fill of a disk in a small rigid cluster (beyond the palette).
pub const SMALL_CLUSTER: RGBColor = RGBColor(215, 215, 215);
/// The periodic boundary.
pub const BOUNDARY: RGBColor = RGBColor(200, 200, 200);
/// Text.
pub const TEXT: RGBColor = RGBColor(20, 20, 20);

/// Colour of the paper's class `k` ([`super::class`]).
pub fn class_color(k: usize) -> RGBColor {
    [RED, GREEN, BLACK][k.min(2)]
}

/// Stops of the continuous scale: dark blue, teal, green, orange, red,
/// all dark enough to read on white.
const STOPS: [(u8, u8, u8); 5] = [
    (40, 40, 150),
    (20, 130, 190),
    (40, 160, 60),
    (235, 150, 20),
    (200, 20, 20),
];

/// The continuous scale at `t` in $[0, 1]$ (clamped; NaN is 0).
pub fn scale_color(t: Real) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let u = t * (STOPS.len() - 1) as Real;
    let k = (u.floor() as usize).min(STOPS.len() - 2);
    let f = u - k as Real;
    let mix = |a: u8, b: u8| (a as Real + f * (b as Real - a as Real)).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A logarithmic colour scale from `lo` to `hi` (both positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogScale {
    /// Value at the bottom of the scale.
    pub lo: Real,
    /// Value at the top of the scale.
    pub hi: Real,
}

impl LogScale {
    /// The decades around `values` (positive ones only): from the decade
    /// below the 5th percentile to the decade above the largest, at least
    /// one decade and at most `max_decades`, whole powers of ten. `None`
    /// without a positive finite value.
    pub fn around(values: impl Iterator<Item = Real>, max_decades: i32) -> Option<LogScale> {
        let mut v: Vec<Real> = values.filter(|x| x.is_finite() && *x > 0.0).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(|a, b| a.total_cmp(b));
        let p05 = v[(v.len() - 1) / 20];
        let max = v[v.len() - 1];
        let top = max.log10().ceil() as i32;
        let bottom = (p05.log10().floor() as i32).clamp(top - max_decades, top - 1);
        Some(LogScale {
            lo: 10f64.powi(bottom),
            hi: 10f64.powi(top),
        })
    }

    /// Position of `v` on the scale, in $[0, 1]$ (clamped; 0 for $v \le 0$).
    pub fn t(&self, v: Real) -> Real {
        if v <= 0.0 || v.is_nan() {
            return 0.0;
        }
        ((v / self.lo).log10() / (self.hi / self.lo).log10()).clamp(0.0, 1.0)
    }

    /// Colour of `v`.
    pub fn color(&self, v: Real) -> RGBColor {
        scale_color(self.t(v))
    }
}

/// Colours of the largest rigid clusters, in order (Tableau-like, readable
/// with black outlines and red hatching beside them).
pub const CLUSTER_PALETTE: [RGBColor; 8] = [
    RGBColor(120, 170, 220),
    RGBColor(250, 180, 110),
    RGBColor(140, 210, 130),
    RGBColor(230, 140, 150),
    RGBColor(190, 160, 220),
    RGBColor(200, 170, 140),
    RGBColor(120, 210, 210),
    RGBColor(200, 200, 110),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_runs_from_the_first_stop_to_the_last() {
        assert_eq!(scale_color(0.0), RGBColor(40, 40, 150));
        assert_eq!(scale_color(1.0), RGBColor(200, 20, 20));
        assert_eq!(scale_color(-3.0), scale_color(0.0));
        assert_eq!(scale_color(Real::NAN), scale_color(0.0));
        assert_eq!(scale_color(0.5), RGBColor(40, 160, 60));
    }

    #[test]
    fn log_scales_are_whole_decades() {
        let s = LogScale::around([0.03, 0.2, 4.0].into_iter(), 6).unwrap();
        assert_eq!((s.lo, s.hi), (0.01, 10.0));
        assert!((s.t(0.1) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.t(0.0), 0.0);
        assert_eq!(s.t(1e9), 1.0);
        // one value: one decade
        let s = LogScale::around([1.0].into_iter(), 6).unwrap();
        assert_eq!((s.lo, s.hi), (0.1, 1.0));
        // capped at max_decades
        let s = LogScale::around([1e-12, 1e-12, 1.0].into_iter(), 4).unwrap();
        assert_eq!((s.lo, s.hi), (1e-4, 1.0));
        assert!(LogScale::around([0.0, -1.0, Real::NAN].into_iter(), 4).is_none());
    }
}
