use super::Prestress;
use crate::geometry::ContactGeometry;
use crate::math::Real;

/// The element block of one contact on $(u_{ix}, u_{iy}, \theta_i, u_{jx},
/// u_{jy}, \theta_j)$; for frictionless responses only rows and columns
/// 0, 1, 3, 4 are used.
pub type ElementBlock = [[Real; 6]; 6];

/// Local indices of the translations of i (+) and j (-): $dr = du_i - du_j$.
const TRANS: [(usize, usize, Real); 4] = [(0, 0, 1.0), (1, 1, 1.0), (3, 0, -1.0), (4, 1, -1.0)];

/// Material part $k_n b_n b_n^\top + k_t b_t b_t^\top$ with
/// $b_n = (n, 0, -n, 0)$ and $b_t = (t, -a_i, -t, -a_j)$
/// (PHYSICS.md § Static linear response).
pub fn material_block(g: &ContactGeometry, k_n: Real, k_t: Real) -> ElementBlock {
    let b_n = [g.n.x, g.n.y, 0.0, -g.n.x, -g.n.y, 0.0];
    let b_t = [g.t.x, g.t.y, -g.arm_i, -g.t.x, -g.t.y, -g.arm_j];
    let mut k = [[0.0; 6]; 6];
    for p in 0..6 {
        for q in 0..6 {
            // NOTE: products of the two b entries first, so the block is
            // exactly symmetric.
            k[p][q] = k_n * (b_n[p] * b_n[q]) + k_t * (b_t[p] * b_t[q]);
        }
    }
    k
}

/// Geometric (prestress) part of the tangent, from the rotation of the
/// contact frame and the change of the arms under the existing forces
/// $f_n = k_n \delta$ and $f_t = -k_t s$.
///
/// Derivation, with $r = x_i - x_j$, $dr = du_i - du_j$:
/// - $dn = (t t^\top / l)\,dr$ and $dt = -(n t^\top / l)\,dr$ (t is n turned
///   by 90 degrees), so the force on i, $F_i = f_n n + f_t t$, changes at
///   fixed $f_n, f_t$ by $[(f_n/l)\, t t^\top - (f_t/l)\, n t^\top]\,dr$;
/// - $d\delta = -n \cdot dr$, so the arms $a = R - \delta/2$ change by
///   $n \cdot dr / 2$ and the torques $\tau = -a f_t$ by
///   $-(f_t/2)\, n \cdot dr$ on both disks.
///
/// $K = -d(\text{force}, \text{torque})/dq$, so the block is
/// $E^\top [-(f_n/l)\, t t^\top + (f_t/l)\, n t^\top] E$ on the translations
/// ($E\,dq = dr$) plus the rows $(f_t/2)\, n^\top E$ for $\theta_i$ and
/// $\theta_j$. It is symmetric if and only if $f_t = 0$. The changes of
/// $f_n$ and $f_t$ themselves ($d\delta$ and $ds = b_t \cdot dq$) make the
/// material part.
pub fn geometric_block(g: &ContactGeometry, f_n: Real, f_t: Real) -> ElementBlock {
    let (n, t, l) = (g.n, g.t, g.l);
    let g2 = |a: usize, b: usize| -(f_n / l) * (t[a] * t[b]) + (f_t / l) * (n[a] * t[b]);
    let mut k = [[0.0; 6]; 6];
    for &(p, a, sp) in &TRANS {
        for &(q, b, sq) in &TRANS {
            k[p][q] = sp * sq * g2(a, b);
        }
        // theta rows: (f_t / 2) n . dr
        for row in [2, 5] {
            k[row][p] = 0.5 * f_t * n[a] * sp;
        }
    }
    k
}

/// The whole element block: material part, plus the geometric part when
/// `prestress` is on, for a contact with overlap `g.delta` and spring `s`.
pub fn contact_block(
    g: &ContactGeometry,
    s: Real,
    k_n: Real,
    k_t: Real,
    prestress: Prestress,
) -> ElementBlock {
    let mut k = material_block(g, k_n, k_t);
    if prestress == Prestress::On {
        add_geometric(&mut k, g, k_n * g.delta, -k_t * s);
    }
    k
}

