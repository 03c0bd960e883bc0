//! The symbolic Cholesky factorization of a symmetric $K$
//! ([`CholSymbolic`]): faer's own ([`SymbolicCholesky`], which orders by
//! AMD or takes a permutation), or, for a nested-dissection order on a
//! pattern whose degrees of freedom come in groups, a supernodal one whose
//! elimination tree and column counts are computed on the compressed graph
//! ([`grouped`]).
//!
//! Why: faer's analysis walks every entry of $L$ once to count the columns
//! (its `prefactorize_symbolic_cholesky`, 0.67 s of the 3e6-dof
//! frictional analysis, 3.2e8 entries). The dofs of one disk have one
//! pattern, so the walk over the graph of the disks, each row weighted by
//! the size of its group, gives the same tree and counts with 9 (3 dofs)
//! or 4 (2 dofs) times fewer steps. The supernodes are then faer's own
//! (`factorize_supernodal_symbolic_cholesky` with those counts), so the
//! factor is the same one, bit for bit (a test compares).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltError;
use faer::perm::PermRef;
use faer::reborrow::IntoConst;
use faer::sparse::linalg::SymbolicSupernodalParams;
use faer::sparse::linalg::cholesky::simplicial::{EliminationTreeRef, SymbolicSimplicialCholesky};
use faer::sparse::linalg::cholesky::supernodal::{
    self, SupernodalLdltRef, SupernodalLltRef, SymbolicSupernodalCholesky,
};
use faer::sparse::linalg::cholesky::{LdltRef, LltRef, SymbolicCholesky, SymbolicCholeskyRaw};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, Par, Side};

use super::ordering::Compressed;
use crate::math::Real;

/// The symbolic factorization of a symmetric $K$ for $LL^\top$ and
/// $LDL^\top$.
// NOTE: one per analysis: the size of the larger variant costs nothing
#[allow(clippy::large_enum_variant)]
pub enum CholSymbolic {
    /// faer's (its permutation inside).
    Faer(SymbolicCholesky<usize>),
    /// Supernodal on a permutation of grouped dofs ([`grouped`]).
    Grouped(GroupedCholesky),
}

/// A supernodal symbolic factorization of $P K P^\top$ with the
/// permutation $P$ held beside it.
pub struct GroupedCholesky {
    supernodal: SymbolicSupernodalCholesky<usize>,
    /// `fwd[step]` = the dof eliminated at that step.
    fwd: Vec<usize>,
    /// `inv[dof]` = its step.
    inv: Vec<usize>,
    /// Stored entries of the matrix analysed (the size of its permuted copy).
    a_nnz: usize,
}

