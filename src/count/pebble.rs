//! The pebble game (Jacobs & Hendrickson 1997; Lee & Streinu 2008) for the
//! generic rank of a contact network and its rigid clusters.
//!
//! A $(k, l)$ game: every vertex holds $k$ pebbles, an edge is accepted
//! (independent) when $l + 1$ pebbles can be gathered on its two ends, and
//! one of them then covers it. Accepted edges are the generic rank.
//!
//! - Frictionless disks are joints with two degrees of freedom and a contact
//!   is one bar: the $(2, 3)$ game (Laman). The floor is one rigid body made
//!   of the floor disks that are touched, held together by $2G - 3$ extra
//!   bars inserted first; the contact bars accepted after them are the rank
//!   with the floor pinned (pinning a rigid body removes exactly its three
//!   rigid motions, which the extra bars already took away).
//! - Frictional disks are bodies with three degrees of freedom and a contact
//!   is two bars through the contact point: the body-bar $(3, 3)$ game (Tay).
//!   The whole floor is one body; pinning it removes its three motions, the
//!   same three the $(3, 3)$ count discounts, so the accepted bars are the
//!   rank with the floor pinned.
//!
//! Speed-ups keep piles of $10^5$ disks of either friction well under a
//! second (`benches/count.rs`):
//! - Joints ($k = 2$): a failed search visits a set with $k|R| - l$ edges:
//!   a rigid region, tagged so that later edges inside it are rejected at
//!   once (rigidity only grows as edges are added, so the tag never goes
//!   stale); regions sharing two joints merge (union-find). A joint that
//!   gets two accepted edges into a tagged region joins it (Henneberg: a
//!   joint on two bars attached to a rigid body is rigid with it). A bar to
//!   a joint with no bar yet, and a joint's second bar into the rigid
//!   region its first bar reaches, are independent (Henneberg steps) and are
//!   accepted without a search, covered by the joint's own pebble.
//! - Bodies ($k = 3$): a rigid region is contracted into one body, which
//!   keeps the region's three free pebbles and its edges to the outside
//!   (Tay: for body-bar frameworks the rank of the rest is that of the
//!   contracted graph; in matroid terms, a tight set of the union of three
//!   graphic matroids can be contracted). After every accepted edge the
//!   game checks whether its two ends became rigid together, so rigid
//!   regions are contracted as soon as they form and the searches never
//!   cross them.
//! - Edges are best inserted bottom-up ([`crate::count`] sorts them by the
//!   height of the upper disk), so that a disk meets its supports before
//!   the disks it carries and joins the grounded region by the shortcuts.
//!
//! NOTE: the game sees the graph only, so it is the rank for generic
//! positions of the same graph. It can differ from the rank of the pile's own
//! geometry (i) at special positions, e.g. parallel contact normals through
//! one disk or a hand-built lattice, and (ii) through the periodic boundary:
//! on a strip of fixed width a cluster that wraps around it cannot rotate,
//! so it can take one independent constraint more than the planar count the
//! game uses. A grounded cluster is unaffected by (ii) (the floor is pinned
//! and already wraps); a floating cluster that wraps around the strip is
//! rare in a pile but possible, and
//! [`Clusters::pebble_exact_on_strip`](super::Clusters::pebble_exact_on_strip)
//! reports whether there is one. The counting report therefore uses the
//! numerical rank where it can and cross-checks the two.

/// No region tag.
const NONE: u32 = u32::MAX;

