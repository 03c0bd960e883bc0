//! The isostaticity counting report of a pile (paper Sec. 3; PHYSICS.md §
//! Reports).
//!
//! Reads a [`Pile`]; builds its [`ContactNetwork`] (rattlers removed with
//! the friction-aware rule of [`find_rattlers`](crate::network::find_rattlers))
//! and produces a [`CountReport`]: the coordination ([`Coordination`]), the
//! Maxwell-Calladine count with the exact rank of the compatibility matrix
//! ([`Rigidity`]), the rigid clusters of the pebble game ([`Clusters`]) and
//! the histogram of $\zeta = |f_t| / f_n$ ([`ZetaHistogram`]). Entry point:
//! [`count`]; [`summarize`] averages reports over piles of the same scene
//! parameters. Next stage: the CLI prints them.
//!
//! The rank: $N_f = N_{dof} - \mathrm{rank}$, $N_s = N_{con} - \mathrm{rank}$
//! (floor disks pinned, so there are no rigid motions to subtract). It is
//! taken from the singular values of the dense compatibility matrix
//! ([`compat`]) when the pile is small enough ([`NumericPolicy`]), which is
//! exact for the pile's own geometry up to the stated tolerance, and from
//! the pebble game ([`pebble`]) otherwise, which is the rank of the same
//! graph at generic positions. Both are computed where both can be, and the
//! report says whether they agree.

pub mod compat;
mod coordination;
pub mod pebble;
mod summary;
mod zeta;

pub use compat::{Dofs, NumericRank, RankError, compatibility_matrix, numeric_rank};
pub use coordination::{BULK_DEPTH, Coordination, coordination, surface_depths};
pub use pebble::PebbleGame;
pub use summary::{Group, Stat, summarize};
pub use zeta::{ZETA_BINS_PER_DECADE, ZETA_MAX, ZETA_MIN, ZetaHistogram, zeta_histogram};

use std::collections::HashMap;

use crate::law::Friction;
use crate::math::{Real, wrap_x};
use crate::network::{Body, ContactNetwork, NetContact, NetworkError};
use crate::pile::Pile;

/// Whether the count gives disks a rotation and contacts a tangential
/// constraint: the response's choice ([`crate::stiffness::Tangential`]), so
/// the count and the stiffness of one model agree. `On`: 3 dof per disk, 2
/// constraints per contact; `Off`: 2 dof per disk, 1 constraint per contact.
pub use crate::stiffness::Tangential;

/// When to compute the numerical rank.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumericPolicy {
    /// When the compatibility matrix has at most this many columns (dense
    /// SVD, $O(N_{dof}^3)$ time and $8 N_{dof} N_{con}$ bytes).
    UpTo(usize),
    /// Always.
    Always,
    /// Never: the pebble game alone.
    Never,
}

/// Most memory the dense SVD of [`numeric_rank`] may take (the matrix and
/// its factors, about three copies of it): 8 GiB.
pub const MAX_DENSE_BYTES: u64 = 8 << 30;

/// Default limit of [`NumericPolicy::UpTo`]: 2500 columns, a second or so,
/// enough for the frictionless N = 1200 response piles.
pub const NUMERIC_MAX_DOF: usize = 2500;

/// Knobs of [`count`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CountParams {
    /// Tangential degrees of freedom.
    pub tangential: Tangential,
    /// Numerical rank policy.
    pub numeric: NumericPolicy,
    /// Remove rattlers (the count of the report); `false` counts every
    /// mobile disk, for hand-built networks.
    pub remove_rattlers: bool,
    /// Decompose into rigid clusters (`false`: [`CountReport::clusters`] is
    /// empty; the rank is unaffected).
    pub clusters: bool,
}

impl Default for CountParams {
    fn default() -> Self {
        Self {
            tangential: Tangential::Auto,
            numeric: NumericPolicy::UpTo(NUMERIC_MAX_DOF),
            remove_rattlers: true,
            clusters: true,
        }
    }
}

