//! Fill-reducing orderings for the sparse Cholesky factorization.
//!
//! The elimination order of $P K P^\top = L D L^\top$ decides the fill of
//! $L$ and the flops of the factorization. Three choices ([`Ordering`]):
//! approximate minimum degree (faer's port of SuiteSparse AMD), nested
//! dissection (METIS `METIS_NodeND`, built from source by the `metis-sys`
//! crate) and [`Ordering::Auto`], which takes AMD below
//! [`ND_MIN_DOFS`] degrees of freedom and nested dissection above.
//!
//! Both orderings run on the *compressed* graph of $K$: the degrees of
//! freedom of one disk, $(u_x, u_y[, \theta])$, are consecutive and have
//! the same pattern (a supervariable), so the graph of the disks, with
//! 4 to 9 times fewer edges, carries the same information. The ordering of
//! the disks is expanded back to the dofs, keeping each disk's dofs
//! together, which also keeps the supernodes of $L$ whole. Any matrix
//! works: a matrix without such blocks has supervariables of size 1.
//!
//! Nested dissection is postordered by the elimination tree of the
//! compressed graph (faer uses a custom permutation as given, and a
//! METIS order that is not postordered fragments the fundamental
//! supernodes).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;

/// Which fill-reducing ordering the symbolic analysis uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ordering {
    /// AMD below [`ND_MIN_DOFS`] dofs, nested dissection from there on.
    #[default]
    Auto,
    /// Approximate minimum degree on the compressed graph.
    Amd,
    /// METIS nested dissection on the compressed graph, postordered.
    NestedDissection,
}

impl Ordering {
    /// The ordering [`Ordering::Auto`] resolves to for `n` dofs.
    pub fn resolve(self, n: usize) -> Ordering {
        match self {
            Ordering::Auto if n >= ND_MIN_DOFS => Ordering::NestedDissection,
            Ordering::Auto => Ordering::Amd,
            o => o,
        }
    }

    /// Name for reports: `AMD` or `METIS ND` (`auto` before resolving).
    pub fn as_str(self) -> &'static str {
        match self {
            Ordering::Auto => "auto",
            Ordering::Amd => "AMD",
            Ordering::NestedDissection => "METIS ND",
        }
    }
}

/// [`Ordering::Auto`] switches from AMD to nested dissection at this many
/// dofs. Measured on 2D disk networks (`benches/sparse_vs_cholmod.sh`,
/// README § Sparse solves at scale): analysis + factorization with nested
/// dissection takes 1.1-1.7x AMD's time at 3e4 dofs, 1.0-1.3x at 1e5,
/// 0.9-1.2x at 3e5 (25-35 % less fill, a longer analysis) and 0.33-0.74x
/// at 3e6, where AMD's fill grows fastest.
pub const ND_MIN_DOFS: usize = 150_000;

/// Why an ordering could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OrderingError {
    /// The graph is too large for METIS's 32-bit indices.
    #[error("the matrix graph has {0} entries, more than METIS's 32-bit indices hold")]
    TooLarge(usize),
    /// METIS returned an error code.
    #[error("METIS_NodeND failed with status {0}")]
    Metis(i32),
    /// faer's AMD failed (index overflow or out of memory).
    #[error("AMD ordering failed: {0}")]
    Amd(String),
}

/// The compressed graph: groups of consecutive columns with equal
/// patterns (of $A + A^\top$, diagonal included), and the adjacency of the
/// groups (no self loops), in compressed sparse column form.
#[derive(Clone, Debug)]
pub struct Compressed {
    /// `start[g]..start[g + 1]` are the columns of group g.
    pub start: Vec<usize>,
    /// Adjacency pointers of the groups.
    pub ptr: Vec<usize>,
    /// Adjacent groups, sorted within each group.
    pub idx: Vec<usize>,
}

impl Compressed {
    /// Number of groups.
    pub fn n_groups(&self) -> usize {
        self.start.len() - 1
    }