/// The state of a $(k, l)$ pebble game on a multigraph.
#[derive(Clone, Debug)]
pub struct PebbleGame {
    k: u8,
    l: u8,
    free: Vec<u8>,
    /// Directed (pebble-covered) edges: `out[v]` lists the heads of edges
    /// whose pebble sits on v.
    out: Vec<Vec<u32>>,
    /// Undirected neighbours through accepted edges.
    accepted_nbrs: Vec<Vec<u32>>,
    region: Vec<u32>,
    /// Union-find over region tags: two rigid regions that share two
    /// joints (or one body) form one rigid region.
    region_parent: Vec<u32>,
    seen: Vec<u32>,
    stamp: u32,
    parent: Vec<u32>,
    queue: Vec<u32>,
    visited: Vec<u32>,
    accepted: usize,
    /// Body contraction for $k = 3$: union-find over the vertices; a rigid
    /// region found by the game becomes one body (its root), which holds
    /// the region's three free pebbles and its edges to the outside.
    body: Vec<u32>,
}

impl PebbleGame {
    /// A game on `n` vertices with `k` pebbles each, accepting an edge when
    /// `l + 1` pebbles can be gathered on its ends ($l < 2k$).
    pub fn new(n: usize, k: u8, l: u8) -> Self {
        assert!(l < 2 * k, "the ({k}, {l}) game needs l < 2k");
        Self {
            k,
            l,
            free: vec![k; n],
            out: vec![Vec::new(); n],
            accepted_nbrs: vec![Vec::new(); n],
            region: vec![NONE; n],
            region_parent: Vec::new(),
            seen: vec![0; n],
            stamp: 0,
            parent: vec![NONE; n],
            queue: Vec::new(),
            visited: Vec::new(),
            accepted: 0,
            body: (0..n as u32).collect(),
        }
    }

    /// The body (union-find root) of vertex v; v itself for $k = 2$.
    fn body_of(&mut self, mut v: u32) -> u32 {
        while self.body[v as usize] != v {
            let up = self.body[self.body[v as usize] as usize];
            self.body[v as usize] = up;
            v = up;
        }
        v
    }

    /// Contract the rigid region `self.visited` (body roots) into one body
    /// ($k = 3$ only). A body-bar region that cannot gather $l + 1 = 4$
    /// pebbles is rigid and holds exactly three free pebbles; by Tay's
    /// theorem the rank of the rest of the graph is that of the graph with
    /// the region replaced by a single body, so the game continues on the
    /// contracted graph, where the searches stay short. Edges inside the
    /// region are dropped lazily, when a search meets them.
    fn contract_visited(&mut self) {
        let mut roots = std::mem::take(&mut self.visited);
        roots.sort_unstable();
        roots.dedup();
        let Some(&r) = roots.iter().max_by_key(|&&v| self.out[v as usize].len()) else {
            self.visited = roots;
            return;
        };
        for &v in &roots {
            if v == r {
                continue;
            }
            self.body[v as usize] = r;
            self.free[r as usize] += self.free[v as usize];
            self.free[v as usize] = 0;
            let moved = std::mem::take(&mut self.out[v as usize]);
            self.out[r as usize].extend(moved);
        }
        debug_assert!(
            self.free[r as usize] <= self.k,
            "a rigid body keeps k pebbles"
        );
        roots.clear();
        self.visited = roots;
    }

    /// [`PebbleGame::insert`] for bodies ($k = 3$), with contraction.
    fn insert_body(&mut self, a: u32, b: u32) -> bool {
        let (a, b) = (self.body_of(a), self.body_of(b));
        if a == b {
            return false;
        }
        let want = self.l + 1;
        if !self.gather(a, b, want) {
            self.contract_visited();
            return false;
        }
        if self.free[a as usize] > 0 {
            self.free[a as usize] -= 1;
            self.out[a as usize].push(b);
        } else {
            self.free[b as usize] -= 1;
            self.out[b as usize].push(a);
        }
        self.accepted += 1;
        // the new edge may have closed a rigid region around a and b
        if !self.gather(a, b, want) {
            self.contract_visited();
        }
        true
    }