/// Why a pile could not be counted.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CountError {
    /// The contact network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The SVD failed.
    #[error(transparent)]
    Rank(#[from] RankError),
    /// The dense SVD asked for would not fit in memory.
    #[error(
        "the dense SVD of the {rows} x {cols} compatibility matrix needs about {gib:.0} GiB, more \
         than the {limit} GiB isopile allows; take the rank from the pebble game (--numeric never, \
         or a smaller --max-numeric-dof)",
        limit = MAX_DENSE_BYTES / (1u64 << 30)
    )]
    TooLargeForSvd {
        /// Constraints.
        rows: usize,
        /// Degrees of freedom.
        cols: usize,
        /// Memory it would take, GiB.
        gib: f64,
    },
    /// No mobile disk is held: nothing to count. A verdict (isostatic,
    /// with $N_f = N_s = 0$) would be empty and misleading.
    #[error(
        "no mobile degree of freedom: all {n} mobile disk(s) are rattlers (no disk is held by its \
         contacts{}); there is no contact network to count",
        if *floor_contacts == 0 { "; no disk touches the floor: the disks are in the air" } else { "" }
    )]
    NoDegreesOfFreedom {
        /// Mobile disks.
        n: usize,
        /// Contacts with the floor.
        floor_contacts: usize,
    },
}

/// The isostaticity verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// $N_f = N_s = 0$.
    Isostatic,
    /// $N_s > 0$, $N_f = 0$.
    Hyperstatic,
    /// $N_f > 0$, $N_s = 0$.
    NotRigid,
    /// $N_f > 0$ and $N_s > 0$: parts over- and parts under-constrained.
    NotRigidAndHyperstatic,
}

impl Verdict {
    /// The report spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Isostatic => "isostatic",
            Verdict::Hyperstatic => "hyperstatic",
            Verdict::NotRigid => "not rigid",
            Verdict::NotRigidAndHyperstatic => "not rigid, hyperstatic",
        }
    }
}

/// Which computation gave the rank of the report; `numeric` or `pebble`
/// in reports and study records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RankMethod {
    /// Singular values of the compatibility matrix.
    Numeric,
    /// The pebble game (generic rank).
    Pebble,
}

impl RankMethod {
    /// `numeric` or `pebble`.
    pub fn as_str(self) -> &'static str {
        match self {
            RankMethod::Numeric => "numeric",
            RankMethod::Pebble => "pebble",
        }
    }
}

/// The Maxwell-Calladine count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigidity {
    /// Degrees of freedom and constraints used.
    pub dofs: Dofs,
    /// $N_{dof}$: 2 or 3 per non-rattler mobile disk.
    pub n_dof: usize,
    /// $N_{con}$: 1 or 2 per active contact.
    pub n_con: usize,
    /// The rank used (numeric where computed, else pebble).
    pub rank: usize,
    /// Floppy modes $N_f = N_{dof} - \mathrm{rank}$.
    pub floppy_modes: usize,
    /// States of self-stress $N_s = N_{con} - \mathrm{rank}$.
    pub self_stress_states: usize,
    /// Where `rank` comes from.
    pub method: RankMethod,
    /// The numerical rank, if computed.
    pub numeric: Option<NumericRank>,
    /// The pebble-game rank.
    pub pebble_rank: usize,
    /// Frictionless disks held by exactly two contacts on one line through
    /// their centre (to 1e-9 rad), and the first of them: each has a
    /// floppy motion across that line which the pebble game, counting the
    /// generic rank of the contact graph, does not see (see
    /// [`Rigidity::generic_warning`]).
    pub collinear: (usize, Option<u32>),
}

