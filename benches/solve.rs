//! The response pipeline stage by stage on an N = 1200, L = 60 pile:
//! assembly, symbolic analysis, numeric factorization, solve (one site and
//! all 60 sites), and the same matrix factorized by sprs-ldl and by
//! nalgebra-sparse's Cholesky for comparison.
//!
//! The pile: `$ISOPILE_BENCH_PILE` if set, else the bundled
//! `data/piles/response-frictionless-kn1e6.json`, else one settled here
//! (N = 1200, L = 60, k_n = 1e4, frictionless, about a minute).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;

use isopile::dem::settle;
use isopile::network::{ContactNetwork, RattlerRule};
use isopile::pile::{ImportFormat, Origin, Pile, Recipe, read_pile};
use isopile::response::{ResponseParams, Site, center_site, push_floor_disk};
use isopile::solve::{self, SolveParams, Supernodal};
use isopile::stiffness::{self, StiffnessParams, Tangential};

fn bench_pile() -> Pile {
    let path = std::env::var_os("ISOPILE_BENCH_PILE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("data/piles/response-frictionless-kn1e6.json")
        });
    if let Ok(f) = std::fs::File::open(&path) {
        eprintln!("bench pile: {}", path.display());
        return read_pile(std::io::BufReader::new(f)).expect("bench pile reads");
    }
    eprintln!(
        "bench pile: settling N = 1200, L = 60, k_n = 1e4 (no {})",
        path.display()
    );
    let scene = Recipe {
        n: 1200,
        width: 60,
        k_n: 1e4,
        ..Recipe::default()
    };
    let (what, law, params) = scene.resolve().expect("a valid scene");
    settle(&what, &law, &params, &mut |_| {})
        .expect("settles")
        .pile
}