    /// Number of accepted (independent) edges so far.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Tag `vertices` as one rigid region (the caller knows it is rigid).
    /// A tagged region that shares two joints ($k = 2$) or one body
    /// ($k = 3$) with it is rigidly joined to it, and the two merge.
    pub fn mark_rigid(&mut self, vertices: &[u32]) {
        if self.k == 3 {
            // one body with three pebbles, whatever the parts held
            let mut roots: Vec<u32> = vertices.iter().map(|&v| self.body_of(v)).collect();
            roots.sort_unstable();
            roots.dedup();
            if roots.len() > 1 {
                self.visited = roots;
                self.contract_visited();
                let r = self.body_of(vertices[0]);
                self.free[r as usize] = self.free[r as usize].min(self.k);
            }
            return;
        }
        let id = self.region_parent.len() as u32;
        self.region_parent.push(id);
        let need = if self.k == 2 { 2 } else { 1 };
        let mut shared: Vec<(u32, usize)> = Vec::new();
        for &v in vertices {
            let r = self.region_of(v);
            if r == NONE {
                continue;
            }
            match shared.iter_mut().find(|(q, _)| *q == r) {
                Some(e) => e.1 += 1,
                None => shared.push((r, 1)),
            }
        }
        for (q, count) in shared {
            if count >= need {
                let root = self.find(q);
                self.region_parent[root as usize] = id;
            }
        }
        for &v in vertices {
            self.region[v as usize] = id;
        }
    }

    fn find(&mut self, mut r: u32) -> u32 {
        while self.region_parent[r as usize] != r {
            let up = self.region_parent[self.region_parent[r as usize] as usize];
            self.region_parent[r as usize] = up;
            r = up;
        }
        r
    }

    /// The rigid region of vertex v (root tag), or `NONE`.
    fn region_of(&mut self, v: u32) -> u32 {
        let r = self.region[v as usize];
        if r == NONE { NONE } else { self.find(r) }
    }