impl Rigidity {
    /// A warning when the rank is the pebble game's and the geometry is
    /// not generic where it can be seen to be (a disk held by two collinear
    /// contacts): the true rank is lower than the count says.
    pub fn generic_warning(&self) -> Option<String> {
        match (self.method, self.collinear) {
            (RankMethod::Pebble, (k, Some(first))) if k > 0 => Some(format!(
                "{k} disk(s) are held by exactly two collinear contacts (the first: mobile disk \
                 {first}): each can move across that line, a floppy mode the pebble game's \
                 generic rank does not count, so the rank is too high and N_f too low; \
                 --numeric always gives the exact rank"
            )),
            _ => None,
        }
    }

    /// A warning when the SVD finds a lower rank than the pebble game: the
    /// rigid clusters, which are the pebble game's, are then too large.
    pub fn clusters_warning(&self) -> Option<String> {
        (self.pebble_agrees() == Some(false)).then(|| {
            format!(
                "the rigid clusters come from the pebble game, whose generic rank {} is above \
                 the exact rank {} of this geometry: the clusters may join disks that are not \
                 rigid together",
                self.pebble_rank, self.rank
            )
        })
    }

    /// The verdict of the count.
    pub fn verdict(&self) -> Verdict {
        match (self.floppy_modes > 0, self.self_stress_states > 0) {
            (false, false) => Verdict::Isostatic,
            (false, true) => Verdict::Hyperstatic,
            (true, false) => Verdict::NotRigid,
            (true, true) => Verdict::NotRigidAndHyperstatic,
        }
    }

    /// Whether the pebble game agrees with the numerical rank (`None` if
    /// the numerical rank was not computed).
    pub fn pebble_agrees(&self) -> Option<bool> {
        self.numeric.map(|n| n.rank == self.pebble_rank)
    }
}

/// Rigid clusters of the pebble game.
#[derive(Clone, Debug, PartialEq)]
pub struct Clusters {
    /// Mobile disks of each cluster, largest first. For frictionless disks
    /// a disk can sit in two clusters (a hinge); for frictional disks the
    /// clusters are disjoint and a disk rigid with nothing is a cluster of
    /// one.
    pub members: Vec<Vec<u32>>,
    /// Whether each cluster is rigid with the floor.
    pub grounded: Vec<bool>,
    /// Whether each cluster closes a loop around the periodic strip while
    /// not rigid with the floor (see [`Clusters::pebble_exact_on_strip`]).
    pub wraps: Vec<bool>,
    /// Cluster of each mobile disk (the largest one holding it), `None`
    /// for rattlers.
    pub cluster_of: Vec<Option<u32>>,
}

impl Clusters {
    /// Number of clusters.
    pub fn count(&self) -> usize {
        self.members.len()
    }

    /// Whether the pebble game's planar count is the generic rank on the
    /// periodic strip too. A constraint the planar count rejects lies in a
    /// rigid cluster; on a strip of fixed width a cluster that wraps around
    /// it cannot rotate, so it can hold one independent constraint more.
    /// A cluster rigid with the (pinned) floor cannot move at all, so only
    /// floating wrapping clusters matter; with none the two counts agree.
    pub fn pebble_exact_on_strip(&self) -> bool {
        !self.wraps.iter().any(|&w| w)
    }

    /// Size of the largest cluster, in mobile disks.
    pub fn largest(&self) -> usize {
        self.members.first().map_or(0, |m| m.len())
    }
}

/// The counting report of one pile.
#[derive(Clone, Debug, PartialEq)]
pub struct CountReport {
    /// Coordination and rattlers.
    pub coordination: Coordination,
    /// The Maxwell-Calladine count.
    pub rigidity: Rigidity,
    /// Rigid clusters.
    pub clusters: Clusters,
    /// $\zeta$ histogram, for piles with tangential springs.
    pub zeta: Option<ZetaHistogram>,
}

/// Count a pile: coordination, rattlers, rank, clusters and $\zeta$.
pub fn count(pile: &Pile, params: &CountParams) -> Result<CountReport, CountError> {
    let dofs = params.tangential.dofs(pile.law.friction);
    let net = ContactNetwork::from_pile(pile, dofs.rattler_rule())?;
    count_network(pile, net, params)
}