/// The structure of $L$: one sparse matrix, or supernodes.
pub enum RawRef<'a> {
    /// Column by column.
    Simplicial(&'a SymbolicSimplicialCholesky<usize>),
    /// Supernode by supernode.
    Supernodal(&'a SymbolicSupernodalCholesky<usize>),
}

impl CholSymbolic {
    /// Dimension of $K$.
    pub fn nrows(&self) -> usize {
        match self {
            CholSymbolic::Faer(s) => s.nrows(),
            CholSymbolic::Grouped(g) => g.supernodal.nrows(),
        }
    }

    /// Storage of $L$'s values (explicit zeros of supernodes included).
    pub fn len_val(&self) -> usize {
        match self {
            CholSymbolic::Faer(s) => s.len_val(),
            CholSymbolic::Grouped(g) => g.supernodal.len_val(),
        }
    }

    /// The elimination order (`fwd[step]` = dof), `None` for the identity.
    pub fn perm_fwd(&self) -> Option<&[usize]> {
        match self {
            CholSymbolic::Faer(s) => s.perm().map(|p| p.arrays().0),
            CholSymbolic::Grouped(g) => Some(&g.fwd),
        }
    }

    /// The structure of $L$.
    pub fn raw(&self) -> RawRef<'_> {
        match self {
            CholSymbolic::Faer(s) => match s.raw() {
                SymbolicCholeskyRaw::Simplicial(s) => RawRef::Simplicial(s),
                SymbolicCholeskyRaw::Supernodal(s) => RawRef::Supernodal(s),
            },
            CholSymbolic::Grouped(g) => RawRef::Supernodal(&g.supernodal),
        }
    }

    /// `f` of $P K P^\top$ in its lower triangle (values and pattern, rows
    /// unsorted), from the lower triangle of `k`: the input of faer's
    /// supernodal numeric factorizations.
    fn with_permuted_lower<R>(
        g: &GroupedCholesky,
        k: SparseColMatRef<'_, usize, Real>,
        f: impl FnOnce(SparseColMatRef<'_, usize, Real>) -> R,
    ) -> R {
        let n = g.fwd.len();
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = vec![0usize; g.a_nnz];
        let mut values = vec![0.0; g.a_nnz];
        populate(&mut row_idx);
        populate(&mut values);
        let mut mem = MemBuffer::new(faer::sparse::utils::permute_self_adjoint_scratch::<usize>(
            n,
        ));
        let perm = PermRef::new_checked(&g.fwd, &g.inv, n);
        let a = faer::sparse::utils::permute_self_adjoint_to_unsorted(
            &mut values,
            &mut col_ptr,
            &mut row_idx,
            k,
            perm,
            Side::Lower,
            Side::Lower,
            MemStack::new(&mut mem),
        );
        f(a.into_const())
    }

    /// The numeric $LL^\top$ of `k` (its lower triangle read) into
    /// `l_values`; whether it went through (false at a non-positive pivot).
    pub fn factorize_llt(
        &self,
        l_values: &mut [Real],
        k: SparseColMatRef<'_, usize, Real>,
        par: Par,
    ) -> bool {
        match self {
            CholSymbolic::Faer(s) => {
                let mut mem = MemBuffer::new(
                    s.factorize_numeric_llt_scratch::<Real>(par, Default::default()),
                );
                s.factorize_numeric_llt::<Real>(
                    l_values,
                    k,
                    Side::Lower,
                    Default::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .is_ok()
            }
            CholSymbolic::Grouped(g) => {
                let mut mem =
                    MemBuffer::new(supernodal::factorize_supernodal_numeric_llt_scratch::<
                        usize,
                        Real,
                    >(&g.supernodal, par, Default::default()));
                Self::with_permuted_lower(g, k, |a| {
                    supernodal::factorize_supernodal_numeric_llt(
                        l_values,
                        a,
                        Default::default(),
                        &g.supernodal,
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                })
                .is_ok()
            }
        }
    }

    /// The numeric $LDL^\top$ of `k` (its lower triangle read) into
    /// `l_values`, no pivoting.
    pub fn factorize_ldlt(
        &self,
        l_values: &mut [Real],
        k: SparseColMatRef<'_, usize, Real>,
        par: Par,
    ) -> Result<(), LdltError> {
        match self {
            CholSymbolic::Faer(s) => {
                let mut mem = MemBuffer::new(
                    s.factorize_numeric_ldlt_scratch::<Real>(par, Default::default()),
                );
                s.factorize_numeric_ldlt::<Real>(
                    l_values,
                    k,
                    Side::Lower,
                    Default::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map(|_| ())
            }
            CholSymbolic::Grouped(g) => {
                let mut mem =
                    MemBuffer::new(supernodal::factorize_supernodal_numeric_ldlt_scratch::<
                        usize,
                        Real,
                    >(&g.supernodal, par, Default::default()));
                Self::with_permuted_lower(g, k, |a| {
                    supernodal::factorize_supernodal_numeric_ldlt(
                        l_values,
                        a,
                        Default::default(),
                        &g.supernodal,
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                })
                .map(|_| ())
            }
        }
    }

    /// `rhs` overwritten with $K^{-1}$ `rhs`, from the factor in
    /// `l_values` ($LL^\top$ if `llt`, else $LDL^\top$).
    pub fn solve_in_place(&self, llt: bool, l_values: &[Real], rhs: MatMut<'_, Real>, par: Par) {
        match self {
            CholSymbolic::Faer(s) => {
                let mut mem = MemBuffer::new(s.solve_in_place_scratch::<Real>(rhs.ncols(), par));
                let stack = MemStack::new(&mut mem);
                if llt {
                    LltRef::new(s, l_values).solve_in_place_with_conj(Conj::No, rhs, par, stack);
                } else {
                    LdltRef::new(s, l_values).solve_in_place_with_conj(Conj::No, rhs, par, stack);
                }
            }
            CholSymbolic::Grouped(g) => {
                let mut rhs = rhs;
                let (n, m) = (g.fwd.len(), rhs.ncols());
                // x = P rhs, solved, then rhs = P^T x
                let mut x = Mat::from_fn(n, m, |i, c| rhs[(g.fwd[i], c)]);
                let mut mem = MemBuffer::new(g.supernodal.solve_in_place_scratch::<Real>(m, par));
                let stack = MemStack::new(&mut mem);
                if llt {
                    SupernodalLltRef::new(&g.supernodal, l_values).solve_in_place_with_conj(
                        Conj::No,
                        x.as_mut(),
                        par,
                        stack,
                    );
                } else {
                    SupernodalLdltRef::new(&g.supernodal, l_values).solve_in_place_with_conj(
                        Conj::No,
                        x.as_mut(),
                        par,
                        stack,
                    );
                }
                for c in 0..m {
                    for (i, &step) in g.inv.iter().enumerate() {
                        rhs[(i, c)] = x[(step, c)];
                    }
                }
            }
        }
    }
}

/// Map the pages of `v` now, in one call (Linux's `MADV_POPULATE_WRITE`,
/// since 5.14), rather than one page fault per 4 KiB page when they are
/// first written: 3.2 GB (the factor of the frictional 3e6 matrix) took
/// 1.1 s against 1.5 s on a quiet benchmark machine, and on a loaded one
/// the numeric factorization of that matrix took 1.8 s less on average
/// over six pairs (from 4.4 s less to 1.1 s more; set
/// `ISOPILE_NO_POPULATE` to compare), while on a quiet one three pairs
/// gave 14.7 s against 13.9 s without (within the noise). Contents are
/// kept; only for 64 MiB and more; where the call is not there, nothing
/// changes.
pub fn populate<T>(v: &mut [T]) {
    let bytes = std::mem::size_of_val(v);
    #[cfg(target_os = "linux")]
    if bytes >= 1 << 26 && std::env::var_os("ISOPILE_NO_POPULATE").is_none() {
        const PAGE: usize = 4096;
        let start = v.as_mut_ptr() as usize;
        let (a, b) = (
            (start + PAGE - 1) & !(PAGE - 1),
            (start + bytes) & !(PAGE - 1),
        );
        if b > a {
            // SAFETY: [a, b) lies inside `v`, which we hold mutably;
            // populating maps the pages and keeps every byte as it is; a
            // failure (an older kernel) changes nothing
            unsafe {
                libc::madvise(a as *mut libc::c_void, b - a, libc::MADV_POPULATE_WRITE);
            }
        }
    }
    let _ = bytes;
}

/// faer's `CHOLESKY_SUPERNODAL_RATIO_FACTOR` (private there): the
/// supernodal factorization is chosen when flops / nnz(L) exceed this
/// times the threshold (1 for `auto`).
const SUPERNODAL_RATIO_FACTOR: f64 = 40.0;

/// The elimination tree and column counts of $P A P^\top$ for a group
/// order, in faer's format.
#[derive(Clone, Debug, PartialEq)]
pub struct Tree {
    /// `fwd[step]` = the dof eliminated at that step.
    pub fwd: Vec<usize>,
    /// `inv[dof]` = its step.
    pub inv: Vec<usize>,
    /// Parent of each step, -1 for a root.
    pub etree: Vec<isize>,
    /// Entries of each column of $L$, the diagonal included.
    pub col_counts: Vec<usize>,
}

/// The elimination tree and column counts of $P A P^\top$, $P$ eliminating
/// the groups of `c` (which must be $A$'s own, [`Compressed::exact`]) in
/// `group_order`, each group's dofs consecutive and in their order.
///
/// faer's own algorithm run on the groups (each column j climbs the tree
/// from the groups of its rows, counting itself in every column it
/// meets), every row weighted by its group's size $s_h$: group g's column
/// count is $w_g = s_g + \sum_{h \in \mathcal{L}(g)} s_h$ and the k-th dof of
/// g has $w_g - k$ entries in its column of $L$; the last dof's parent is
/// the first dof of g's parent group, the others' the next dof.
/// $O(\mathrm{nnz}(L_{\text{groups}}))$ steps.
pub fn tree_and_counts(c: &Compressed, group_order: &[usize]) -> Tree {
    const NONE: usize = usize::MAX;
    let ng = c.n_groups();
    debug_assert_eq!(group_order.len(), ng);
    let size = |g: usize| c.start[g + 1] - c.start[g];
    let mut gpos = vec![0usize; ng];
    for (j, &g) in group_order.iter().enumerate() {
        gpos[g] = j;
    }
    let mut parent = vec![NONE; ng];
    let mut visited = vec![NONE; ng];
    let mut count = vec![0usize; ng];
    for (j, &gj) in group_order.iter().enumerate() {
        let w = size(gj);
        visited[j] = j;
        count[j] += w;
        for &h in c.adjacent(gj) {
            let mut i = gpos[h];
            if i >= j {
                continue;
            }
            while visited[i] != j {
                let next = if parent[i] == NONE {
                    parent[i] = j;
                    j
                } else {
                    parent[i]
                };
                count[i] += w;
                visited[i] = j;
                i = next;
            }
        }
    }
    let n = *c.start.last().unwrap_or(&0);
    let mut fwd = Vec::with_capacity(n);
    let mut first = Vec::with_capacity(ng);
    for &g in group_order {
        first.push(fwd.len());
        fwd.extend(c.start[g]..c.start[g + 1]);
    }
    let mut inv = vec![0usize; n];
    for (step, &dof) in fwd.iter().enumerate() {
        inv[dof] = step;
    }
    let mut etree = vec![-1isize; n];
    let mut col_counts = vec![0usize; n];
    for j in 0..ng {
        let (p0, s) = (first[j], size(group_order[j]));
        for k in 0..s {
            col_counts[p0 + k] = count[j] - k;
            etree[p0 + k] = if k + 1 < s {
                (p0 + k + 1) as isize
            } else if parent[j] != NONE {
                first[parent[j]] as isize
            } else {
                -1
            };
        }
    }
    Tree {
        fwd,
        inv,
        etree,
        col_counts,
    }
}

/// The upper triangle of $P A P^\top$ (`fwd`, `inv` the permutation),
/// rows unsorted like faer's own permutation: what faer's analysis reads
/// (the tests' reference for [`light_upper`]). `(col_ptr, row_idx)`.
#[cfg(test)]
fn permuted_upper(
    a: SymbolicSparseColMatRef<'_, usize>,
    fwd: &[usize],
    inv: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let n = fwd.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(a.compute_nnz() / 2 + n);
    col_ptr.push(0);
    for (j, &old) in fwd.iter().enumerate() {
        row_idx.extend(
            a.row_idx_of_col_raw(old)
                .iter()
                .map(|&i| inv[i])
                .filter(|&i| i <= j),
        );
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

/// A lighter pattern with the factor structure of the upper triangle of
/// $P A P^\top$, built from the groups alone: the column of the k-th dof
/// of group g holds g's dofs up to it and the *first* dof of every group
/// eliminated before g and adjacent to it (not all of that group's dofs).
/// Eliminating that first dof fills its group's other dofs with the same
/// later neighbours, so $L$ (tree, counts, supernodes) is the same as for
/// $P A P^\top$ (the tests compare), and faer's supernodal analysis, which
/// climbs the tree from each entry of a column, takes half (2 dofs per
/// disk) to a third (3) of the steps. `(col_ptr, row_idx)`.
fn light_upper(c: &Compressed, group_order: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let ng = c.n_groups();
    let size = |g: usize| c.start[g + 1] - c.start[g];
    let mut gpos = vec![0usize; ng];
    let mut first = vec![0usize; ng];
    let mut at = 0;
    for (j, &g) in group_order.iter().enumerate() {
        gpos[g] = j;
        first[j] = at;
        at += size(g);
    }
    let n = at;
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(c.idx.len() * 2 + 3 * n);
    col_ptr.push(0);
    let mut earlier = Vec::new();
    for (j, &g) in group_order.iter().enumerate() {
        earlier.clear();
        earlier.extend(
            c.adjacent(g)
                .iter()
                .map(|&h| gpos[h])
                .filter(|&i| i < j)
                .map(|i| first[i]),
        );
        for k in 0..size(g) {
            row_idx.extend_from_slice(&earlier);
            row_idx.extend(first[j]..=first[j] + k);
            col_ptr.push(row_idx.len());
        }
    }
    (col_ptr, row_idx)
}

/// The supernodal symbolic factorization of `a` eliminated group by group
/// in `group_order`, from [`tree_and_counts`] and faer's supernodes
/// (`factorize_supernodal_symbolic_cholesky`). `c` must be `a`'s own
/// compressed graph ([`Compressed::exact`]).
///
/// `None` when faer would choose its simplicial factorization:
/// flops / nnz(L) at most 40 times `threshold` (faer's rule; 0 forces
/// supernodal).
pub fn grouped(
    a: SymbolicSparseColMatRef<'_, usize>,
    c: &Compressed,
    group_order: &[usize],
    threshold: f64,
) -> Option<GroupedCholesky> {
    if !c.exact {
        return None;
    }
    let n = a.ncols();
    let Tree {
        fwd,
        inv,
        etree,
        col_counts,
    } = tree_and_counts(c, group_order);
    // faer's flop count of the choice
    let (mut flops, mut l_nnz) = (0.0f64, 0usize);
    for &cc in &col_counts {
        flops += cc as f64 + (cc as f64) * (cc as f64 + 1.0) / 2.0;
        l_nnz += cc;
    }
    if n == 0 || flops / l_nnz as f64 <= threshold * SUPERNODAL_RATIO_FACTOR {
        return None;
    }
    let (col_ptr, row_idx) = light_upper(c, group_order);
    let upper = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &col_ptr, None, &row_idx);
    let mut mem =
        MemBuffer::new(supernodal::factorize_supernodal_symbolic_cholesky_scratch::<usize>(n));
    // SAFETY: `etree` is the elimination tree of `upper` in faer's format
    // (the parent, or -1 for a root), the one faer's prefactorization
    // computes for `upper` and for P A P^T alike (the tests compare the
    // trees and the column counts)
    let etree_ref = unsafe { EliminationTreeRef::<usize>::from_inner(&etree) };
    let supernodal = supernodal::factorize_supernodal_symbolic_cholesky(
        upper,
        etree_ref,
        &col_counts,
        MemStack::new(&mut mem),
        SymbolicSupernodalParams::default(),
    )
    .ok()?;
    Some(GroupedCholesky {
        supernodal,
        fwd,
        inv,
        a_nnz: a.compute_nnz(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::ordering::{compress, nd_groups};
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky, simplicial,
    };
    use faer::sparse::{SparseColMat, Triplet};

    /// A random SPD matrix on a random graph of `nodes` nodes, node v
    /// with `sizes[v]` dofs, each node's dofs coupled to each other and to
    /// all dofs of its neighbours (diagonally dominant).
    fn grouped_matrix(nodes: usize, sizes: &[usize], seed: u64) -> SparseColMat<usize, Real> {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        let mut start = vec![0];
        for v in 0..nodes {
            start.push(start[v] + sizes[v]);
        }
        let mut edges = vec![];
        for v in 0..nodes {
            // a chain (connected) plus random chords
            if v + 1 < nodes {
                edges.push((v, v + 1));
            }
            for _ in 0..2 {
                let w = next() % nodes;
                if w != v {
                    edges.push((v.min(w), v.max(w)));
                }
            }
        }
        let mut t = vec![];
        let mut diag = vec![1.0; start[nodes]];
        let mut couple = |a: usize, b: usize, t: &mut Vec<Triplet<usize, usize, Real>>| {
            for i in start[a]..start[a + 1] {
                for j in start[b]..start[b + 1] {
                    let v = -0.1 - 0.01 * ((i * 7 + j * 3) % 5) as Real;
                    t.push(Triplet::new(i, j, v));
                    t.push(Triplet::new(j, i, v));
                    diag[i] += 0.2;
                    diag[j] += 0.2;
                }
            }
        };
        for &(a, b) in &edges {
            couple(a, b, &mut t);
        }
        for v in 0..nodes {
            for i in start[v]..start[v + 1] {
                for j in start[v]..i {
                    t.push(Triplet::new(i, j, 0.05));
                    t.push(Triplet::new(j, i, 0.05));
                }
            }
        }
        for (i, d) in diag.iter().enumerate() {
            t.push(Triplet::new(i, i, 4.0 + d));
        }
        let n = start[nodes];
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn sizes(nodes: usize, pick: impl Fn(usize) -> usize) -> Vec<usize> {
        (0..nodes).map(pick).collect()
    }

    /// The tree and counts from the groups are faer's, computed on the
    /// dofs, for ND and for arbitrary group orders, uniform and mixed
    /// group sizes.
    #[test]
    fn the_tree_and_counts_of_the_groups_are_faers() {
        for (case, sz) in [
            sizes(300, |_| 3),
            sizes(300, |_| 2),
            sizes(300, |v| 1 + v % 3),
            sizes(200, |v| if v % 7 == 0 { 1 } else { 3 }),
        ]
        .into_iter()
        .enumerate()
        {
            let a = grouped_matrix(sz.len(), &sz, 11 + case as u64);
            let c = compress(a.symbolic());
            assert!(c.exact, "case {case}");
            assert_eq!(c.n_groups(), sz.len(), "case {case}");
            let nd = nd_groups(a.symbolic()).unwrap().1;
            let reversed: Vec<usize> = (0..sz.len()).rev().collect();
            let scrambled: Vec<usize> = (0..sz.len()).map(|v| (v * 37) % sz.len()).collect();
            for order in [nd, reversed, scrambled] {
                let t = tree_and_counts(&c, &order);
                let n = t.fwd.len();
                let (cp, ri) = permuted_upper(a.symbolic(), &t.fwd, &t.inv);
                let upper = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &cp, None, &ri);
                let mut etree = vec![0isize; n];
                let mut counts = vec![0usize; n];
                let mut mem = MemBuffer::new(simplicial::prefactorize_symbolic_cholesky_scratch::<
                    usize,
                >(n, ri.len()));
                simplicial::prefactorize_symbolic_cholesky(
                    &mut etree,
                    &mut counts,
                    upper,
                    MemStack::new(&mut mem),
                );
                assert_eq!(t.etree, etree, "case {case}: elimination tree");
                assert_eq!(t.col_counts, counts, "case {case}: column counts");
                // the lighter pattern has the same tree and counts
                let (lp, li) = light_upper(&c, &order);
                assert!(li.len() < ri.len(), "case {case}: not lighter");
                let light = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &lp, None, &li);
                let (mut e2, mut c2) = (vec![0isize; n], vec![0usize; n]);
                simplicial::prefactorize_symbolic_cholesky(
                    &mut e2,
                    &mut c2,
                    light,
                    MemStack::new(&mut mem),
                );
                assert_eq!((e2, c2), (etree, counts), "case {case}: light pattern");
            }
        }
    }

    /// The grouped analysis factorizes to faer's factor on the same
    /// order, bit for bit ($LL^\top$ and $LDL^\top$), and solves alike.
    #[test]
    fn the_grouped_factor_is_faers_factor() {
        for sz in [sizes(400, |_| 3), sizes(400, |v| 1 + v % 3)] {
            let a = grouped_matrix(sz.len(), &sz, 5);
            let n = a.nrows();
            let (c, order) = nd_groups(a.symbolic()).unwrap();
            let g = CholSymbolic::Grouped(grouped(a.symbolic(), &c, &order, 0.0).expect("forced"));
            let fwd = crate::solve::ordering::expand(&c, &order);
            let mut inv = vec![0; n];
            for (s, &d) in fwd.iter().enumerate() {
                inv[d] = s;
            }
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold:
                    faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            };
            let f = CholSymbolic::Faer(
                factorize_symbolic_cholesky(
                    a.symbolic(),
                    Side::Lower,
                    SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, n)),
                    params,
                )
                .unwrap(),
            );
            assert!(matches!(f.raw(), RawRef::Supernodal(_)));
            assert_eq!(g.len_val(), f.len_val());
            assert_eq!(g.perm_fwd(), f.perm_fwd());
            let b = Mat::from_fn(n, 2, |i, c| ((i * (c + 3)) % 11) as Real - 5.0);
            for llt in [true, false] {
                let mut lg = vec![0.0; g.len_val()];
                let mut lf = vec![0.0; f.len_val()];
                if llt {
                    assert!(g.factorize_llt(&mut lg, a.as_ref(), Par::Seq));
                    assert!(f.factorize_llt(&mut lf, a.as_ref(), Par::Seq));
                } else {
                    g.factorize_ldlt(&mut lg, a.as_ref(), Par::Seq).unwrap();
                    f.factorize_ldlt(&mut lf, a.as_ref(), Par::Seq).unwrap();
                }
                assert!(lg == lf, "llt {llt}: the factors differ");
                let (mut xg, mut xf) = (b.clone(), b.clone());
                g.solve_in_place(llt, &lg, xg.as_mut(), Par::Seq);
                f.solve_in_place(llt, &lf, xf.as_mut(), Par::Seq);
                assert!(xg == xf, "llt {llt}: the solutions differ");
                // and it is a solution: A x = b to round-off
                let ax = a.as_ref() * xg.as_ref();
                let r = (&ax - &b).norm_max() / b.norm_max();
                assert!(r < 1e-12, "llt {llt}: residual {r:e}");
            }
        }
    }

    /// A pattern whose compressed graph is not its own (one triangle
    /// stored) gets no grouped analysis; `nd` falls back to faer's.
    #[test]
    fn only_an_exact_compression_is_grouped() {
        let sz = sizes(50, |_| 2);
        let a = grouped_matrix(50, &sz, 3);
        let n = a.nrows();
        let lower: Vec<_> = (0..n)
            .flat_map(|j| {
                let a = a.as_ref();
                a.row_idx_of_col(j)
                    .zip(a.val_of_col(j))
                    .filter(move |(i, _)| *i >= j)
                    .map(move |(i, &v)| Triplet::new(i, j, v))
                    .collect::<Vec<_>>()
            })
            .collect();
        let l = SparseColMat::try_new_from_triplets(n, n, &lower).unwrap();
        let (c, order) = nd_groups(l.symbolic()).unwrap();
        assert!(!c.exact);
        assert!(grouped(l.symbolic(), &c, &order, 0.0).is_none());
        let an = crate::solve::analyze_ordered(
            l.as_ref(),
            crate::solve::Kind::Ldlt,
            crate::solve::Supernodal::Always,
            crate::solve::Ordering::NestedDissection,
        )
        .unwrap();
        assert!(matches!(
            an,
            crate::solve::Analysis::Ldlt(crate::solve::LdltAnalysis {
                symbolic: CholSymbolic::Faer(_),
                ..
            })
        ));
    }
}
