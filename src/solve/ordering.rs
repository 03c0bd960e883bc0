//! Fill-reducing orderings for the sparse Cholesky factorization.
//!
//! The elimination order of $P K P^\top = L D L^\top$ decides the fill of
//! $L$ and the flops of the factorization. Three choices ([`Ordering`]):
//! approximate minimum degree (faer's port of SuiteSparse AMD), nested
//! dissection (recursive METIS vertex separators down to [`ND_LEAF`]-vertex
//! leaves ordered by AMD, [`dissect`]; METIS is built from source by the
//! `metis-sys` crate) and [`Ordering::Auto`], which takes AMD below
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

/// Which fill-reducing ordering the symbolic analysis uses (`isopile solve
/// --ordering`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Ordering {
    /// AMD below [`ND_MIN_DOFS`] dofs, nested dissection from there on.
    #[default]
    #[value(help = "AMD below 150000 dofs, METIS nested dissection above")]
    Auto,
    /// Approximate minimum degree on the compressed graph.
    #[value(help = "Approximate minimum degree")]
    Amd,
    /// METIS nested dissection on the compressed graph, postordered.
    #[value(name = "nd", help = "METIS nested dissection")]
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

/// Nested dissection stops at subgraphs of this many vertices (disks) and
/// orders them by AMD. METIS_NodeND itself dissects down to 120 vertices
/// and orders those by MMD; each level of dissection costs about as much as
/// any other, so stopping earlier saves levels. Measured on the 2D disk
/// networks (`examples/solve_probe.rs`, README § Sparse solves at scale).
pub const ND_LEAF: usize = 1000;

/// Why an ordering could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OrderingError {
    /// The graph is too large for METIS's 32-bit indices.
    #[error("the matrix graph has {0} entries, more than METIS's 32-bit indices hold")]
    TooLarge(usize),
    /// METIS returned an error code.
    #[error("METIS failed with status {0}")]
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
    /// Whether the graph is that of the pattern of $A$ itself (symmetric,
    /// with its diagonal: every column of a group holds exactly the columns
    /// of the groups adjacent to it and its own), not of $A + A^\top$.
    pub exact: bool,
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
    compress_symmetric(a).unwrap_or_else(|| compress_general(a))
}

/// [`compress`] of any pattern: symmetrized (with the diagonal) first.
fn compress_general(a: SymbolicSparseColMatRef<'_, usize>) -> Compressed {
    let n = a.ncols();
    if n == 0 {
        // no columns, no groups
        return Compressed {
            start: vec![0],
            ptr: vec![0],
            idx: Vec::new(),
            exact: false,
        };
    }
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
        exact: false,
    }
}

/// [`compress`] for the common case, read off the pattern of `a` without
/// copying it: a pattern that is symmetric, has its diagonal, and whose
/// consecutive equal columns form the groups. `None` if it is not so (then
/// [`compress`] symmetrizes first).
///
/// Symmetry is checked on the groups: every column of group g holds whole
/// groups only (runs of rows that are exactly some group's columns), g
/// among them, and the graph of the groups is symmetric. Then for a column
/// j of g and a row i of group h in it, h is adjacent to g, so g to h, and
/// the column i holds j: the pattern is symmetric.
fn compress_symmetric(a: SymbolicSparseColMatRef<'_, usize>) -> Option<Compressed> {
    let n = a.ncols();
    if n == 0 || a.nrows() != n {
        return None;
    }
    let col = |j: usize| a.row_idx_of_col_raw(j);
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
    let mut ptr = Vec::with_capacity(ng + 1);
    let mut idx = Vec::new();
    ptr.push(0);
    for g in 0..ng {
        let rows = col(start[g]);
        let mut k = 0;
        let mut has_self = false;
        while k < rows.len() {
            let h = *group.get(rows[k])?;
            let size = start[h + 1] - start[h];
            // rows are strictly increasing: `size` of them from start[h]
            // to start[h + 1] - 1 are exactly the columns of h
            if rows[k] != start[h] || rows.get(k + size - 1) != Some(&(start[h + 1] - 1)) {
                return None;
            }
            if h == g {
                has_self = true;
            } else {
                idx.push(h);
            }
            k += size;
        }
        if !has_self {
            return None;
        }
        ptr.push(idx.len());
    }
    let adjacent = |g: usize| &idx[ptr[g]..ptr[g + 1]];
    for g in 0..ng {
        if adjacent(g)
            .iter()
            .any(|&h| adjacent(h).binary_search(&g).is_err())
        {
            return None;
        }
    }
    Some(Compressed {
        start,
        ptr,
        idx,
        exact: true,
    })
}

