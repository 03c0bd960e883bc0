//! Histogram of $\zeta = |f_t| / f_n$ (paper Fig. 4).

use crate::law::ContactLaw;
use crate::math::Real;
use crate::network::NetContact;

/// Lower edge of the first bin.
pub const ZETA_MIN: Real = 1e-4;
/// Upper edge of the last bin (issue 4: "up to 1e4").
pub const ZETA_MAX: Real = 1e4;
/// Logarithmic bins per decade.
pub const ZETA_BINS_PER_DECADE: usize = 4;

/// Counts of $\zeta$ per logarithmic bin, over every contact of the
/// network (rattlers' contacts included), with $f_n = k_n \delta$ and
/// $f_t = -k_t s$ (PHYSICS.md § Static linear response). Serialized as
/// is in a study's records ([`crate::study::ZetaRecord`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZetaHistogram {
    /// Bin edges, `counts.len() + 1` of them, from [`ZETA_MIN`] to
    /// [`ZETA_MAX`].
    pub edges: Vec<Real>,
    /// Contacts per bin $[e_k, e_{k+1})$.
    pub counts: Vec<u64>,
    /// Contacts with $\zeta <$ [`ZETA_MIN`] (including $f_t = 0$).
    pub below: u64,
    /// Contacts with $\zeta \ge$ [`ZETA_MAX`].
    pub above: u64,
    /// Largest $\zeta$ seen (0 if there are no contacts).
    pub max: Real,
}

/// The $\zeta$ histogram of `contacts` under `law`.
pub fn zeta_histogram<'a>(
    contacts: impl Iterator<Item = &'a NetContact>,
    law: &ContactLaw,
) -> ZetaHistogram {
    let decades = (ZETA_MAX / ZETA_MIN).log10().round() as usize;
    let nb = decades * ZETA_BINS_PER_DECADE;
    let edges: Vec<Real> = (0..=nb)
        .map(|k| ZETA_MIN * 10f64.powf(k as Real / ZETA_BINS_PER_DECADE as Real))
        .collect();
    let mut h = ZetaHistogram {
        edges,
        counts: vec![0; nb],
        below: 0,
        above: 0,
        max: 0.0,
    };
    for c in contacts {
        let f_n = law.k_n * c.geom.delta;
        let f_t = -law.k_t * c.s;
        let zeta = f_t.abs() / f_n;
        h.max = h.max.max(zeta);
        if zeta < ZETA_MIN {
            h.below += 1;
        } else if zeta >= ZETA_MAX {
            h.above += 1;
        } else {
            let k = ((zeta / ZETA_MIN).log10() * ZETA_BINS_PER_DECADE as Real).floor() as usize;
            h.counts[k.min(nb - 1)] += 1;
        }
    }
    h
}
