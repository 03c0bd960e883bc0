//! Time the pieces of the symbolic analysis on a Matrix Market matrix:
//! compression, AMD / METIS on the compressed graph, faer's own AMD, and
//! the symbolic factorization with each; nnz(L) exact (simplicial count).
//!
//! ```text
//! cargo run --release --example ordering_probe -- A.mtx
//! ```
use std::time::Instant;

use faer::Side;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use isopile::matrix_market::{MatrixMarket, read_matrix_market};
use isopile::solve::ordering::{Ordering, compress, order};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: ordering_probe A.mtx")?;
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
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t)?;
    let t0 = Instant::now();
    let c = compress(a.symbolic());
    println!(
        "compress: {:.3} s, {} groups, {} edges",
        t0.elapsed().as_secs_f64(),
        c.n_groups(),
        c.idx.len()
    );
    let sym = |ord: SymmetricOrdering<'_, usize>, thr| {
        factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            ord,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: thr,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let t0 = Instant::now();
    let s = sym(
        SymmetricOrdering::Amd,
        SupernodalThreshold::FORCE_SUPERNODAL,
    );
    let t_faer = t0.elapsed().as_secs_f64();
    let exact = sym(
        SymmetricOrdering::Amd,
        SupernodalThreshold::FORCE_SIMPLICIAL,
    )
    .len_val();
    println!(
        "faer AMD + symbolic: {t_faer:.3} s, nnz(L) {exact}, supernodal storage {}",
        s.len_val()
    );
    for o in [Ordering::Amd, Ordering::NestedDissection] {
        let t0 = Instant::now();
        let fwd = order(a.symbolic(), o)?;
        let t_ord = t0.elapsed().as_secs_f64();
        let mut inv = vec![0; n];
        for (k, &v) in fwd.iter().enumerate() {
            inv[v] = k;
        }
        let p = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let t0 = Instant::now();
        let s = sym(
            SymmetricOrdering::Custom(p),
            SupernodalThreshold::FORCE_SUPERNODAL,
        );
        let t_sym = t0.elapsed().as_secs_f64();
        let exact = sym(
            SymmetricOrdering::Custom(p),
            SupernodalThreshold::FORCE_SIMPLICIAL,
        )
        .len_val();
        {
            use faer::dyn_stack::{MemBuffer, MemStack};
            let par = faer::Par::Seq;
            let mut lv = vec![0.0f64; s.len_val()];
            let mut mem =
                MemBuffer::new(s.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()));
            let t0 = Instant::now();
            s.factorize_numeric_ldlt::<f64>(
                &mut lv,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .unwrap();
            let t_ldlt = t0.elapsed().as_secs_f64();
            let mut mem =
                MemBuffer::new(s.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
            let t0 = Instant::now();
            s.factorize_numeric_llt::<f64>(
                &mut lv,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .unwrap();
            let t_llt = t0.elapsed().as_secs_f64();
            println!("  numeric: ldlt {t_ldlt:.3} s, llt {t_llt:.3} s");
        }
        println!(
            "{o:?} (compressed): order {t_ord:.3} s + symbolic {t_sym:.3} s, nnz(L) {exact}, supernodal storage {}",
            s.len_val()
        );
    }
    Ok(())
}