/// [`count`] without the validation of the pile
/// ([`ContactNetwork::from_pile_unchecked`]): for geometries the readers
/// refuse on purpose; the caller answers for the pile.
pub fn count_unchecked(pile: &Pile, params: &CountParams) -> Result<CountReport, CountError> {
    let dofs = params.tangential.dofs(pile.law.friction);
    let net = ContactNetwork::from_pile_unchecked(pile, dofs.rattler_rule())?;
    count_network(pile, net, params)
}

/// The counting report of `pile` on its network `net`.
fn count_network(
    pile: &Pile,
    mut net: ContactNetwork,
    params: &CountParams,
) -> Result<CountReport, CountError> {
    let dofs = params.tangential.dofs(pile.law.friction);
    if !params.remove_rattlers {
        net.rattler.iter_mut().for_each(|r| *r = false);
    }
    if net.rattler.iter().all(|&r| r) {
        return Err(CountError::NoDegreesOfFreedom {
            n: net.n_mobile,
            floor_contacts: net.counts().1,
        });
    }
    let coordination = coordination(pile, &net);
    let (rigidity, clusters) = rigidity(pile, &net, dofs, params.numeric, params.clusters)?;
    let zeta = (pile.law.k_t > 0.0 && pile.law.friction == Friction::Frictional)
        .then(|| zeta_histogram(net.contacts.iter(), &pile.law));
    Ok(CountReport {
        coordination,
        rigidity,
        clusters,
        zeta,
    })
}

/// The rank (numeric and pebble) and the clusters of a network.
fn rigidity(
    pile: &Pile,
    net: &ContactNetwork,
    dofs: Dofs,
    numeric: NumericPolicy,
    with_clusters: bool,
) -> Result<(Rigidity, Clusters), CountError> {
    let n = net.n_mobile;
    let mut column_of = vec![None; n];
    let mut n_free = 0;
    for (col, &rattler) in column_of.iter_mut().zip(&net.rattler) {
        if !rattler {
            *col = Some(n_free * dofs.per_disk());
            n_free += 1;
        }
    }
    // Bottom-up order keeps the pebble searches short (see `pebble`).
    let key = |c: &NetContact| {
        let yi = pile.mobile[c.i as usize].y;
        let top = match c.j {
            Body::Mobile(j) => yi.max(pile.mobile[j as usize].y),
            Body::Floor(_) => yi,
        };
        // NOTE: by the exact height of the upper disk, so that every disk
        // meets the contacts below it before any above it and joins the
        // grounded region by the game's Henneberg shortcut, with no search
        (top, wrap_x(pile.mobile[c.i as usize].x, pile.width))
    };
    let mut active: Vec<&NetContact> = net.active_contacts().collect();
    active.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    let n_dof = n_free * dofs.per_disk();
    let n_con = active.len() * dofs.per_contact();

    let (pebble_rank, clusters) =
        pebble_rank_and_clusters(n, net.n_floor, &column_of, &active, dofs, with_clusters);

    let do_numeric = match numeric {
        NumericPolicy::Always => true,
        NumericPolicy::Never => false,
        NumericPolicy::UpTo(m) => n_dof <= m,
    };
    if do_numeric {
        let bytes = 3.0 * 8.0 * n_dof as f64 * n_con.max(n_dof) as f64;
        if bytes > MAX_DENSE_BYTES as f64 {
            return Err(CountError::TooLargeForSvd {
                rows: n_con,
                cols: n_dof,
                gib: bytes / (1u64 << 30) as f64,
            });
        }
    }
    let numeric = if do_numeric {
        let radius: Vec<Real> = pile.mobile.iter().map(|d| d.radius).collect();
        Some(numeric_rank(&compatibility_matrix(
            &active, &column_of, &radius, dofs,
        ))?)
    } else {
        None
    };
    let (rank, method) = match numeric {
        Some(nr) => (nr.rank, RankMethod::Numeric),
        None => (pebble_rank, RankMethod::Pebble),
    };
    let rigidity = Rigidity {
        dofs,
        n_dof,
        n_con,
        rank,
        floppy_modes: n_dof - rank,
        self_stress_states: n_con - rank,
        method,
        numeric,
        pebble_rank,
        collinear: match dofs {
            Dofs::Frictionless => collinear_disks(n, &active),
            Dofs::Frictional => (0, None),
        },
    };
    Ok((rigidity, clusters))
}