/// Expand an order of the groups into an order of the columns.
pub fn expand(c: &Compressed, group_order: &[usize]) -> Vec<usize> {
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
    if n == 0 {
        return Ok(Vec::new());
    }
    let (c, groups) = match ordering.resolve(n) {
        Ordering::NestedDissection => nd_groups(a)?,
        _ => {
            let c = compress(a);
            let groups = amd_order(&c)?;
            (c, groups)
        }
    };
    Ok(expand(&c, &groups))
}

/// The compressed graph of `a` and the nested-dissection order of its
/// groups (METIS separators down to leaves of [`ND_LEAF`] vertices ordered
/// by AMD, postordered), before [`expand`].
pub fn nd_groups(
    a: SymbolicSparseColMatRef<'_, usize>,
) -> Result<(Compressed, Vec<usize>), OrderingError> {
    let c = compress(a);
    let groups = metis_order(&c)?;
    Ok((c, groups))
}

/// AMD (faer) on the compressed graph.
fn amd_order(c: &Compressed) -> Result<Vec<usize>, OrderingError> {
    amd_graph(c.n_groups(), c)
}

/// AMD (faer) on the graph `c.ptr`, `c.idx` of `ng` vertices (sorted
/// adjacency lists, no self loops needed).
fn amd_graph(ng: usize, c: &Compressed) -> Result<Vec<usize>, OrderingError> {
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
/// size, down to subgraphs of [`ND_LEAF`] vertices ordered by AMD, then
/// postordered by its elimination tree.
fn metis_order(c: &Compressed) -> Result<Vec<usize>, OrderingError> {
    let ng = c.n_groups();
    if ng <= 1 {
        return Ok((0..ng).collect());
    }
    Ok(postordered(c, &dissect(c, ND_LEAF)?))
}

/// The group order `perm` (`perm[step]` = group) postordered by its
/// elimination tree: the same fill, fundamental supernodes contiguous.
pub fn postordered(c: &Compressed, perm: &[usize]) -> Vec<usize> {
    let mut iperm = vec![0; perm.len()];
    for (k, &g) in perm.iter().enumerate() {
        iperm[g] = k;
    }
    let post = postorder(&etree(c, perm, &iperm));
    post.iter().map(|&k| perm[k]).collect()
}

/// Nested dissection of the compressed graph by recursive METIS vertex
/// separators (`METIS_ComputeVertexSeparator`, the bisection
/// `METIS_NodeND` uses at every level), with every subgraph of at most
/// `leaf` vertices ordered by AMD instead of being dissected further;
/// returns the group order (not yet postordered), separators last.
pub fn dissect(c: &Compressed, leaf: usize) -> Result<Vec<usize>, OrderingError> {
    dissect_with(c, leaf, metis_options()?)
}

/// METIS's default options (0-based numbering).
pub fn metis_options() -> Result<MetisOptions, OrderingError> {
    let mut options = [0i32; metis_sys::METIS_NOPTIONS as usize];
    // SAFETY: `options` has METIS_NOPTIONS entries, as METIS requires.
    let status = unsafe { metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr()) };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(OrderingError::Metis(status));
    }
    options[metis_sys::moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
    Ok(options)
}

/// The options array of METIS.
pub type MetisOptions = [i32; metis_sys::METIS_NOPTIONS as usize];

