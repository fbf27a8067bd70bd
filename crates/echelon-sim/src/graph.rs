//! Directed communication graph of the formation (spec §5), vertex 0 being the leader.
//!
//! Each follower i ∈ 1..=n receives from exactly one neighbour j (a_ij = 1), which it uses
//! as the reference point of its offset (p_i,d = p_j + Δ_ij, §7.1). The paper's graph is the
//! star of §5.2 (every follower tracks the leader). A validated graph is a directed spanning
//! tree rooted at vertex 0: every follower reaches the leader by following neighbours.

use echelon_control::config::ConfigError;

/// Validated directed spanning tree rooted at the leader (§5.1): follower i tracks `neighbour[i-1]`.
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

    /// Builds a graph where follower k+1 tracks `neighbours[k]` (§5.1), checking that there is at
    /// least one follower, every neighbour is a vertex 0..=n other than the follower itself, and
    /// every follower reaches the leader (no cycles).
    ///
    /// Errors name the field `graph.neighbours[k]` (or `graph.neighbours` if empty), so the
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
        for (k, &j) in neighbours.iter().enumerate() {
            if let Some(cycle) = cycle_from(neighbours, j) {
                let path = cycle
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(" → ");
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
    pub fn evaluation_order(&self) -> Vec<usize> {
        let n = self.n_followers;
        let mut placed = vec![false; n + 1];
        placed[0] = true;
        let mut order = Vec::with_capacity(n);
        while order.len() < n {
            // The graph is a tree rooted at 0, so some unplaced follower always has a placed neighbour.
            let next = (1..=n)
                .find(|&i| !placed[i] && placed[self.neighbour[i - 1]])
                .expect("validated graph is a tree rooted at the leader");
            placed[next] = true;
            order.push(next);
        }
        order
    }
}

/// Walks neighbours from vertex `start`; returns the cycle it falls into (first cycle vertex
/// reached, around, and back to it), or `None` if it reaches the leader. Indices must be in range.
fn cycle_from(neighbours: &[usize], start: usize) -> Option<Vec<usize>> {
    let mut seen: Vec<usize> = Vec::new();
    let mut v = start;
    while v != 0 {
        if let Some(pos) = seen.iter().position(|&w| w == v) {
            let mut cycle = seen[pos..].to_vec();
            cycle.push(v);
            return Some(cycle);
        }
        seen.push(v);
        v = neighbours[v - 1];
    }
    None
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
}