/// Mobile disks with exactly two of the `active` contacts, on one line
/// through the centre ($|n_1 \times n_2| \le 10^{-9}$): their number and
/// the first (lowest index).
fn collinear_disks(n_mobile: usize, active: &[&NetContact]) -> (usize, Option<u32>) {
    let mut seen: Vec<(u8, crate::math::Vec2, crate::math::Vec2)> =
        vec![(0, Default::default(), Default::default()); n_mobile];
    let mut add = |i: u32, n: crate::math::Vec2| {
        let e = &mut seen[i as usize];
        match e.0 {
            0 => e.1 = n,
            1 => e.2 = n,
            _ => {}
        }
        e.0 = e.0.saturating_add(1);
    };
    for c in active {
        add(c.i, c.geom.n);
        if let Body::Mobile(j) = c.j {
            add(j, -c.geom.n);
        }
    }
    let hits: Vec<u32> = (0..n_mobile as u32)
        .filter(|&i| {
            let (k, a, b) = seen[i as usize];
            k == 2 && (a.x * b.y - a.y * b.x).abs() <= 1e-9
        })
        .collect();
    (hits.len(), hits.first().copied())
}

/// Pebble-game rank with the floor pinned, and the rigid clusters.
///
/// Vertices: the non-rattler mobile disks (by index), then the floor: for
/// frictionless disks each touched floor disk is a joint and $2G - 3$ bars
/// make them one rigid body; for frictional disks the floor is one body.
pub fn pebble_rank_and_clusters(
    n_mobile: usize,
    n_floor: usize,
    column_of: &[Option<usize>],
    active: &[&NetContact],
    dofs: Dofs,
    with_clusters: bool,
) -> (usize, Clusters) {
    let floor_vertex = |f: u32| -> u32 {
        match dofs {
            Dofs::Frictionless => (n_mobile + f as usize) as u32,
            Dofs::Frictional => n_mobile as u32,
        }
    };
    let n_vertices = match dofs {
        Dofs::Frictionless => n_mobile + n_floor,
        Dofs::Frictional => n_mobile + 1,
    };
    let (k, copies) = match dofs {
        Dofs::Frictionless => (2u8, 1),
        Dofs::Frictional => (3u8, 2),
    };
    let mut game = PebbleGame::new(n_vertices, k, 3);
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(active.len() * copies + 2 * n_floor);
    // The floor body.
    let mut touched: Vec<u32> = active
        .iter()
        .filter_map(|c| match c.j {
            Body::Floor(f) => Some(floor_vertex(f)),
            Body::Mobile(_) => None,
        })
        .collect();
    touched.sort_unstable();
    touched.dedup();
    let mut floor_bars = 0;
    if dofs == Dofs::Frictionless {
        for (p, &g) in touched.iter().enumerate() {
            for back in [1, 2] {
                if p >= back {
                    let h = touched[p - back];
                    let ok = game.insert(g, h);
                    debug_assert!(ok, "floor bars are independent (Henneberg steps)");
                    floor_bars += ok as usize;
                    edges.push((g, h));
                }
            }
        }
    }
    if touched.len() >= 2 || dofs == Dofs::Frictional {
        game.mark_rigid(&touched);
    }
    for c in active {
        let a = c.i;
        let b = match c.j {
            Body::Mobile(j) => j,
            Body::Floor(f) => floor_vertex(f),
        };
        for _ in 0..copies {
            game.insert(a, b);
            edges.push((a, b));
        }
    }
    let rank = game.accepted() - floor_bars;
    if !with_clusters {
        let none = Clusters {
            members: Vec::new(),
            grounded: Vec::new(),
            wraps: Vec::new(),
            cluster_of: vec![None; n_mobile],
        };
        return (rank, none);
    }
    let raw = game.rigid_clusters(&edges);
    let is_floor = |v: u32| v as usize >= n_mobile;
    let mut clusters: Vec<(Vec<u32>, bool)> = raw
        .into_iter()
        .map(|m| {
            // rigid with the floor body: two floor joints (frictionless;
            // one is only a hinge) or the floor body itself (frictional)
            let floor_members = m.iter().filter(|&&v| is_floor(v)).count();
            let grounded = match dofs {
                Dofs::Frictionless => floor_members >= 2,
                Dofs::Frictional => floor_members >= 1,
            };
            let mut disks: Vec<u32> = m.into_iter().filter(|&v| !is_floor(v)).collect();
            disks.sort_unstable();
            (disks, grounded)
        })
        .filter(|(d, _)| !d.is_empty())
        .collect();
    if dofs == Dofs::Frictional {
        // bodies rigid with nothing are clusters of one
        let mut seen = vec![false; n_mobile];
        for (m, _) in &clusters {
            for &v in m {
                seen[v as usize] = true;
            }
        }
        for (i, (col, &s)) in column_of.iter().zip(&seen).enumerate() {
            if col.is_some() && !s {
                clusters.push((vec![i as u32], false));
            }
        }
    }
    clusters.sort_by(|a, b| b.0.len().cmp(&a.0.len()).then(a.0.cmp(&b.0)));
    let mut cluster_of = vec![None; n_mobile];
    for (id, (m, _)) in clusters.iter().enumerate() {
        for &v in m {
            // largest first, so the first cluster seen is the largest
            cluster_of[v as usize].get_or_insert(id as u32);
        }
    }
    let (members, grounded): (Vec<Vec<u32>>, Vec<bool>) = clusters.into_iter().unzip();
    let wraps = members
        .iter()
        .zip(&grounded)
        .map(|(m, &g)| !g && m.len() > 1 && wraps_around(m, n_mobile, active))
        .collect();
    (
        rank,
        Clusters {
            members,
            grounded,
            wraps,
            cluster_of,
        },
    )
}

