//! Directed communication graph of the formation (spec §5), vertex 0 being the leader.
//!
//! Each follower i ∈ 1..=n receives from exactly one neighbour j (a_ij = 1), which it uses
//! as the reference point of its offset (p_i,d = p_j + Δ_ij, §7.1). The paper's graph is the
//! star of §5.2 (every follower tracks the leader). A validated graph is a directed spanning
//! tree rooted at vertex 0: every follower reaches the leader by following neighbours.

use echelon_control::config::ConfigError;

/// Validated directed spanning tree rooted at the leader (§5.1): follower i tracks `neighbour\[i-1\]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommGraph {
    n_followers: usize,
    neighbour: Vec<usize>,
}

impl CommGraph {
    /// The paper's star graph (§5.2): each of the `n` followers tracks the leader (vertex 0).
    pub fn star(n: usize) -> Self {
        Self {
            n_followers: n,
            neighbour: vec![0; n],
        }
    }

    /// Builds a graph where follower k+1 tracks `neighbours\[k\]` (§5.1), checking that there is at
    /// least one follower, every neighbour is a vertex 0..=n other than the follower itself, and
    /// every follower reaches the leader (no cycles).
    ///
    /// Errors name the field `graph.neighbours\[k\]` (or `graph.neighbours` if empty), so the
    /// caller should not wrap them with another `graph` prefix.
    pub fn from_neighbours(neighbours: &[usize]) -> Result<Self, ConfigError> {
        let n = neighbours.len();
        if n == 0 {
            return Err(ConfigError::new(
                "graph.neighbours",
                "at least one follower is required (the list is empty)",
            ));
        }
        let field = |k: usize| format!("graph.neighbours[{k}]");
        for (k, &j) in neighbours.iter().enumerate() {
            let i = k + 1;
            if j > n {
                return Err(ConfigError::new(
                    field(k),
                    format!(
                        "follower {i} tracks vertex {j}, but only vertices 0 (the leader) to {n} exist"
                    ),
                ));
            }
            if j == i {
                return Err(ConfigError::new(
                    field(k),
                    format!(
                        "follower {i} tracks itself; it must track the leader (0) or another follower"
                    ),
                ));
            }
        }
        // The lowest-index follower that never reaches the leader, found in O(n); then its
        // cycle is spelled out (once).
        if let Some(k) = first_unrooted(neighbours) {
            let j = neighbours[k];
            if let Some(cycle) = cycle_from(neighbours, j) {
                let names = |part: &[usize]| {
                    part.iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(" → ")
                };
                // A long cycle is shortened to its ends so the message stays readable.
                let path = if cycle.len() > 12 {
                    format!(
                        "{} → … → {}, {} followers",
                        names(&cycle[..4]),
                        names(&cycle[cycle.len() - 3..]),
                        cycle.len() - 1
                    )
                } else {
                    names(&cycle)
                };
                return Err(ConfigError::new(
                    field(k),
                    format!(
                        "follower {} tracks follower {j}, which never reaches the leader (cycle {path})",
                        k + 1
                    ),
                ));
            }
        }
        Ok(Self {
            n_followers: n,
            neighbour: neighbours.to_vec(),
        })
    }

    /// Number of followers n (vertices 1..=n).
    pub fn n_followers(&self) -> usize {
        self.n_followers
    }

    /// The neighbours list: entry k is the vertex follower k+1 tracks (§5.1).
    pub fn neighbours(&self) -> &[usize] {
        &self.neighbour
    }

    /// The vertex j that follower `i` receives from (a_ij = 1, §5.1).
    ///
    /// # Panics
    /// If `i` is not a follower index (1..=n); this is a programming error, not user input.
    pub fn neighbour_of(&self, i: usize) -> usize {
        assert!(
            (1..=self.n_followers).contains(&i),
            "follower index {i} out of range 1..={}",
            self.n_followers
        );
        self.neighbour[i - 1]
    }

    /// Adjacency matrix A (§5.1), (n+1)×(n+1): a_ij = 1 if i receives from j. Row 0 is zero.
    pub fn adjacency(&self) -> Vec<Vec<f64>> {
        let size = self.n_followers + 1;
        let mut a = vec![vec![0.0; size]; size];
        for (k, &j) in self.neighbour.iter().enumerate() {
            a[k + 1][j] = 1.0;
        }
        a
    }

