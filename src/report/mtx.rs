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

/// The stiffness system of `isopile export --to mtx` into `set`, in `dir`:
/// `K_ff.mtx`, `K_fb.mtx` and `rhs.mtx` $= -K_{fb} e_y$ for floor disk
/// `site` (Matrix Market, each with a comment naming the pile `label` and
/// the model), and `dofs.csv` (`dof, disk, component`).
pub fn write_system(
    set: &mut super::OutputSet,
    dir: &std::path::Path,
    k: &crate::stiffness::Stiffness,
    label: &str,
    site: u32,
) -> Result<(), super::WriteError> {
    let note = format!(
        "isopile {} export of {}\ntangential {}, prestress {}, k_n = {:e}, k_t = {:e}\nsolve K_ff d = rhs; rhs = -K_fb e_y for floor disk {site}; D_y = sum |d_y| (see dofs.csv)",
        env!("CARGO_PKG_VERSION"),
        label,
        if k.frictional { "on" } else { "off" },
        if k.prestress { "on" } else { "off" },
        k.k_n,
        k.k_t
    );
    let rhs = k.push_rhs(site)?;
    let files = [("K_ff.mtx", 0), ("K_fb.mtx", 1), ("rhs.mtx", 2)];
    for (name, what) in files {
        set.file(&dir.join(name), |w| {
            match what {
                0 => write_mtx(&k.ff, &note, w)?,
                1 => write_mtx(&k.fb, &note, w)?,
                _ => write_mtx_vector(&rhs, &note, w)?,
            }
            Ok(())
        })?;
    }
    set.file(&dir.join("dofs.csv"), |w| {
        writeln!(w, "dof,disk,component")?;
        for q in 0..k.dofs.n_dof() {
            let (i, c) = k.dofs.owner(q);
            writeln!(w, "{q},{i},{}", c.as_str())?;
        }
        Ok(())
    })?;
    Ok(())
}