    /// The groups adjacent to group `g`.
    pub fn adjacent(&self, g: usize) -> &[usize] {
        &self.idx[self.ptr[g]..self.ptr[g + 1]]
    }
}

/// The symmetric pattern of $A + A^\top$ with the diagonal, sorted per
/// column (`ptr`, `idx`). A pattern that is already symmetric (the stiffness
/// matrices of isopile store both triangles) is copied as it is.
fn symmetric_pattern(a: SymbolicSparseColMatRef<'_, usize>) -> (Vec<usize>, Vec<usize>) {
    let n = a.ncols();
    let col = |j: usize| a.row_idx_of_col_raw(j);
    // symmetric already (sorted columns, each entry mirrored)?
    let mut symmetric = true;
    'outer: for j in 0..n {
        for &i in col(j) {
            if col(i).binary_search(&j).is_err() {
                symmetric = false;
                break 'outer;
            }
        }
    }
    let has_diag = (0..n).all(|j| col(j).binary_search(&j).is_ok());
    if symmetric && has_diag {
        let mut ptr = Vec::with_capacity(n + 1);
        let mut idx = Vec::with_capacity(a.compute_nnz());
        ptr.push(0);
        for j in 0..n {
            idx.extend_from_slice(col(j));
            ptr.push(idx.len());
        }
        return (ptr, idx);
    }
    let mut lists: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
    for j in 0..n {
        for &i in col(j) {
            if i != j {
                lists[j].push(i);
                lists[i].push(j);
            }
        }
    }
    let mut ptr = Vec::with_capacity(n + 1);
    let mut idx = Vec::new();
    ptr.push(0);
    for l in &mut lists {
        l.sort_unstable();
        l.dedup();
        idx.extend_from_slice(l);
        ptr.push(idx.len());
    }
    (ptr, idx)
}

/// Compress the pattern of `a` into groups of consecutive columns with
/// equal patterns of $A + A^\top$.
pub fn compress(a: SymbolicSparseColMatRef<'_, usize>) -> Compressed {
    let n = a.ncols();
    let (ptr, idx) = symmetric_pattern(a);
    let col = |j: usize| &idx[ptr[j]..ptr[j + 1]];
    let mut start = vec![0];
    for j in 1..n {
        if col(j) != col(j - 1) {
            start.push(j);
        }
    }
    start.push(n);
    let ng = start.len() - 1;
    let mut group = vec![0usize; n];
    for (g, w) in start.windows(2).enumerate() {
        group[w[0]..w[1]].fill(g);
    }
    let mut gptr = Vec::with_capacity(ng + 1);
    let mut gidx = Vec::new();
    gptr.push(0);
    for (g, &first) in start.iter().enumerate().take(ng) {
        let mut last = usize::MAX;
        for &i in col(first) {
            let h = group[i];
            // rows are sorted, so the rows of one group are contiguous
            if h != g && h != last {
                gidx.push(h);
            }
            last = h;
        }
        gptr.push(gidx.len());
    }
    Compressed {
        start,
        ptr: gptr,
        idx: gidx,
    }
}

/// Expand an order of the groups into an order of the columns.
fn expand(c: &Compressed, group_order: &[usize]) -> Vec<usize> {
    let mut fwd = Vec::with_capacity(*c.start.last().unwrap_or(&0));
    for &g in group_order {
        fwd.extend(c.start[g]..c.start[g + 1]);
    }
    fwd
}

/// The elimination order (`fwd[step]` = the column eliminated at that
/// step, CHOLMOD's `L->Perm` convention) for `ordering` (resolved by
/// size if [`Ordering::Auto`]).
pub fn order(
    a: SymbolicSparseColMatRef<'_, usize>,
    ordering: Ordering,
) -> Result<Vec<usize>, OrderingError> {
    let n = a.ncols();
    let c = compress(a);
    let groups = match ordering.resolve(n) {
        Ordering::NestedDissection => metis_order(&c)?,
        _ => amd_order(&c)?,
    };
    Ok(expand(&c, &groups))
}

