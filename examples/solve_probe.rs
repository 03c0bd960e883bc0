//! Time every stage of `isopile solve`'s nested-dissection analysis and
//! its factorization on a Matrix Market matrix, with knobs to try:
//! METIS options and faer's supernode relaxation.
//!
//! ```text
//! cargo run --release --example solve_probe -- A.mtx
//! METIS="niter=3,nseps=1" RELAX="4:1,16:0.8,48:0.1,max:0.05" cargo run ...
//! ```
use std::time::Instant;

use faer::Side;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::reborrow::IntoConst;
use faer::sparse::linalg::SymbolicSupernodalParams;
use faer::sparse::linalg::cholesky::{simplicial, supernodal};
use faer::sparse::{SparseColMat, SymbolicSparseColMatRef, Triplet};
use isopile::matrix_market::{MatrixMarket, read_matrix_market};
use isopile::solve::ordering::compress;

fn metis_options(s: &str) -> [i32; metis_sys::METIS_NOPTIONS as usize] {
    let mut o = [0i32; metis_sys::METIS_NOPTIONS as usize];
    unsafe { metis_sys::METIS_SetDefaultOptions(o.as_mut_ptr()) };
    o[metis_sys::moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
    {
        for kv in s.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').expect("key=value");
            let v: i32 = v.parse().expect("integer");
            let key = match k {
                "niter" => metis_sys::moptions_et_METIS_OPTION_NITER,
                "nseps" => metis_sys::moptions_et_METIS_OPTION_NSEPS,
                "ufactor" => metis_sys::moptions_et_METIS_OPTION_UFACTOR,
                "compress" => metis_sys::moptions_et_METIS_OPTION_COMPRESS,
                "ccorder" => metis_sys::moptions_et_METIS_OPTION_CCORDER,
                "pfactor" => metis_sys::moptions_et_METIS_OPTION_PFACTOR,
                "ctype" => metis_sys::moptions_et_METIS_OPTION_CTYPE,
                "rtype" => metis_sys::moptions_et_METIS_OPTION_RTYPE,
                "iptype" => metis_sys::moptions_et_METIS_OPTION_IPTYPE,
                "seed" => metis_sys::moptions_et_METIS_OPTION_SEED,
                "no2hop" => metis_sys::moptions_et_METIS_OPTION_NO2HOP,
                "dbglvl" => metis_sys::moptions_et_METIS_OPTION_DBGLVL,
                _ => panic!("unknown METIS option {k}"),
            };
            o[key as usize] = v;
        }
    }
    o
}

fn relax(s: &str) -> Option<Vec<(usize, f64)>> {
    if s.is_empty() {
        return None;
    }
    if s == "none" {
        return Some(Vec::new());
    }
    Some(
        s.split(',')
            .map(|kv| {
                let (k, v) = kv.split_once(':').unwrap();
                let k = if k == "max" {
                    usize::MAX
                } else {
                    k.parse().unwrap()
                };
                (k, v.parse().unwrap())
            })
            .collect(),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if let Ok(d) = std::env::var("DENSE") {
        let d: usize = d.parse()?;
        let m = faer::Mat::<f64>::from_fn(d, d, |i, j| {
            if i == j {
                d as f64
            } else {
                1.0 / (1.0 + i as f64 + j as f64)
            }
        });
        for _ in 0..3 {
            let t0 = Instant::now();
            let _l = m.llt(Side::Lower).unwrap();
            let t = t0.elapsed().as_secs_f64();
            println!(
                "dense llt {d}: {t:.3} s, {:.2} GFlop/s",
                (d as f64).powi(3) / 3.0 / t * 1e-9
            );
            let t0 = Instant::now();
            let _p = &m * &m;
            let t = t0.elapsed().as_secs_f64();
            println!(
                "dense gemm {d}: {t:.3} s, {:.2} GFlop/s",
                2.0 * (d as f64).powi(3) / t * 1e-9
            );
        }
        return Ok(());
    }
    let path = std::env::args().nth(1).ok_or("usage: solve_probe A.mtx")?;
    let t0 = Instant::now();
    let MatrixMarket::Sparse(m) =
        read_matrix_market(std::io::BufReader::new(std::fs::File::open(&path)?))?
    else {
        return Err("coordinate file expected".into());
    };
    let n = m.nrows;
    let t: Vec<_> = m
        .entries
        .iter()
        .map(|&(i, j, v)| Triplet::new(i, j, v))
        .collect();
    drop(m);
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t)?;
    drop(t);
    println!(
        "read + csc: {:.3} s, n {n}, nnz {}",
        t0.elapsed().as_secs_f64(),
        a.compute_nnz()
    );

    let configs = std::env::var("METIS").unwrap_or_default();
    let leaves = std::env::var("LEAVES").unwrap_or_else(|_| "0".into());
    for config in configs.split(';') {
        for leaf in leaves.split(',') {
            println!("== METIS options [{config}], leaf {leaf}");
            // SAFETY: single-threaded probe
            unsafe { std::env::set_var("LEAF", leaf) };
            run(&a, config)?;
        }
    }
    Ok(())
}