    /// Laplacian L = D − A (§5.1, §5.2), (n+1)×(n+1), D = diag(Σ_j a_ij). Every row sums to 0.
    pub fn laplacian(&self) -> Vec<Vec<f64>> {
        let a = self.adjacency();
        a.iter()
            .enumerate()
            .map(|(i, row)| {
                let degree: f64 = row.iter().sum();
                // `0.0 - a` rather than `-a` so that absent edges are +0.0, not −0.0.
                row.iter()
                    .enumerate()
                    .map(|(j, &a_ij)| if i == j { degree - a_ij } else { 0.0 - a_ij })
                    .collect()
            })
            .collect()
    }

    /// Number of hops from vertex `i` to the leader (0 for the leader, 1 for the star).
    ///
    /// # Panics
    /// If `i > n`; this is a programming error, not user input.
    pub fn depth(&self, i: usize) -> usize {
        assert!(
            i <= self.n_followers,
            "vertex index {i} out of range 0..={}",
            self.n_followers
        );
        let mut v = i;
        let mut hops = 0;
        while v != 0 {
            v = self.neighbour[v - 1];
            hops += 1;
        }
        hops
    }

    /// Followers in an order where each comes after its neighbour: the lexicographically smallest
    /// such order, so it is 1, 2, …, n whenever that order is already valid (e.g. the star).
    /// O(n log n).
    pub fn evaluation_order(&self) -> Vec<usize> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let n = self.n_followers;
        let children = self.children();
        let mut ready: BinaryHeap<Reverse<usize>> =
            children[0].iter().map(|&c| Reverse(c)).collect();
        let mut order = Vec::with_capacity(n);
        // Kahn's algorithm with the smallest ready vertex first: the graph is a tree rooted at
        // 0, so every follower becomes ready exactly once.
        while let Some(Reverse(v)) = ready.pop() {
            order.push(v);
            ready.extend(children[v].iter().map(|&c| Reverse(c)));
        }
        order
    }

    /// The followers tracking each vertex: entry v lists, in increasing order, the followers
    /// whose neighbour is v (entry 0: those tracking the leader).
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut children = vec![Vec::new(); self.n_followers + 1];
        for (k, &j) in self.neighbour.iter().enumerate() {
            children[j].push(k + 1);
        }
        children
    }

    /// Largest number of hops from any follower to the leader (1 for the star, n for a chain).
    /// O(n).
    pub fn max_depth(&self) -> usize {
        self.depths().into_iter().max().unwrap_or(0)
    }

    /// Hops to the leader of every vertex 0..=n (entry 0 is 0). O(n).
    pub fn depths(&self) -> Vec<usize> {
        let mut depth = vec![0usize; self.n_followers + 1];
        for v in self.evaluation_order() {
            depth[v] = depth[self.neighbour[v - 1]] + 1;
        }
        depth
    }

    /// The chain 0 ← 1 ← 2 ← … ← n: follower i tracks follower i − 1 (follower 1 the leader).
    pub fn chain(n: usize) -> Self {
        Self {
            n_followers: n,
            neighbour: (0..n).collect(),
        }
    }

    /// The `branching`-ary tree in breadth-first order: follower i tracks vertex
    /// ⌊(i − 1)/branching⌋, so the leader has `branching` children, each of them `branching`
    /// more, and the depth is about log_branching(n). `branching` = 1 is the chain; 0 is
    /// treated as 1.
    pub fn tree(n: usize, branching: usize) -> Self {
        let b = branching.max(1);
        Self {
            n_followers: n,
            neighbour: (1..=n).map(|i| (i - 1) / b).collect(),
        }
    }

    /// Each follower tracks the vertex whose slot is nearest to its own among the leader and
    /// the followers closer to the leader than itself, so every edge points towards the
    /// leader and the result is a spanning tree.
    ///
    /// `slots\[k\]` is follower k+1's slot relative to the leader (which sits at the origin).
    /// Distances are compared at a resolution of 1 µm (ties: the smaller vertex id), so slots
    /// that are equally far up to rounding (a circle) are ordered by id. Expected O(n) for
    /// evenly spread slots (a uniform grid of buckets); non-finite slots are treated as far
    /// away and track the leader.
    pub fn nearest(slots: &[[f64; 2]]) -> Self {
        Self {
            n_followers: slots.len(),
            neighbour: nearest_neighbours(slots),
        }
    }
}

