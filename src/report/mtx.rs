use std::io::Write;

use faer::sparse::SparseColMat;

use crate::math::Real;

/// Write a sparse matrix as Matrix Market `coordinate real general`
/// (1-based indices, every stored entry, column by column), readable by
/// `scipy.io.mmread`, Julia's MatrixMarket.jl and MATLAB's `mmread`.
pub fn write_mtx(
    a: &SparseColMat<usize, Real>,
    comment: &str,
    mut w: impl Write,
) -> std::io::Result<()> {
    let a = a.as_ref();
    writeln!(w, "%%MatrixMarket matrix coordinate real general")?;
    for line in comment.lines() {
        writeln!(w, "% {line}")?;
    }
    writeln!(w, "{} {} {}", a.nrows(), a.ncols(), a.compute_nnz())?;
    for j in 0..a.ncols() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            writeln!(w, "{} {} {v:?}", i + 1, j + 1)?;
        }
    }
    Ok(())
}

/// Write a dense vector as Matrix Market `array real general` (one column).
pub fn write_mtx_vector(v: &[Real], comment: &str, mut w: impl Write) -> std::io::Result<()> {
    writeln!(w, "%%MatrixMarket matrix array real general")?;
    for line in comment.lines() {
        writeln!(w, "% {line}")?;
    }
    writeln!(w, "{} 1", v.len())?;
    for x in v {
        writeln!(w, "{x:?}")?;
    }
    Ok(())
}

/// Write a dense matrix (one column per right-hand side or solution) as
/// Matrix Market `array real general`, column by column.
pub fn write_mtx_dense(
    x: faer::MatRef<'_, Real>,
    comment: &str,
    mut w: impl Write,
) -> std::io::Result<()> {
    writeln!(w, "%%MatrixMarket matrix array real general")?;
    for line in comment.lines() {
        writeln!(w, "% {line}")?;
    }
    writeln!(w, "{} {}", x.nrows(), x.ncols())?;
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            writeln!(w, "{:?}", x[(i, j)])?;
        }
    }
    Ok(())
}