    fn new_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        self.stamp
    }

    /// Breadth-first search from `root` (not entering `block`) for a free
    /// pebble; if found, move it to `root` along the path. Visited vertices
    /// are appended to `self.visited`.
    fn fetch(&mut self, root: u32, block: u32) -> bool {
        let stamp = self.new_stamp();
        self.seen[root as usize] = stamp;
        self.seen[block as usize] = stamp;
        self.queue.clear();
        self.queue.push(root);
        let mut head = 0;
        while head < self.queue.len() {
            let x = self.queue[head];
            head += 1;
            self.visited.push(x);
            let mut idx = 0;
            while idx < self.out[x as usize].len() {
                let mut y = self.out[x as usize][idx];
                if self.k == 3 {
                    y = self.body_of(y);
                    if y == x {
                        // an edge inside a contracted body
                        self.out[x as usize].swap_remove(idx);
                        continue;
                    }
                    self.out[x as usize][idx] = y;
                }
                idx += 1;
                if self.seen[y as usize] == stamp {
                    continue;
                }
                self.seen[y as usize] = stamp;
                self.parent[y as usize] = x;
                if self.free[y as usize] > 0 {
                    self.free[y as usize] -= 1;
                    let mut c = y;
                    while c != root {
                        let p = self.parent[c as usize];
                        // the edge p -> c now points c -> p
                        let list = &mut self.out[p as usize];
                        let at = list
                            .iter()
                            .position(|&h| h == c)
                            .expect("edge on the search path");
                        list.swap_remove(at);
                        self.out[c as usize].push(p);
                        c = p;
                    }
                    self.free[root as usize] += 1;
                    return true;
                }
                self.queue.push(y);
            }
        }
        false
    }

    /// Gather up to `want` pebbles on `a` and `b`; returns whether it
    /// succeeded. On failure `self.visited` holds the region reachable from
    /// them (a rigid region when `want = l + 1`).
    fn gather(&mut self, a: u32, b: u32, want: u8) -> bool {
        let (ai, bi) = (a as usize, b as usize);
        loop {
            if self.free[ai] + self.free[bi] >= want {
                return true;
            }
            self.visited.clear();
            if self.free[ai] < self.k && self.fetch(a, b) {
                continue;
            }
            if self.free[bi] < self.k && self.fetch(b, a) {
                continue;
            }
            self.visited.push(a);
            self.visited.push(b);
            return false;
        }
    }

    /// Offer the edge (a, b); returns whether it is independent of the
    /// edges accepted so far (and then adds it).
    pub fn insert(&mut self, a: u32, b: u32) -> bool {
        if self.k == 3 {
            return self.insert_body(a, b);
        }
        let (ai, bi) = (a as usize, b as usize);
        debug_assert_ne!(a, b);
        let ra = self.region_of(a);
        let rb = self.region_of(b);
        if ra != NONE && ra == rb {
            return false;
        }
        // Henneberg shortcuts, no search: a bar to a joint with no bar yet
        // is independent, and so is a second bar from a joint to another
        // joint of the rigid region its first bar reaches; the joint's own
        // pebble covers it (every joint keeps free + out-degree = k, all a
        // later search needs).
        for (x, y, ry) in [(a, b, rb), (b, a, ra)] {
            let nb = &self.accepted_nbrs[x as usize];
            let fresh = nb.is_empty();
            let second = nb.len() == 1 && nb[0] != y && ry != NONE && {
                let first = nb[0];
                self.region_of(first) == ry
            };
            if (fresh || second) && self.free[x as usize] > 0 {
                self.free[x as usize] -= 1;
                self.out[x as usize].push(y);
                self.accept(a, b);
                return true;
            }
        }
        if !self.gather(a, b, self.l + 1) {
            let visited = std::mem::take(&mut self.visited);
            self.mark_rigid(&visited);
            self.visited = visited;
            return false;
        }
        if self.free[ai] > 0 {
            self.free[ai] -= 1;
            self.out[ai].push(b);
        } else {
            self.free[bi] -= 1;
            self.out[bi].push(a);
        }
        self.accept(a, b);
        true
    }

    /// Book an accepted (covered) edge of the joint game.
    fn accept(&mut self, a: u32, b: u32) {
        self.accepted += 1;
        self.accepted_nbrs[a as usize].push(b);
        self.accepted_nbrs[b as usize].push(a);
        self.absorb(a, b);
        self.absorb(b, a);
    }

    /// If `a` now has k accepted edges into the region of `b`, it is rigid
    /// with that region.
    fn absorb(&mut self, a: u32, b: u32) {
        let r = self.region_of(b);
        if r == NONE || self.region_of(a) == r {
            return;
        }
        let mut into = 0;
        for idx in 0..self.accepted_nbrs[a as usize].len() {
            let c = self.accepted_nbrs[a as usize][idx];
            if self.region_of(c) == r {
                into += 1;
            }
        }
        if into >= self.k as usize {
            // a joins r; if a was in another region, that one shares only a
            // with r, which for bodies (k = 3) is enough to merge them
            let old = self.region_of(a);
            self.region[a as usize] = r;
            if old != NONE && self.k == 3 {
                self.region_parent[old as usize] = r;
            }
        }
    }

    /// Rigid clusters of the accepted edges: vertex sets, each a maximal
    /// rigid component with at least one edge. For the $(2, 3)$ game a vertex
    /// can belong to several (a hinge); for $(3, 3)$ they are disjoint.
    /// Vertices of no cluster are rigid on their own only.
    pub fn rigid_clusters(&mut self, edges: &[(u32, u32)]) -> Vec<Vec<u32>> {
        let n = self.free.len();
        if self.k == 3 {
            // bodies: contract every rigid pair that is left, then the
            // bodies of two or more vertices are the clusters
            for &(a, b) in edges {
                let (a, b) = (self.body_of(a), self.body_of(b));
                if a != b && !self.gather(a, b, self.l + 1) {
                    self.contract_visited();
                }
            }
            let mut by_root: Vec<Vec<u32>> = vec![Vec::new(); n];
            for v in 0..n as u32 {
                let r = self.body_of(v);
                by_root[r as usize].push(v);
            }
            let mut touched = vec![false; n];
            for &(a, b) in edges {
                touched[a as usize] = true;
                touched[b as usize] = true;
            }
            return by_root
                .into_iter()
                .filter(|m| m.len() >= 2 && m.iter().any(|&v| touched[v as usize]))
                .collect();
        }
        let mut member_of: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut clusters: Vec<Vec<u32>> = Vec::new();
        let mut in_cluster = vec![NONE; n];
        let mut floppy = vec![NONE; n];
        for &(a, b) in edges {
            let (ai, bi) = (a as usize, b as usize);
            if member_of[ai].iter().any(|c| member_of[bi].contains(c)) {
                continue;
            }
            // a, b are rigid together iff l + 1 pebbles cannot be gathered
            if self.gather(a, b, self.l + 1) {
                continue;
            }
            // now exactly l pebbles sit on {a, b}; a vertex is in the
            // cluster iff it cannot fetch a pebble (not entering a, b).
            let id = clusters.len() as u32;
            let mut cluster = vec![a, b];
            in_cluster[ai] = id;
            in_cluster[bi] = id;
            let mut frontier = vec![a, b];
            while let Some(x) = frontier.pop() {
                for idx in 0..self.accepted_nbrs[x as usize].len() {
                    let w = self.accepted_nbrs[x as usize][idx];
                    let wi = w as usize;
                    if in_cluster[wi] == id || floppy[wi] == id {
                        continue;
                    }
                    match self.reaches_pebble(w, a, b, id, &in_cluster, &floppy) {
                        Ok(()) => {
                            // the visited path can reach a pebble
                            for &v in &self.visited {
                                floppy[v as usize] = id;
                            }
                        }
                        Err(()) => {
                            for &v in &self.visited {
                                if in_cluster[v as usize] != id {
                                    in_cluster[v as usize] = id;
                                    cluster.push(v);
                                    frontier.push(v);
                                }
                            }
                        }
                    }
                }
            }
            for &v in &cluster {
                member_of[v as usize].push(id);
            }
            clusters.push(cluster);
        }
        clusters
    }

    /// Depth-first search from `w` for a free pebble without moving it,
    /// not entering a, b or known members; `Ok` if one is reachable (then
    /// `visited` holds the path to it), `Err` if not (then `visited` holds
    /// everything reached, all rigid with a, b).
    fn reaches_pebble(
        &mut self,
        w: u32,
        a: u32,
        b: u32,
        id: u32,
        in_cluster: &[u32],
        floppy: &[u32],
    ) -> Result<(), ()> {
        let stamp = self.new_stamp();
        self.visited.clear();
        self.seen[a as usize] = stamp;
        self.seen[b as usize] = stamp;
        self.seen[w as usize] = stamp;
        self.queue.clear();
        self.queue.push(w);
        self.parent[w as usize] = NONE;
        while let Some(x) = self.queue.pop() {
            self.visited.push(x);
            if self.free[x as usize] > 0 || floppy[x as usize] == id {
                // every vertex on the path back to w reaches that pebble
                self.visited.clear();
                let mut c = x;
                while c != NONE {
                    self.visited.push(c);
                    c = self.parent[c as usize];
                }
                return Ok(());
            }
            for idx in 0..self.out[x as usize].len() {
                let y = self.out[x as usize][idx];
                if self.seen[y as usize] == stamp || in_cluster[y as usize] == id {
                    continue;
                }
                self.seen[y as usize] = stamp;
                self.parent[y as usize] = x;
                self.queue.push(y);
            }
        }
        Err(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laman_triangle_and_a_redundant_bar() {
        let mut g = PebbleGame::new(4, 2, 3);
        assert!(g.insert(0, 1) && g.insert(1, 2) && g.insert(2, 0));
        // K4 has 6 edges, 2*4-3 = 5 independent
        assert!(g.insert(3, 0) && g.insert(3, 1));
        assert!(!g.insert(3, 2));
        assert_eq!(g.accepted(), 5);
        let edges = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 1)];
        let c = g.rigid_clusters(&edges);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].len(), 4);
    }

    #[test]
    fn square_is_floppy_with_four_clusters() {
        let mut g = PebbleGame::new(4, 2, 3);
        let edges = [(0, 1), (1, 2), (2, 3), (3, 0)];
        for &(a, b) in &edges {
            assert!(g.insert(a, b));
        }
        let c = g.rigid_clusters(&edges);
        assert_eq!(c.len(), 4, "{c:?}");
        assert!(c.iter().all(|k| k.len() == 2));
    }

    /// Rank of a generic realization, by SVD: bar-joint (k = 2, random
    /// joint positions) or body-bar (k = 3, random bar lines).
    fn numeric_rank(n: usize, k: usize, edges: &[(u32, u32)], seed: u64) -> usize {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let p: Vec<[f64; 2]> = (0..n).map(|_| [rng.random(), rng.random()]).collect();
        let mut m = nalgebra::DMatrix::<f64>::zeros(edges.len(), k * n);
        for (r, &(a, b)) in edges.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            if k == 2 {
                for c in 0..2 {
                    let d = p[a][c] - p[b][c];
                    m[(r, 2 * a + c)] = d;
                    m[(r, 2 * b + c)] = -d;
                }
            } else {
                let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let (nx, ny) = (t.cos(), t.sin());
                let (px, py): (f64, f64) = (rng.random(), rng.random());
                let row = [nx, ny, px * ny - py * nx];
                for c in 0..3 {
                    m[(r, 3 * a + c)] += row[c];
                    m[(r, 3 * b + c)] -= row[c];
                }
            }
        }
        m.rank(1e-9)
    }

    #[test]
    fn the_rank_is_the_generic_rank_of_random_frameworks() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for trial in 0..60 {
            let k = if trial % 2 == 0 { 2 } else { 3 };
            let n = rng.random_range(4..14usize);
            let m = rng.random_range(n..4 * n);
            let edges: Vec<(u32, u32)> = (0..m)
                .filter_map(|_| {
                    let a = rng.random_range(0..n as u32);
                    let b = rng.random_range(0..n as u32);
                    (a != b).then_some((a, b))
                })
                .collect();
            let mut g = PebbleGame::new(n, k as u8, 3);
            for &(a, b) in &edges {
                g.insert(a, b);
            }
            let want = numeric_rank(n, k, &edges, trial);
            assert_eq!(
                g.accepted(),
                want,
                "trial {trial}: k = {k}, n = {n}, {edges:?}"
            );
            // rigid clusters: a cluster's edges have full rank 3|C| - 3 or
            // 2|C| - 3 (checked numerically), clusters of bodies are disjoint
            let clusters = g.rigid_clusters(&edges);
            for c in &clusters {
                let inside: Vec<(u32, u32)> = edges
                    .iter()
                    .copied()
                    .filter(|(a, b)| c.contains(a) && c.contains(b))
                    .collect();
                let r = numeric_rank(n, k, &inside, trial + 100);
                assert_eq!(r, k * c.len() - 3, "trial {trial}: cluster {c:?} not rigid");
            }
            if k == 3 {
                let mut seen = vec![false; n];
                for &v in clusters.iter().flatten() {
                    assert!(!std::mem::replace(&mut seen[v as usize], true));
                }
            }
        }
    }

    #[test]
    fn body_bar_two_bodies() {
        // two bodies: 3 bars make them one rigid body, a 4th is redundant
        let mut g = PebbleGame::new(2, 3, 3);
        assert!(g.insert(0, 1) && g.insert(0, 1));
        let two = g.clone().rigid_clusters(&[(0, 1)]);
        assert!(
            two.is_empty(),
            "two bars do not make two bodies rigid: {two:?}"
        );
        assert!(g.insert(0, 1));
        assert!(!g.insert(0, 1));
        assert_eq!(g.rigid_clusters(&[(0, 1)]).len(), 1);
    }
}