fn run(a: &SparseColMat<usize, f64>, config: &str) -> Result<(), Box<dyn std::error::Error>> {
    let n = a.nrows();
    let t_all = Instant::now();
    let t0 = Instant::now();
    let c = compress(a.symbolic());
    let t_compress = t0.elapsed().as_secs_f64();
    let ng = c.n_groups();

    let t0 = Instant::now();
    let leaf: usize = std::env::var("LEAF")
        .ok()
        .map(|v| v.parse().unwrap())
        .unwrap_or(0);
    let groups0 = if leaf > 0 {
        isopile::solve::ordering::dissect_with(&c, leaf, metis_options(config))?
    } else {
        let mut xadj: Vec<i32> = c.ptr.iter().map(|&v| v as i32).collect();
        let mut adjncy: Vec<i32> = c.idx.iter().map(|&v| v as i32).collect();
        let mut vwgt: Vec<i32> = (0..ng)
            .map(|g| (c.start[g + 1] - c.start[g]) as i32)
            .collect();
        let mut nv = ng as i32;
        let mut perm = vec![0i32; ng];
        let mut iperm = vec![0i32; ng];
        let mut options = metis_options(config);
        let st = unsafe {
            metis_sys::METIS_NodeND(
                &mut nv,
                xadj.as_mut_ptr(),
                adjncy.as_mut_ptr(),
                vwgt.as_mut_ptr(),
                options.as_mut_ptr(),
                perm.as_mut_ptr(),
                iperm.as_mut_ptr(),
            )
        };
        assert_eq!(st, metis_sys::rstatus_et_METIS_OK);
        perm.iter().map(|&v| v as usize).collect()
    };
    let t_metis = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let groups = isopile::solve::ordering::postordered(&c, &groups0);
    let mut fwd = Vec::with_capacity(n);
    for &g in &groups {
        fwd.extend(c.start[g]..c.start[g + 1]);
    }
    let mut inv = vec![0; n];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    let t_post = t0.elapsed().as_secs_f64();

    // GROUPED=1: faer's whole symbolic analysis on this order against the
    // grouped one `isopile solve` uses (same factor), alternately
    if std::env::var("GROUPED").is_ok() {
        use faer::sparse::linalg::cholesky::{
            CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
        };
        for _ in 0..3 {
            let t0 = Instant::now();
            let f = factorize_symbolic_cholesky(
                a.symbolic(),
                Side::Lower,
                SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, n)),
                CholeskySymbolicParams::default(),
            )?;
            let t_faer = t0.elapsed().as_secs_f64();
            let t0 = Instant::now();
            let g = isopile::solve::symbolic::grouped(a.symbolic(), &c, &groups, 1.0)
                .ok_or("no grouped analysis")?;
            let t_grouped = t0.elapsed().as_secs_f64();
            let t0 = Instant::now();
            let tree = isopile::solve::symbolic::tree_and_counts(&c, &groups);
            let t_tree = t0.elapsed().as_secs_f64();
            println!(
                "symbolic: faer {t_faer:.3} s, grouped {t_grouped:.3} s (its tree and counts \
                 {t_tree:.3} s); storage {} and {}",
                f.len_val(),
                isopile::solve::symbolic::CholSymbolic::Grouped(g).len_val()
            );
            drop(tree);
        }
    }

    // faer's symbolic, piece by piece
    let t0 = Instant::now();
    let nnz = a.compute_nnz();
    let mut new_ptr = vec![0usize; n + 1];
    let mut new_idx = vec![0usize; nnz];
    let mut new_val = vec![0.0f64; nnz];
    let mut mem = MemBuffer::new(StackReq::new::<usize>(n).array(8));
    let pperm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
    let au = faer::sparse::utils::permute_self_adjoint_to_unsorted(
        &mut new_val,
        &mut new_ptr,
        &mut new_idx,
        a.as_ref().as_dyn(),
        pperm,
        Side::Lower,
        Side::Upper,
        MemStack::new(&mut mem),
    );
    let t_permute = t0.elapsed().as_secs_f64();
    let _ = au;
    let au = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &new_ptr, None, &new_idx);
    let t0 = Instant::now();
    let mut et = vec![0isize; n];
    let mut cc = vec![0usize; n];
    let etr =
        simplicial::prefactorize_symbolic_cholesky(&mut et, &mut cc, au, MemStack::new(&mut mem));
    let t_pre = t0.elapsed().as_secs_f64();
    let lnz: usize = cc.iter().sum();
    let flops: f64 = cc.iter().map(|&c| (c as f64) * (c as f64)).sum();
    println!(
        "groups {ng}, edges {}: compress {t_compress:.3} s, METIS {t_metis:.3} s, \
         etree+postorder+expand {t_post:.3} s, permute {t_permute:.3} s, \
         etree+colcounts {t_pre:.3} s",
        c.idx.len()
    );
    let t_analysis0 = t_all.elapsed().as_secs_f64();
    let relaxes = std::env::var("RELAX").unwrap_or_default();
    for r in relaxes.split(';') {
        println!("-- relax [{r}]");
        let mut mem = MemBuffer::new(StackReq::new::<usize>(n).array(8));
        numeric(
            a,
            &fwd,
            &inv,
            au,
            etr,
            &cc,
            r,
            t_analysis0,
            t_pre,
            flops,
            lnz,
            &mut mem,
        )?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn numeric(
    a: &SparseColMat<usize, f64>,
    fwd: &[usize],
    inv: &[usize],
    au: SymbolicSparseColMatRef<'_, usize>,
    etr: simplicial::EliminationTreeRef<'_, usize>,
    cc: &[usize],
    r: &str,
    t_analysis0: f64,
    t_pre: f64,
    flops: f64,
    lnz: usize,
    mem: &mut MemBuffer,
) -> Result<(), Box<dyn std::error::Error>> {
    let _ = t_pre;
    let n = a.nrows();
    let nnz = a.compute_nnz();
    let pperm = faer::perm::PermRef::new_checked(fwd, inv, n);
    let relax_v = relax(r);
    let params = match &relax_v {
        Some(v) if v.is_empty() => SymbolicSupernodalParams { relax: None },
        Some(v) => SymbolicSupernodalParams { relax: Some(v) },
        None => SymbolicSupernodalParams::default(),
    };
    let t0 = Instant::now();
    let sn = supernodal::factorize_supernodal_symbolic_cholesky(
        au,
        etr,
        cc,
        MemStack::new(mem),
        params,
    )?;
    let t_super = t0.elapsed().as_secs_f64();
    let t_analysis = t_analysis0 + t_super;
    println!("supernodal symbolic {t_super:.3} s; analysis total {t_analysis:.3} s");
    // supernode statistics
    let ns = sn.n_supernodes();
    let b = sn.supernode_begin();
    let e = sn.supernode_end();
    let mut hist = [0usize; 12];
    let mut sflops = 0.0f64;
    for s in 0..ns {
        let w = e[s] - b[s];
        let h = (usize::BITS - w.leading_zeros()) as usize;
        hist[h.min(11)] += 1;
        let r = sn.nnz_per_super()[s];
        let (w, r) = (w as f64, r as f64);
        // LLT of the dense supernode: its own factor + trsm + updates it sends
        sflops += w * w * w / 3.0 + w * w * r + w * r * r;
    }
    println!(
        "nnz(L) exact {lnz}, flops (sum c^2) {flops:.4e}, supernodal storage {}, supernodes {ns}, \
         supernodal flops {sflops:.4e}",
        sn.len_val()
    );
    print!("supernode widths (<= 2^k): ");
    for (k, h) in hist.iter().enumerate() {
        if *h > 0 {
            print!("{}:{} ", 1usize << k.saturating_sub(1), h);
        }
    }
    println!();

    if std::env::var("FACTOR").is_err() {
        return Ok(());
    }
    // numeric LLT on the permuted lower matrix
    let t0 = Instant::now();
    let mut lp = vec![0usize; n + 1];
    let mut li = vec![0usize; nnz];
    let mut lv = vec![0.0f64; nnz];
    let al = faer::sparse::utils::permute_self_adjoint_to_unsorted(
        &mut lv,
        &mut lp,
        &mut li,
        a.as_ref().as_dyn(),
        pperm,
        Side::Lower,
        Side::Lower,
        MemStack::new(mem),
    );
    let t_pv = t0.elapsed().as_secs_f64();
    let par = faer::Par::Seq;
    let mut l = vec![0.0f64; sn.len_val()];
    let mut fmem = MemBuffer::new(supernodal::factorize_supernodal_numeric_llt_scratch::<
        usize,
        f64,
    >(&sn, par, Default::default()));
    let al = al.into_const();
    let reps: usize = std::env::var("NUMREPS")
        .ok()
        .map(|v| v.parse().unwrap())
        .unwrap_or(1);
    let mut t_num = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        supernodal::factorize_supernodal_numeric_llt(
            &mut l,
            al,
            Default::default(),
            &sn,
            par,
            MemStack::new(&mut fmem),
            Default::default(),
        )?;
        t_num = t_num.min(t0.elapsed().as_secs_f64());
    }
    println!(
        "numeric llt {t_num:.3} s ({:.2} GFlop/s on sum c^2), permute values {t_pv:.3} s; analyse + factor {:.3} s",
        flops / t_num * 1e-9,
        t_analysis + t_num
    );
    Ok(())
}