/// [`dissect`] with these METIS options for the vertex separators
/// (numbering must be 0).
pub fn dissect_with(
    c: &Compressed,
    leaf: usize,
    mut options: MetisOptions,
) -> Result<Vec<usize>, OrderingError> {
    let ng = c.n_groups();
    let too_large = || OrderingError::TooLarge(c.idx.len());
    if i32::try_from(c.idx.len()).is_err() || i32::try_from(ng).is_err() {
        return Err(too_large());
    }
    options[metis_sys::moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
    let mut order = vec![NONE; ng];
    let mut local = vec![NONE; ng];
    // (vertices of a subgraph, sorted; first position of its range)
    let mut stack: Vec<(Vec<usize>, usize)> = vec![((0..ng).collect(), 0)];
    let mut xadj: Vec<i32> = Vec::new();
    let mut adjncy: Vec<i32> = Vec::new();
    let mut vwgt: Vec<i32> = Vec::new();
    let mut part: Vec<i32> = Vec::new();
    while let Some((verts, lo)) = stack.pop() {
        let m = verts.len();
        for (k, &v) in verts.iter().enumerate() {
            local[v] = k;
        }
        xadj.clear();
        adjncy.clear();
        vwgt.clear();
        xadj.push(0);
        for &v in &verts {
            // `verts` is sorted, so each local adjacency list is too
            adjncy.extend(
                c.adjacent(v)
                    .iter()
                    .filter(|&&w| local[w] != NONE)
                    .map(|&w| local[w] as i32),
            );
            xadj.push(adjncy.len() as i32);
            vwgt.push((c.start[v + 1] - c.start[v]) as i32);
        }
        for &v in &verts {
            local[v] = NONE;
        }
        let mut split = None;
        if m > leaf && !adjncy.is_empty() {
            part.clear();
            part.resize(m, 0);
            let mut nv = m as i32;
            let mut sepsize = 0i32;
            // SAFETY: xadj has nv + 1 entries, adjncy xadj[nv] entries in
            // 0..nv without self loops (an induced subgraph of a symmetric
            // graph), vwgt and part nv entries; METIS writes only part and
            // sepsize.
            let status = unsafe {
                metis_sys::METIS_ComputeVertexSeparator(
                    &mut nv,
                    xadj.as_mut_ptr(),
                    adjncy.as_mut_ptr(),
                    vwgt.as_mut_ptr(),
                    options.as_mut_ptr(),
                    &mut sepsize,
                    part.as_mut_ptr(),
                )
            };
            if status != metis_sys::rstatus_et_METIS_OK {
                return Err(OrderingError::Metis(status));
            }
            let mut sides = [Vec::new(), Vec::new(), Vec::new()];
            for (&v, &p) in verts.iter().zip(&part) {
                sides[p.clamp(0, 2) as usize].push(v);
            }
            // a split that leaves nothing to recurse on ends the dissection
            if sides[0].len() < m && sides[1].len() < m && sides[2].len() < m {
                split = Some(sides);
            }
        }
        match split {
            Some([left, right, sep]) => {
                let mid = lo + left.len();
                let end = mid + right.len();
                for (k, &v) in sep.iter().enumerate() {
                    order[end + k] = v;
                }
                stack.push((left, lo));
                stack.push((right, mid));
            }
            None => {
                let xadj: Vec<usize> = xadj.iter().map(|&v| v as usize).collect();
                let adj: Vec<usize> = adjncy.iter().map(|&v| v as usize).collect();
                let sub = Compressed {
                    start: Vec::new(),
                    ptr: xadj,
                    idx: adj,
                    exact: false,
                };
                let perm = amd_graph(m, &sub)?;
                for (k, &p) in perm.iter().enumerate() {
                    order[lo + k] = verts[p];
                }
            }
        }
    }
    Ok(order)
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
    fn the_fast_compression_agrees_with_the_general_one() {
        let same =
            |x: &Compressed, y: &Compressed| x.start == y.start && x.ptr == y.ptr && x.idx == y.idx;
        for (g, b) in [(6, 3), (7, 2), (5, 1)] {
            let a = grid(g, b);
            let fast = compress_symmetric(a.symbolic()).expect("symmetric with diagonal");
            assert!(same(&fast, &compress_general(a.symbolic())));
        }
        // one entry without its mirror, or a missing diagonal: general path
        let mut t = vec![
            Triplet::new(0, 0, 1.0),
            Triplet::new(1, 1, 1.0),
            Triplet::new(2, 2, 1.0),
            Triplet::new(2, 0, 1.0),
        ];
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap();
        assert!(compress_symmetric(a.symbolic()).is_none());
        assert!(same(
            &compress(a.symbolic()),
            &compress_general(a.symbolic())
        ));
        assert_eq!(compress(a.symbolic()).adjacent(0), &[2]);
        t[1] = Triplet::new(0, 2, 1.0);
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap();
        assert!(compress_symmetric(a.symbolic()).is_none());
        // a block that is not whole: columns 0, 1 equal, rows 0..3 and 2
        let mut t = Vec::new();
        for j in 0..2 {
            for i in [0, 1, 2] {
                t.push(Triplet::new(i, j, 1.0));
            }
        }
        t.push(Triplet::new(0, 2, 1.0));
        t.push(Triplet::new(1, 2, 1.0));
        t.push(Triplet::new(2, 2, 1.0));
        t.push(Triplet::new(3, 3, 1.0));
        t.push(Triplet::new(3, 2, 1.0));
        t.push(Triplet::new(2, 3, 1.0));
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(4, 4, &t).unwrap();
        let fast = compress_symmetric(a.symbolic());
        let general = compress_general(a.symbolic());
        if let Some(fast) = fast {
            assert!(same(&fast, &general));
        }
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
    fn dissection_recurses_to_its_leaves_and_handles_odd_graphs() {
        let a = grid(30, 2);
        let c = compress(a.symbolic());
        for leaf in [1, 20, 200, 10_000] {
            let p = dissect(&c, leaf).unwrap();
            assert!(is_permutation(&p, 900), "leaf {leaf}");
            let post = postordered(&c, &p);
            assert!(is_permutation(&post, 900), "leaf {leaf}");
        }
        // two components, isolated vertices and a single vertex
        let mut t = Vec::new();
        for i in 0..50 {
            t.push(Triplet::new(i, i, 4.0));
            if i % 25 != 24 {
                t.push(Triplet::new(i + 1, i, -1.0));
                t.push(Triplet::new(i, i + 1, -1.0));
            }
        }
        for i in 50..60 {
            t.push(Triplet::new(i, i, 1.0));
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(60, 60, &t).unwrap();
        let c = compress(a.symbolic());
        for leaf in [1, 4, 100] {
            let p = postordered(&c, &dissect(&c, leaf).unwrap());
            assert!(is_permutation(&p, c.n_groups()), "leaf {leaf}");
        }
        let one =
            SparseColMat::<usize, f64>::try_new_from_triplets(1, 1, &[Triplet::new(0, 0, 1.0)])
                .unwrap();
        assert_eq!(
            order(one.symbolic(), Ordering::NestedDissection).unwrap(),
            vec![0]
        );
    }

    #[test]
    fn nested_dissection_and_amd_solve_alike_beyond_one_leaf() {
        use crate::solve::{SolveParams, Supernodal, analyze_ordered, factorize, solve_refined};
        // 2601 groups of 2 dofs: more than ND_LEAF, so METIS separators
        // are taken before the AMD leaves
        let a = grid(51, 2);
        let n = a.nrows();
        assert!(n / 2 > ND_LEAF);
        let p = order(a.symbolic(), Ordering::NestedDissection).unwrap();
        assert!(is_permutation(&p, n));
        let b = faer::Mat::from_fn(n, 2, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let params = SolveParams::default();
        let mut xs = Vec::new();
        for o in [Ordering::NestedDissection, Ordering::Amd] {
            let an = analyze_ordered(a.as_ref(), crate::solve::Kind::Ldlt, Supernodal::Always, o)
                .unwrap();
            assert_eq!(an.ordering(), o.as_str());
            let f = factorize(&an, a.as_ref(), &params).unwrap();
            let sol = solve_refined(&f, a.as_ref(), &b, &params).unwrap();
            assert!(sol.relative_residual <= 1e-12, "{o:?}");
            xs.push(sol.x);
        }
        let diff = (&xs[0] - &xs[1]).norm_max();
        assert!(
            diff <= 1e-10 * xs[1].norm_max(),
            "nd and amd differ by {diff}"
        );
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
        // dissected down to small leaves: still far below natural, near AMD
        let c = compress(a.symbolic());
        let deep = expand(&c, &postordered(&c, &dissect(&c, 30).unwrap()));
        let l_deep = nnz_l(&deep);
        assert!(
            l_deep < l_nat / 2 && l_deep < 2 * l_amd,
            "deep nd {l_deep}, amd {l_amd}"
        );
    }
}