fn stages(c: &mut Criterion) {
    let pile = bench_pile();
    for (name, tangential) in [
        ("frictionless", Tangential::Off),
        ("frictional-response", Tangential::On),
    ] {
        let sp = StiffnessParams {
            tangential,
            ..Default::default()
        };
        let frictional = sp.frictional(pile.law.friction);
        let rule = if frictional {
            RattlerRule::Frictional
        } else {
            RattlerRule::Frictionless
        };
        let net = ContactNetwork::from_pile(&pile, rule).unwrap();
        let k = stiffness::assemble(&net, &pile.law, pile.law.friction, &sp).unwrap();
        if !k.symmetric {
            continue;
        }
        let n = k.dofs.n_dof();
        let params = SolveParams::default();
        let mut g = c.benchmark_group(format!("respond-{name}-n_dof{n}"));
        g.sample_size(20);
        g.bench_function("network", |b| {
            b.iter(|| ContactNetwork::from_pile(black_box(&pile), rule).unwrap())
        });
        g.bench_function("assembly", |b| {
            b.iter(|| {
                stiffness::assemble(black_box(&net), &pile.law, pile.law.friction, &sp).unwrap()
            })
        });
        g.bench_function("faer-analysis", |b| {
            b.iter(|| solve::analyze(black_box(k.ff.as_ref()), solve::Kind::Ldlt).unwrap())
        });
        let a = solve::analyze(k.ff.as_ref(), solve::Kind::Ldlt).unwrap();
        g.bench_function("faer-ldlt-factorization", |b| {
            b.iter(|| {
                let f = solve::factorize(&a, black_box(k.ff.as_ref()), &params).unwrap();
                black_box(f.pivots.min_ratio)
            })
        });
        let f = solve::factorize(&a, k.ff.as_ref(), &params).unwrap();
        let site = center_site(&pile);
        let one = solve::columns(n, &[k.push_rhs(site).unwrap()]);
        let all_cols: Vec<Vec<f64>> = (0..pile.floor.len() as u32)
            .map(|s| k.push_rhs(s).unwrap())
            .collect();
        let all = solve::columns(n, &all_cols);
        g.bench_function("solve-1-site-refined", |b| {
            b.iter(|| solve::solve_refined(&f, k.ff.as_ref(), black_box(&one), &params).unwrap())
        });
        g.bench_function("solve-all-sites-refined", |b| {
            b.iter(|| solve::solve_refined(&f, k.ff.as_ref(), black_box(&all), &params).unwrap())
        });
        let a_sn =
            solve::analyze_with(k.ff.as_ref(), solve::Kind::Ldlt, Supernodal::Always).unwrap();
        let f_sn = solve::factorize(&a_sn, k.ff.as_ref(), &params).unwrap();
        g.bench_function("supernodal-factorization", |b| {
            b.iter(|| {
                solve::factorize(&a_sn, black_box(k.ff.as_ref()), &params)
                    .unwrap()
                    .pivots
                    .min_ratio
            })
        });
        g.bench_function("supernodal-solve-all-sites-refined", |b| {
            b.iter(|| solve::solve_refined(&f_sn, k.ff.as_ref(), black_box(&all), &params).unwrap())
        });
        g.bench_function("solve-1-site-plain", |b| {
            b.iter(|| {
                let mut x: Mat<f64> = one.clone();
                f.solve_in_place(x.as_mut());
                x
            })
        });

        // the same matrix for the other libraries
        let kr = k.ff.as_ref();
        let mut tri = sprs::TriMat::new((n, n));
        for j in 0..n {
            for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
                tri.add_triplet(i, j, v);
            }
        }
        let csc: sprs::CsMat<f64> = tri.to_csc();
        g.bench_function("sprs-ldl-rcm-symbolic+numeric", |b| {
            b.iter(|| {
                sprs_ldl::Ldl::new()
                    .check_symmetry(sprs::SymmetryCheck::DontCheckSymmetry)
                    .fill_in_reduction(sprs::FillInReduction::ReverseCuthillMcKee)
                    .numeric(black_box(csc.view()))
                    .unwrap()
            })
        });
        let sym = sprs_ldl::Ldl::new()
            .check_symmetry(sprs::SymmetryCheck::DontCheckSymmetry)
            .fill_in_reduction(sprs::FillInReduction::ReverseCuthillMcKee)
            .symbolic(csc.view());
        eprintln!(
            "{name}: n = {n}, nnz(K) = {}, nnz(L) faer AMD = {:?}, sprs-ldl RCM = {}",
            k.nnz(),
            a.nnz_l(),
            sym.nnz()
        );
        g.bench_function("sprs-ldl-rcm-numeric", |b| {
            b.iter(|| sym.clone().factor(black_box(csc.view())).unwrap())
        });

        // nalgebra-sparse: no fill-reducing ordering of its own; give it
        // the natural order and faer's AMD order
        let to_na = |perm: Option<&[usize]>| {
            let inv: Vec<usize> = match perm {
                Some(p) => {
                    let mut inv = vec![0; n];
                    for (new, &old) in p.iter().enumerate() {
                        inv[old] = new;
                    }
                    inv
                }
                None => (0..n).collect(),
            };
            let mut coo = nalgebra_sparse::CooMatrix::new(n, n);
            for j in 0..n {
                for (&i, &v) in kr.row_idx_of_col_raw(j).iter().zip(kr.val_of_col(j)) {
                    coo.push(inv[i], inv[j], v);
                }
            }
            nalgebra_sparse::CscMatrix::from(&coo)
        };
        let natural = to_na(None);
        g.bench_function("nalgebra-sparse-cholesky-natural", |b| {
            b.iter(|| {
                nalgebra_sparse::factorization::CscCholesky::factor(black_box(&natural)).unwrap()
            })
        });
        let amd_fwd = solve::amd_order(k.ff.as_ref());
        let permuted = to_na(Some(&amd_fwd));
        g.bench_function("nalgebra-sparse-cholesky-faer-amd-order", |b| {
            b.iter(|| {
                nalgebra_sparse::factorization::CscCholesky::factor(black_box(&permuted)).unwrap()
            })
        });
        g.finish();
    }

    // the whole command, one site vs all sites
    let mut g = c.benchmark_group("respond-pipeline");
    g.sample_size(10);
    for (label, site) in [("center", Site::Center), ("all", Site::All)] {
        let p = ResponseParams {
            site,
            ..Default::default()
        };
        g.bench_function(format!("push_floor_disk-{label}"), |b| {
            b.iter(|| push_floor_disk(black_box(&pile), &p).unwrap())
        });
    }
    g.finish();
}