/// The lowest index k such that follower k+1 never reaches the leader, or None. O(n).
/// Indices must be in range.
fn first_unrooted(neighbours: &[usize]) -> Option<usize> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        Unknown,
        OnPath,
        Rooted,
        Unrooted,
    }
    let n = neighbours.len();
    let mut mark = vec![Mark::Unknown; n + 1];
    mark[0] = Mark::Rooted;
    let mut path = Vec::new();
    for start in 1..=n {
        let mut v = start;
        while mark[v] == Mark::Unknown {
            mark[v] = Mark::OnPath;
            path.push(v);
            v = neighbours[v - 1];
        }
        // The walk ended on a vertex already classified, or on itself (a cycle).
        let outcome = match mark[v] {
            Mark::Rooted => Mark::Rooted,
            _ => Mark::Unrooted,
        };
        for w in path.drain(..) {
            mark[w] = outcome;
        }
    }
    (1..=n).find(|&v| mark[v] == Mark::Unrooted).map(|v| v - 1)
}

/// Walks neighbours from vertex `start`; returns the cycle it falls into (first cycle vertex
/// reached, around, and back to it), or `None` if it reaches the leader. Indices must be in
/// range. O(n).
fn cycle_from(neighbours: &[usize], start: usize) -> Option<Vec<usize>> {
    let mut position: Vec<Option<usize>> = vec![None; neighbours.len() + 1];
    let mut seen: Vec<usize> = Vec::new();
    let mut v = start;
    while v != 0 {
        if let Some(pos) = position[v] {
            let mut cycle = seen[pos..].to_vec();
            cycle.push(v);
            return Some(cycle);
        }
        position[v] = Some(seen.len());
        seen.push(v);
        v = neighbours[v - 1];
    }
    None
}

/// Distance quantum of [`CommGraph::nearest`] \[m\].
const NEAREST_RESOLUTION: f64 = 1e-6;

/// A distance in whole micrometres (saturating; NaN counts as far away).
fn quantised(d: f64) -> u64 {
    let q = (d / NEAREST_RESOLUTION).round();
    if q.is_nan() || q >= u64::MAX as f64 {
        u64::MAX
    } else {
        q as u64
    }
}