/// Add the [`geometric_block`] at forces `f_n`, `f_t` to the block `k` (a
/// material block: [`contact_block`] from one already computed).
pub fn add_geometric(k: &mut ElementBlock, g: &ContactGeometry, f_n: Real, f_t: Real) {
    let kg = geometric_block(g, f_n, f_t);
    for p in 0..6 {
        for q in 0..6 {
            k[p][q] += kg[p][q];
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::contact_geometry;
    use crate::law::{ContactLaw, FrictionModel, Frictional, Frictionless};
    use crate::math::Vec2;

    /// A pair (i, j) in a strip of width `width`, with spring s0.
    #[derive(Clone, Copy)]
    pub(crate) struct PairCase {
        pub x_i: Vec2,
        pub r_i: Real,
        pub x_j: Vec2,
        pub r_j: Real,
        pub width: Real,
        pub s0: Real,
    }

    /// Generalized force $(F_i, \tau_i, -F_i, \tau_j)$ after displacing by
    /// `dq`, from the DEM's own contact routine: one step of length 1 with
    /// velocity `dq`, so the spring is updated exactly as the DEM does,
    /// $ds = v_t\,dt$ with $v_t$ at the displaced geometry.
    pub(crate) fn dem_force(
        c: &PairCase,
        dq: &[Real; 6],
        law: &ContactLaw,
        frictional: bool,
    ) -> [Real; 6] {
        let xi = c.x_i + Vec2::new(dq[0], dq[1]);
        let xj = c.x_j + Vec2::new(dq[3], dq[4]);
        let g = contact_geometry(xi, c.r_i, xj, c.r_j, c.width).unwrap();
        let dv = Vec2::new(dq[0] - dq[3], dq[1] - dq[4]);
        let law = law.undamped();
        let (f, ti, tj) = if frictional {
            let mut s = c.s0;
            Frictional::contact(&g, dv, dq[2], dq[5], 0.0, &mut s, 1.0, &law)
        } else {
            let (f, (), ()) = Frictionless::contact(&g, dv, (), (), (), &mut (), 1.0, &law);
            (f, 0.0, 0.0)
        };
        [f.x, f.y, ti, -f.x, -f.y, tj]
    }

    /// Central differences $-\partial G / \partial q$ with step `h`.
    pub(crate) fn fd_block(
        c: &PairCase,
        law: &ContactLaw,
        frictional: bool,
        h: Real,
    ) -> ElementBlock {
        let mut k = [[0.0; 6]; 6];
        for q in 0..6 {
            let mut dq = [0.0; 6];
            dq[q] = h;
            let fp = dem_force(c, &dq, law, frictional);
            dq[q] = -h;
            let fm = dem_force(c, &dq, law, frictional);
            for p in 0..6 {
                k[p][q] = -(fp[p] - fm[p]) / (2.0 * h);
            }
        }
        k
    }

    fn max_abs(k: &ElementBlock) -> Real {
        k.iter().flatten().fold(0.0, |a: Real, &b| a.max(b.abs()))
    }

    #[track_caller]
    fn assert_close(a: &ElementBlock, b: &ElementBlock, idx: &[usize], rel: Real) {
        let scale = max_abs(b);
        for &p in idx {
            for &q in idx {
                let d = (a[p][q] - b[p][q]).abs();
                assert!(
                    d <= rel * scale,
                    "entry ({p},{q}): {} vs fd {} (scale {scale})",
                    a[p][q],
                    b[p][q]
                );
            }
        }
    }

    fn cases() -> Vec<PairCase> {
        vec![
            // an ordinary loaded contact, tilted
            PairCase {
                x_i: Vec2::new(1.3, 1.1),
                r_i: 0.5,
                x_j: Vec2::new(0.6, 0.4),
                r_j: 0.5,
                width: 20.0,
                s0: 3e-3,
            },
            // across the periodic boundary, heavy overlap, negative spring
            PairCase {
                x_i: Vec2::new(0.1, 0.9),
                r_i: 0.45,
                x_j: Vec2::new(19.4, 0.3),
                r_j: 0.5,
                width: 20.0,
                s0: -1e-2,
            },
        ]
    }

    const ALL: [usize; 6] = [0, 1, 2, 3, 4, 5];
    const TR: [usize; 4] = [0, 1, 3, 4];

    #[test]
    fn frictionless_with_prestress_is_the_tangent_of_the_dem_law() {
        let law = ContactLaw::frictionless(1e4);
        for c in cases() {
            let g = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
            assert!(g.delta > 0.0);
            let k = contact_block(&g, 0.0, law.k_n, 0.0, Prestress::On);
            assert_close(&k, &fd_block(&c, &law, false, 1e-6), &TR, 1e-6);
            for &p in &TR {
                for &q in &TR {
                    assert_eq!(k[p][q], k[q][p], "frictionless block must be symmetric");
                }
            }
        }
    }

    #[test]
    fn frictional_with_prestress_is_the_tangent_of_the_dem_law() {
        let law = ContactLaw::frictional(1e4);
        for c in cases() {
            let g = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
            let k = contact_block(&g, c.s0, law.k_n, law.k_t, Prestress::On);
            assert_close(&k, &fd_block(&c, &law, true, 1e-6), &ALL, 1e-6);
            // and it is not symmetric when f_t != 0
            assert!((k[2][0] - k[0][2]).abs() > 1e-6 * max_abs(&k));
        }
    }

    #[test]
    fn frictional_response_of_a_frictionless_contact_is_the_tangent_with_s_zero() {
        // the pile was frictionless: s = 0, k_t = 0.2 k_n
        let law = ContactLaw::frictional(1e4);
        for mut c in cases() {
            c.s0 = 0.0;
            let g = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
            let k = contact_block(&g, 0.0, law.k_n, law.k_t, Prestress::On);
            assert_close(&k, &fd_block(&c, &law, true, 1e-6), &ALL, 1e-6);
            for p in 0..6 {
                for q in 0..6 {
                    assert!(
                        (k[p][q] - k[q][p]).abs() <= 1e-12 * max_abs(&k),
                        "s = 0 block is symmetric"
                    );
                }
            }
        }
    }

    /// Without prestress, K is the material part only. Two checks:
    /// (1) at a contact that just touches ($\delta = 0$, $s = 0$, so
    /// $f_n = f_t = 0$) the full tangent of the DEM law has no geometric
    /// part, and the material block must equal its finite differences;
    /// (2) at a loaded contact, material = full - geometric, and the
    /// material block equals the finite differences of the law with the
    /// frame $n, t$ and the arms frozen at the reference geometry.
    #[test]
    fn material_part_without_prestress() {
        for (law, fr) in [
            (ContactLaw::frictionless(1e4), false),
            (ContactLaw::frictional(1e4), true),
        ] {
            let idx: &[usize] = if fr { &ALL } else { &TR };
            // (1) just touching
            let mut c = cases()[0];
            let l = (c.x_i - c.x_j).norm();
            c.r_j = l - c.r_i;
            c.s0 = 0.0;
            let g = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
            assert!(g.delta.abs() < 1e-15);
            let km = contact_block(&g, 0.0, law.k_n, law.k_t, Prestress::Off);
            assert_close(&km, &fd_block(&c, &law, fr, 1e-6), idx, 1e-6);
            // (2) loaded contact, frozen frame
            for c in cases() {
                let g0 = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
                let frozen = |dq: &[Real; 6]| -> [Real; 6] {
                    let dr = Vec2::new(dq[0] - dq[3], dq[1] - dq[4]);
                    let delta = g0.delta - g0.n.dot(&dr);
                    let s = c.s0 + dr.dot(&g0.t) - g0.arm_i * dq[2] - g0.arm_j * dq[5];
                    let f_t = if fr { -law.k_t * s } else { 0.0 };
                    let f = law.k_n * delta * g0.n + f_t * g0.t;
                    [f.x, f.y, -g0.arm_i * f_t, -f.x, -f.y, -g0.arm_j * f_t]
                };
                let h = 1e-6;
                let mut kfd = [[0.0; 6]; 6];
                for q in 0..6 {
                    let mut dq = [0.0; 6];
                    dq[q] = h;
                    let fp = frozen(&dq);
                    dq[q] = -h;
                    let fm = frozen(&dq);
                    for p in 0..6 {
                        kfd[p][q] = -(fp[p] - fm[p]) / (2.0 * h);
                    }
                }
                let km = contact_block(&g0, c.s0, law.k_n, law.k_t, Prestress::Off);
                assert_close(&km, &kfd, idx, 1e-6);
                let kf = contact_block(&g0, c.s0, law.k_n, law.k_t, Prestress::On);
                let kg = geometric_block(&g0, law.k_n * g0.delta, -law.k_t * c.s0);
                for p in 0..6 {
                    for q in 0..6 {
                        assert!((kf[p][q] - kg[p][q] - km[p][q]).abs() <= 1e-12 * law.k_n);
                    }
                }
            }
        }
    }

    #[test]
    fn a_wrong_sign_in_the_geometric_part_fails_the_check() {
        // The check can fail: flipping the sign of the prestress term is
        // caught (the normal prestress term is f_n / l ~ k_n delta).
        let law = ContactLaw::frictionless(1e4);
        let c = cases()[1];
        let g = contact_geometry(c.x_i, c.r_i, c.x_j, c.r_j, c.width).unwrap();
        let mut k = material_block(&g, law.k_n, 0.0);
        let kg = geometric_block(&g, law.k_n * g.delta, 0.0);
        for p in 0..6 {
            for q in 0..6 {
                k[p][q] -= kg[p][q];
            }
        }
        let kfd = fd_block(&c, &law, false, 1e-6);
        let scale = max_abs(&kfd);
        let worst = TR
            .iter()
            .flat_map(|&p| TR.iter().map(move |&q| (p, q)))
            .map(|(p, q)| (k[p][q] - kfd[p][q]).abs())
            .fold(0.0, Real::max);
        assert!(worst > 1e-3 * scale, "{worst}");
    }
}