/// A crystalline pile, `width` x `rows`: a triangular lattice of constant
/// 1 resting on the floor, radii $0.5 + U[3, 5] \cdot 10^{-4}$, so every
/// lattice neighbour overlaps. Not a settled pile (settling 1e5 disks takes
/// hours on these machines), but a stiffness matrix of the same size and
/// sparsity.
fn lattice_pile(width: u32, rows: usize) -> Pile {
    use isopile::pile::Disk;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let dy = 3f64.sqrt() / 2.0;
    let floor: Vec<Disk> = (0..width)
        .map(|k| Disk {
            x: k as f64 + 0.5,
            y: 0.0,
            radius: 0.5,
            mass: 1.0,
        })
        .collect();
    let mut mobile = Vec::new();
    for row in 0..rows {
        for k in 0..width {
            let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
            let x = (k as f64 + 0.5 + shift).rem_euclid(width as f64);
            let r = 0.5 + 3e-4 + 2e-4 * rng.random::<f64>();
            mobile.push(Disk {
                x,
                y: 1.0 - 1e-3 + row as f64 * dy,
                radius: r,
                mass: 4.0 * r * r,
            });
        }
    }
    let law = isopile::law::ContactLaw::frictionless(1e3);
    Pile {
        width: width as f64,
        floor,
        origin: Origin::Imported {
            format: ImportFormat::Csv,
            source: Some("synthetic lattice".into()),
            warnings: Vec::new(),
        },
        mobile,
        contacts: Vec::new(),
        law,
        isopile_version: "bench".into(),
    }
}

/// Large piles (1e5 disks, wide and deep), only with `ISOPILE_BENCH_LARGE=1`.
fn large(c: &mut Criterion) {
    if std::env::var_os("ISOPILE_BENCH_LARGE").is_none() {
        return;
    }
    for (label, width, rows) in [
        ("wide-5000x20", 5000u32, 20usize),
        ("deep-316x316", 316, 316),
    ] {
        let pile = lattice_pile(width, rows);
        let sp = StiffnessParams::default();
        let net = ContactNetwork::from_pile(&pile, RattlerRule::Frictionless).unwrap();
        let k = stiffness::assemble(&net, &pile.law, pile.law.friction, &sp).unwrap();
        let params = SolveParams::default();
        let a = solve::analyze(k.ff.as_ref(), solve::Kind::Ldlt).unwrap();
        eprintln!(
            "{label}: N = {}, n_dof = {}, nnz(K) = {}, nnz(L) = {:?}, {}",
            pile.mobile.len(),
            k.dofs.n_dof(),
            k.nnz(),
            a.nnz_l(),
            a.kind()
        );
        let mut g = c.benchmark_group(format!("large-{label}"));
        g.sample_size(10);
        g.bench_function("assembly", |b| {
            b.iter(|| {
                stiffness::assemble(black_box(&net), &pile.law, pile.law.friction, &sp).unwrap()
            })
        });
        g.bench_function("faer-analysis", |b| {
            b.iter(|| solve::analyze(black_box(k.ff.as_ref()), solve::Kind::Ldlt).unwrap())
        });
        g.bench_function("faer-ldlt-factorization", |b| {
            b.iter(|| {
                solve::factorize(&a, black_box(k.ff.as_ref()), &params)
                    .unwrap()
                    .pivots
                    .min_ratio
            })
        });
        g.bench_function("faer-analysis+factorization", |b| {
            b.iter(|| {
                let a = solve::analyze(black_box(k.ff.as_ref()), solve::Kind::Ldlt).unwrap();
                solve::factorize(&a, k.ff.as_ref(), &params)
                    .unwrap()
                    .pivots
                    .min_ratio
            })
        });
        g.bench_function("faer-analysis+factorization-supernodal", |b| {
            b.iter(|| {
                let a = solve::analyze_with(
                    black_box(k.ff.as_ref()),
                    solve::Kind::Ldlt,
                    Supernodal::Always,
                )
                .unwrap();
                solve::factorize(&a, k.ff.as_ref(), &params)
                    .unwrap()
                    .pivots
                    .min_ratio
            })
        });
        let f = solve::factorize(&a, k.ff.as_ref(), &params).unwrap();
        let one = solve::columns(k.dofs.n_dof(), &[k.push_rhs(width / 2 - 1).unwrap()]);
        g.bench_function("solve-1-site-refined", |b| {
            b.iter(|| solve::solve_refined(&f, k.ff.as_ref(), black_box(&one), &params).unwrap())
        });
        g.finish();
    }
}

criterion_group!(benches, stages, large);
criterion_main!(benches);