/// The neighbours list of [`CommGraph::nearest`].
fn nearest_neighbours(slots: &[[f64; 2]]) -> Vec<usize> {
    use std::collections::HashMap;
    let n = slots.len();
    let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
    // Vertices in order of (distance to the leader, id): each may only track an earlier one.
    let key = |v: usize| -> (u64, usize) {
        if v == 0 {
            (0, 0)
        } else {
            let p = slots[v - 1];
            (quantised(p[0].hypot(p[1])), v)
        }
    };
    let mut order: Vec<usize> = (1..=n).collect();
    order.sort_by_key(|&v| key(v));
    // Bucket size: the typical spacing of evenly spread slots.
    let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
    for p in slots.iter().filter(|p| finite(p)) {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let cell = if extent > 0.0 {
        (extent / ((n as f64).sqrt() + 1.0)).max(NEAREST_RESOLUTION)
    } else {
        1.0
    };
    let bucket = |p: [f64; 2]| -> (i64, i64) {
        ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)
    };
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    grid.entry(bucket([0.0, 0.0])).or_default().push(0);
    let position = |v: usize| if v == 0 { [0.0, 0.0] } else { slots[v - 1] };
    let mut neighbour = vec![0usize; n];
    for &v in &order {
        let p = position(v);
        if !finite(&p) {
            continue; // tracks the leader; never a candidate (not bucketed)
        }
        let dist = |w: usize| {
            let q = position(w);
            quantised((p[0] - q[0]).hypot(p[1] - q[1]))
        };
        // The leader is always a candidate, which bounds the search.
        let mut best = (dist(0), 0usize);
        let (cx, cy) = bucket(p);
        let mut ring: i64 = 0;
        loop {
            // A vertex in ring m (Chebyshev distance m in buckets) is at least (m − 1)·cell away.
            let reach = quantised((ring - 1) as f64 * cell);
            if ring > 1 && reach > best.0 {
                break;
            }
            for dx in -ring..=ring {
                for dy in -ring..=ring {
                    if dx.abs() != ring && dy.abs() != ring {
                        continue; // inside the ring: already searched
                    }
                    if let Some(members) = grid.get(&(cx + dx, cy + dy)) {
                        for &w in members {
                            best = best.min((dist(w), w));
                        }
                    }
                }
            }
            ring += 1;
        }
        neighbour[v - 1] = best.1;
        grid.entry((cx, cy)).or_default().push(v);
    }
    neighbour
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star3_laplacian_matches_spec() {
        let g = CommGraph::star(3);
        let expected = vec![
            vec![0.0, 0.0, 0.0, 0.0],
            vec![-1.0, 1.0, 0.0, 0.0],
            vec![-1.0, 0.0, 1.0, 0.0],
            vec![-1.0, 0.0, 0.0, 1.0],
        ];
        assert_eq!(g.laplacian(), expected);
        assert_eq!(g, CommGraph::from_neighbours(&[0, 0, 0]).unwrap());
        assert_eq!(g.n_followers(), 3);
        for i in 1..=3 {
            assert_eq!(g.neighbour_of(i), 0);
            assert_eq!(g.depth(i), 1);
        }
        assert_eq!(g.evaluation_order(), vec![1, 2, 3]);
    }

    #[test]
    fn laplacian_rows_sum_to_zero_and_match_adjacency() {
        for nb in [&[0usize, 1, 2, 3][..], &[2, 0, 1], &[0, 3, 0, 3, 4], &[0]] {
            let g = CommGraph::from_neighbours(nb).unwrap();
            let a = g.adjacency();
            let l = g.laplacian();
            assert_eq!(l.len(), nb.len() + 1);
            assert!(l[0].iter().all(|&v| v == 0.0));
            for (i, row) in l.iter().enumerate() {
                assert_eq!(row.len(), nb.len() + 1);
                assert_eq!(row.iter().sum::<f64>(), 0.0, "row {i} of {nb:?}");
                let in_degree: f64 = a[i].iter().sum();
                for (j, &v) in row.iter().enumerate() {
                    let expected = if i == j { in_degree } else { -a[i][j] };
                    assert_eq!(v, expected);
                }
            }
            for i in 1..=nb.len() {
                assert_eq!(a[i][g.neighbour_of(i)], 1.0);
                assert_eq!(a[i].iter().sum::<f64>(), 1.0);
            }
        }
    }

    #[test]
    fn rejects_empty() {
        let err = CommGraph::from_neighbours(&[]).unwrap_err();
        assert_eq!(err.field, "graph.neighbours");
        assert!(err.reason.contains("at least one follower"));
    }

    #[test]
    fn rejects_self_loop() {
        let err = CommGraph::from_neighbours(&[0, 2, 0]).unwrap_err();
        assert_eq!(err.field, "graph.neighbours[1]");
        assert!(
            err.reason.contains("follower 2 tracks itself"),
            "{}",
            err.reason
        );
    }

    #[test]
    fn rejects_out_of_range() {
        let err = CommGraph::from_neighbours(&[0, 0, 4]).unwrap_err();
        assert_eq!(err.field, "graph.neighbours[2]");
        assert!(err.reason.contains("vertex 4"), "{}", err.reason);
    }

    #[test]
    fn rejects_cycles_and_names_them() {
        let err = CommGraph::from_neighbours(&[0, 3, 2]).unwrap_err();
        assert_eq!(err.field, "graph.neighbours[1]");
        assert_eq!(
            err.reason,
            "follower 2 tracks follower 3, which never reaches the leader (cycle 3 → 2 → 3)"
        );
        // Follower 1 is not on the cycle but feeds into it.
        let err = CommGraph::from_neighbours(&[2, 3, 2]).unwrap_err();
        assert_eq!(err.field, "graph.neighbours[0]");
        assert_eq!(
            err.reason,
            "follower 1 tracks follower 2, which never reaches the leader (cycle 2 → 3 → 2)"
        );
        // A pure follower cycle with nobody tracking the leader.
        let err = CommGraph::from_neighbours(&[2, 3, 1]).unwrap_err();
        assert!(err.reason.contains("cycle 2 → 3 → 1 → 2"), "{}", err.reason);
    }

    #[test]
    fn chain_depth() {
        let g = CommGraph::from_neighbours(&[0, 1, 2, 3]).unwrap();
        assert_eq!(g.depth(0), 0);
        for i in 1..=4 {
            assert_eq!(g.depth(i), i);
        }
        let g = CommGraph::from_neighbours(&[3, 0, 2]).unwrap();
        assert_eq!((g.depth(1), g.depth(2), g.depth(3)), (3, 1, 2));
    }

    #[test]
    fn evaluation_order_respects_neighbours() {
        let cases: [(&[usize], Vec<usize>); 4] = [
            (&[2, 0, 1], vec![2, 1, 3]),
            (&[0, 3, 0], vec![1, 3, 2]),
            (&[0, 0, 2, 0], vec![1, 2, 3, 4]),
            (&[3, 0, 2, 1, 4], vec![2, 3, 1, 4, 5]),
        ];
        for (nb, expected) in cases {
            let g = CommGraph::from_neighbours(nb).unwrap();
            let order = g.evaluation_order();
            assert_eq!(order, expected, "{nb:?}");
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (1..=nb.len()).collect::<Vec<_>>());
            for (pos, &i) in order.iter().enumerate() {
                let j = g.neighbour_of(i);
                if j != 0 {
                    let pj = order.iter().position(|&v| v == j).unwrap();
                    assert!(pj < pos, "{i} evaluated before its neighbour {j}");
                }
            }
        }
    }

    #[test]
    fn generators_build_the_documented_trees() {
        assert_eq!(CommGraph::chain(4).neighbours(), &[0, 1, 2, 3]);
        assert_eq!(CommGraph::tree(7, 2).neighbours(), &[0, 0, 1, 1, 2, 2, 3]);
        assert_eq!(CommGraph::tree(5, 1), CommGraph::chain(5));
        assert_eq!(CommGraph::tree(3, 0), CommGraph::chain(3));
        assert_eq!(CommGraph::tree(40, 3).max_depth(), 4);
        for g in [
            CommGraph::chain(9),
            CommGraph::tree(30, 2),
            CommGraph::star(5),
        ] {
            assert_eq!(CommGraph::from_neighbours(g.neighbours()).unwrap(), g);
        }
        assert_eq!(CommGraph::chain(6).depths(), vec![0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(
            CommGraph::star(3).children(),
            vec![vec![1, 2, 3], vec![], vec![], vec![]]
        );
    }

    /// Brute force: the nearest vertex among those with a smaller (µm distance to the leader,
    /// id) key, ties to the smaller id.
    fn nearest_brute(slots: &[[f64; 2]]) -> Vec<usize> {
        let pos = |v: usize| if v == 0 { [0.0, 0.0] } else { slots[v - 1] };
        let key = |v: usize| (quantised(pos(v)[0].hypot(pos(v)[1])), v);
        (1..=slots.len())
            .map(|v| {
                (0..=slots.len())
                    .filter(|&w| w == 0 || key(w) < key(v))
                    .map(|w| {
                        let (p, q) = (pos(v), pos(w));
                        (quantised((p[0] - q[0]).hypot(p[1] - q[1])), w)
                    })
                    .min()
                    .unwrap()
                    .1
            })
            .collect()
    }

    #[test]
    fn nearest_matches_brute_force_and_is_a_tree() {
        let mut state = 42u64;
        let mut uniform = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let random: Vec<[f64; 2]> = (0..300)
            .map(|_| [uniform() * 400.0 - 200.0, uniform() * 100.0 - 300.0])
            .collect();
        // A ring (all slots equally far from the leader) and a lattice with exact ties.
        let ring: Vec<[f64; 2]> = (0..60)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 60.0;
                [50.0 * a.cos(), 50.0 * a.sin()]
            })
            .collect();
        let lattice: Vec<[f64; 2]> = (1..50)
            .map(|k| [(k % 7) as f64 * 10.0 - 30.0, -((k / 7) as f64) * 10.0])
            .collect();
        for slots in [random, ring, lattice] {
            let g = CommGraph::nearest(&slots);
            assert_eq!(g.neighbours(), nearest_brute(&slots).as_slice());
            assert!(CommGraph::from_neighbours(g.neighbours()).is_ok());
        }
        // Non-finite slots track the leader and are never tracked.
        let g = CommGraph::nearest(&[[10.0, 0.0], [f64::NAN, 0.0], [20.0, 0.0]]);
        assert_eq!(g.neighbours(), &[0, 0, 1]);
    }
}