/// AMD (faer) on the compressed graph.
fn amd_order(c: &Compressed) -> Result<Vec<usize>, OrderingError> {
    let ng = c.n_groups();
    if ng == 0 {
        return Ok(Vec::new());
    }
    let sym = SymbolicSparseColMatRef::new_checked(ng, ng, &c.ptr, None, &c.idx);
    let mut perm = vec![0usize; ng];
    let mut perm_inv = vec![0usize; ng];
    let mut mem = MemBuffer::new(faer::sparse::linalg::amd::order_scratch::<usize>(
        ng,
        c.idx.len(),
    ));
    faer::sparse::linalg::amd::order(
        &mut perm,
        &mut perm_inv,
        sym,
        Default::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| OrderingError::Amd(format!("{e:?}")))?;
    Ok(perm)
}

/// METIS nested dissection of the compressed graph, weighted by group
/// size, then postordered by its elimination tree.
fn metis_order(c: &Compressed) -> Result<Vec<usize>, OrderingError> {
    let ng = c.n_groups();
    if ng <= 1 {
        return Ok((0..ng).collect());
    }
    let to_idx = |v: usize| i32::try_from(v).map_err(|_| OrderingError::TooLarge(c.idx.len()));
    let mut xadj: Vec<i32> = c.ptr.iter().map(|&v| to_idx(v)).collect::<Result<_, _>>()?;
    let mut adjncy: Vec<i32> = c.idx.iter().map(|&v| to_idx(v)).collect::<Result<_, _>>()?;
    let mut vwgt: Vec<i32> = (0..ng)
        .map(|g| to_idx(c.start[g + 1] - c.start[g]))
        .collect::<Result<_, _>>()?;
    let mut nv = to_idx(ng)?;
    let mut perm = vec![0i32; ng];
    let mut iperm = vec![0i32; ng];
    let mut options = [0i32; metis_sys::METIS_NOPTIONS as usize];
    // SAFETY: `options` has METIS_NOPTIONS entries, as METIS requires.
    let status = unsafe { metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr()) };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(OrderingError::Metis(status));
    }
    options[metis_sys::moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
    // SAFETY: xadj has nv + 1 entries, adjncy xadj[nv] entries within
    // 0..nv and no self loops (a symmetric graph), vwgt, perm and iperm
    // nv entries each; METIS only reads the graph and writes perm/iperm.
    let status = unsafe {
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
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(OrderingError::Metis(status));
    }
    // METIS: perm[new] = old, iperm[old] = new
    let perm: Vec<usize> = perm.iter().map(|&v| v as usize).collect();
    let iperm: Vec<usize> = iperm.iter().map(|&v| v as usize).collect();
    let post = postorder(&etree(c, &perm, &iperm));
    Ok(post.iter().map(|&k| perm[k]).collect())
}

const NONE: usize = usize::MAX;

/// Elimination tree of the compressed graph eliminated in the order
/// `perm` (Liu's algorithm with path compression); `parent[k]` in the
/// permuted numbering, [`NONE`] for a root.
fn etree(c: &Compressed, perm: &[usize], iperm: &[usize]) -> Vec<usize> {
    let ng = perm.len();
    let mut parent = vec![NONE; ng];
    let mut ancestor = vec![NONE; ng];
    for (k, &node) in perm.iter().enumerate() {
        for &g in c.adjacent(node) {
            let mut i = iperm[g];
            if i >= k {
                continue;
            }
            while ancestor[i] != NONE && ancestor[i] != k {
                let next = ancestor[i];
                ancestor[i] = k;
                i = next;
            }
            if ancestor[i] == NONE {
                ancestor[i] = k;
                parent[i] = k;
            }
        }
    }
    parent
}