/// Whether the contacts among `members` close a loop around the periodic
/// strip: give each disk a winding number w (its copy at $x + wL$) along a
/// spanning tree, $w_j = w_i + \mathrm{image}$ for a contact (i, j); a
/// contact that disagrees closes a loop of nonzero net winding.
fn wraps_around(members: &[u32], n_mobile: usize, active: &[&NetContact]) -> bool {
    let mut inside = vec![false; n_mobile];
    for &v in members {
        inside[v as usize] = true;
    }
    let mut adj: HashMap<u32, Vec<(u32, i32)>> = HashMap::new();
    for c in active {
        if let Body::Mobile(j) = c.j
            && inside[c.i as usize]
            && inside[j as usize]
        {
            adj.entry(c.i).or_default().push((j, c.geom.image));
            adj.entry(j).or_default().push((c.i, -c.geom.image));
        }
    }
    let mut winding: HashMap<u32, i32> = HashMap::new();
    for &root in members {
        if winding.contains_key(&root) {
            continue;
        }
        winding.insert(root, 0);
        let mut stack = vec![root];
        while let Some(i) = stack.pop() {
            let wi = winding[&i];
            for &(j, image) in adj.get(&i).map_or(&[][..], |v| &v[..]) {
                match winding.get(&j) {
                    Some(&wj) if wj != wi + image => return true,
                    Some(_) => {}
                    None => {
                        winding.insert(j, wi + image);
                        stack.push(j);
                    }
                }
            }
        }
    }
    false
}