/// A postorder of the forest `parent` (children before parents, each
/// subtree contiguous, children in increasing order).
fn postorder(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    let mut head = vec![NONE; n];
    let mut next = vec![NONE; n];
    for j in (0..n).rev() {
        if parent[j] != NONE {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for (root, &up) in parent.iter().enumerate() {
        if up != NONE {
            continue;
        }
        stack.push(root);
        while let Some(&p) = stack.last() {
            let child = head[p];
            if child == NONE {
                stack.pop();
                post.push(p);
            } else {
                head[p] = next[child];
                stack.push(child);
            }
        }
    }
    post
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// The 5-point Laplacian of a g x g grid with `b` dofs per node.
    fn grid(g: usize, b: usize) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        let id = |x: usize, y: usize| x + g * y;
        for y in 0..g {
            for x in 0..g {
                let mut nb = vec![id(x, y)];
                if x + 1 < g {
                    nb.push(id(x + 1, y));
                }
                if y + 1 < g {
                    nb.push(id(x, y + 1));
                }
                for &m in &nb {
                    for p in 0..b {
                        for q in 0..b {
                            let (i, j) = (id(x, y) * b + p, m * b + q);
                            let v = if i == j { 8.0 } else { -0.5 };
                            t.push(Triplet::new(i, j, v));
                            if i != j {
                                t.push(Triplet::new(j, i, v));
                            }
                        }
                    }
                }
            }
        }
        let n = g * g * b;
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn is_permutation(p: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        p.len() == n
            && p.iter()
                .all(|&v| v < n && !std::mem::replace(&mut seen[v], true))
    }

    #[test]
    fn compression_finds_the_blocks_of_a_node_blocked_matrix() {
        let a = grid(6, 3);
        let c = compress(a.symbolic());
        assert_eq!(c.n_groups(), 36);
        assert!(c.start.windows(2).all(|w| w[1] - w[0] == 3));
        // interior node of the grid: 4 neighbours
        assert_eq!(c.adjacent(6 + 1).len(), 4);
    }

    #[test]
    fn orderings_are_permutations_keeping_blocks_together() {
        let a = grid(20, 2);
        for o in [Ordering::Amd, Ordering::NestedDissection] {
            let p = order(a.symbolic(), o).unwrap();
            assert!(is_permutation(&p, 800), "{o:?}");
            for pair in p.chunks(2) {
                assert_eq!(pair[0] / 2, pair[1] / 2, "{o:?}: block split");
                assert_eq!(pair[0] + 1, pair[1]);
            }
        }
    }

    #[test]
    fn postorder_of_a_small_tree() {
        // 0 -> 2, 1 -> 2, 2 -> 4, 3 -> 4
        let post = postorder(&[2, 2, 4, 4, NONE]);
        assert_eq!(post, vec![0, 1, 2, 3, 4]);
        let post = postorder(&[NONE, 0, 0]);
        assert_eq!(post, vec![1, 2, 0]);
    }

    #[test]
    fn nested_dissection_fills_a_grid_less_than_natural_order() {
        use faer::Side;
        use faer::sparse::linalg::cholesky::{
            CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky,
        };
        let a = grid(40, 2);
        let n = a.nrows();
        let nnz_l = |fwd: &[usize]| {
            let mut inv = vec![0; n];
            for (k, &v) in fwd.iter().enumerate() {
                inv[v] = k;
            }
            let perm = faer::perm::PermRef::new_checked(fwd, &inv, n);
            factorize_symbolic_cholesky(
                a.symbolic(),
                Side::Lower,
                SymmetricOrdering::Custom(perm),
                CholeskySymbolicParams::default(),
            )
            .unwrap()
            .len_val()
        };
        let natural: Vec<usize> = (0..n).collect();
        let nd = order(a.symbolic(), Ordering::NestedDissection).unwrap();
        let amd = order(a.symbolic(), Ordering::Amd).unwrap();
        let (l_nat, l_nd, l_amd) = (nnz_l(&natural), nnz_l(&nd), nnz_l(&amd));
        assert!(l_nd < l_nat / 2, "nd {l_nd} vs natural {l_nat}");
        assert!(l_amd < l_nat / 2, "amd {l_amd} vs natural {l_nat}");
    }
}
