//! Formation generators: N followers in a pattern (line, column, V, echelon, grid, circle,
//! random), wired by a graph (star, chain, tree, nearest), started near their slots.
//!
//! Slots are laid out in the *formation frame* (x forward along the leader's course at t = 0,
//! y to its left) and rotated into the inertial frame, so a V points the way the leader flies
//! at the start. As in the paper (§7.1), offsets are then constant inertial vectors: the
//! formation does not rotate when the leader turns.
//!
//! Follower k's slot s_k is relative to the leader; its offset from the vertex j it tracks is
//! Δ_kj = s_k − s_j (s_0 = 0), so at equilibrium p_k = p_0 + s_k whatever the graph.
//!
//! Randomness (the `random` pattern and the start spread) comes from SplitMix64 streams
//! derived from (seed, follower id, purpose): follower k's draws do not depend on how many
//! followers there are, and no global generator is involved.

use crate::fault::FaultParams;
use crate::graph::CommGraph;
use crate::plant::PointMassState;
pub use crate::random::SplitMix64;
use crate::random::{STREAM_SLOT, STREAM_START};
use crate::reference::{ReferenceState, Trajectory};
use echelon_control::config::require_non_negative;
use echelon_control::config::{named, ConfigError};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One follower: its initial state, its slot and whom it tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowerSpec {
    /// Initial state (x \[m\], y \[m\], psi \[rad\], u \[m/s\], r \[rad/s\]).
    pub initial: PointMassState,
    /// Offset Δ_ij = \[Δx, Δy\] \[m\] from the tracked vertex (§7.1).
    pub offset: [f64; 2],
    /// Vertex tracked: 0 is the leader, k ≥ 1 is follower k. Default 0 (the paper's star).
    #[serde(default)]
    pub neighbour: usize,
    /// This follower's own actuator fault; default: the scenario's `fault`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault: Option<FaultParams>,
}

/// Most followers a generated formation may have.
pub const MAX_GENERATED_FOLLOWERS: usize = 1_000_000;

/// Shape of a generated formation (slots in the formation frame; s = `spacing`, m = ⌈k/2⌉).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FormationPattern {
    /// Line abreast: followers alternate left and right of the leader, (0, ±m·s).
    Line,
    /// Single file behind the leader: (−k·s, 0).
    Column,
    /// A V opening backwards, followers alternating between the arms: (−m·s, ±m·s) (default).
    #[default]
    V,
    /// One arm of the V, trailing to the right: (−k·s, −k·s).
    Echelon,
    /// Rows behind the leader, w columns wide (w the smallest odd number with w² ≥ n + 1), the
    /// leader in the middle of the front row; each row filled from the centre outwards.
    Grid,
    /// A ring around the leader, radius chosen so that neighbours on it are s apart (at least s).
    Circle,
    /// The grid with every slot moved by a seeded uniform draw of up to ±0.4·s on each axis, so
    /// that any two slots stay at least 0.2·s apart.
    Random,
}

impl FormationPattern {
    /// Every pattern with its scenario name.
    pub const ALL: [(&'static str, FormationPattern); 7] = [
        ("line", FormationPattern::Line),
        ("column", FormationPattern::Column),
        ("v", FormationPattern::V),
        ("echelon", FormationPattern::Echelon),
        ("grid", FormationPattern::Grid),
        ("circle", FormationPattern::Circle),
        ("random", FormationPattern::Random),
    ];

    /// The pattern called `name` (as in scenario files), or an error listing the names.
    pub fn from_name(name: &str) -> Result<Self, ConfigError> {
        named(&Self::ALL, name, "formation.pattern", "pattern")
    }
}

/// Who tracks whom in a generated formation (each follower tracks one vertex, §5.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraphPattern {
    /// Every follower tracks the leader (the paper's graph, default).
    #[default]
    Star,
    /// Follower k tracks follower k − 1, follower 1 the leader: depth n.
    Chain,
    /// Follower k tracks vertex ⌊(k − 1)/branching⌋: depth ≈ log_branching(n).
    Tree,
    /// Each follower tracks the vertex with the nearest slot among the leader and the
    /// followers closer to the leader than itself ([`CommGraph::nearest`]).
    Nearest,
}

impl GraphPattern {
    /// Every graph with its scenario name.
    pub const ALL: [(&'static str, GraphPattern); 4] = [
        ("star", GraphPattern::Star),
        ("chain", GraphPattern::Chain),
        ("tree", GraphPattern::Tree),
        ("nearest", GraphPattern::Nearest),
    ];

    /// The graph called `name` (as in scenario files), or an error listing the names.
    pub fn from_name(name: &str) -> Result<Self, ConfigError> {
        named(&Self::ALL, name, "formation.graph", "graph")
    }

    /// The graph over followers whose slots (relative to the leader) are `slots`.
    pub fn build(&self, slots: &[[f64; 2]], branching: usize) -> CommGraph {
        let n = slots.len();
        match self {
            GraphPattern::Star => CommGraph::star(n),
            GraphPattern::Chain => CommGraph::chain(n),
            GraphPattern::Tree => CommGraph::tree(n, branching),
            GraphPattern::Nearest => CommGraph::nearest(slots),
        }
    }
}

/// A formation of `count` followers generated from a pattern and a graph
/// (`\[formation\] source = "generated"`). Every follower uses the scenario's `fault`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratedFormation {
    /// Shape. Default `v`.
    pub pattern: FormationPattern,
    /// Number of followers n, 1 ≤ n ≤ 1 000 000. Default 16.
    pub count: usize,
    /// Distance between neighbouring slots s \[m\], > 0. Default 20.
    pub spacing: f64,
    /// Communication graph. Default `star`.
    pub graph: GraphPattern,
    /// Children per vertex for `graph = "tree"`, ≥ 1. Default 2.
    pub branching: usize,
    /// Seed of the `random` pattern and of the start spread. Default 0.
    pub seed: u64,
    /// Each initial position is the slot moved by a uniform draw in ±`position_spread` on each
    /// formation axis \[m\], ≥ 0. Default 1.
    pub position_spread: f64,
    /// Initial heading: the leader's course at t = 0 plus a uniform draw in ±`heading_spread`
    /// \[rad\], 0 ≤ spread ≤ π. Default 0.05.
    pub heading_spread: f64,
    /// Initial speed: `initial_speed` plus a uniform draw in ±`speed_spread` \[m/s\], ≥ 0,
    /// floored at 0. Default 0.5.
    pub speed_spread: f64,
    /// Mean initial speed \[m/s\], ≥ 0; default (absent): the leader's speed at t = 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_speed: Option<f64>,
}

impl Default for GeneratedFormation {
    fn default() -> Self {
        Self {
            pattern: FormationPattern::V,
            count: 16,
            spacing: 20.0,
            graph: GraphPattern::Star,
            branching: 2,
            seed: 0,
            position_spread: 1.0,
            heading_spread: 0.05,
            speed_spread: 0.5,
            initial_speed: None,
        }
    }
}

impl GeneratedFormation {
    /// Checks count, spacing, branching and spreads (field names relative: wrap with
    /// `within("formation")`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.seed > i64::MAX as u64 {
            return Err(ConfigError::new(
                "seed",
                format!(
                    "must be at most {} (a TOML integer), so that the scenario can be saved (got {})",
                    i64::MAX,
                    self.seed
                ),
            ));
        }
        if self.count == 0 || self.count > MAX_GENERATED_FOLLOWERS {
            return Err(ConfigError::new(
                "count",
                format!(
                    "must be between 1 and {MAX_GENERATED_FOLLOWERS} (got {})",
                    self.count
                ),
            ));
        }
        echelon_control::config::require_positive("spacing", self.spacing)?;
        if self.branching == 0 {
            return Err(ConfigError::new(
                "branching",
                "must be at least 1 (1 makes the tree a chain)",
            ));
        }
        require_non_negative("position_spread", self.position_spread)?;
        require_non_negative("heading_spread", self.heading_spread)?;
        if self.heading_spread > PI {
            return Err(ConfigError::new(
                "heading_spread",
                format!("must not exceed π (got {})", self.heading_spread),
            ));
        }
        require_non_negative("speed_spread", self.speed_spread)?;
        if let Some(u) = self.initial_speed {
            require_non_negative("initial_speed", u)?;
        }
        // Slots and spreads must stay finite once multiplied out.
        let extent = self.spacing * (self.count as f64 + 1.0) + self.position_spread;
        if !extent.is_finite() || extent > 1e12 {
            return Err(ConfigError::new(
                "spacing",
                format!(
                    "the formation would extend over {extent:e} m; keep spacing·count ≤ 1e12 m"
                ),
            ));
        }
        Ok(())
    }

    /// Follower k's slot relative to the leader, in the formation frame \[forward, left\] \[m\],
    /// for k = 1..=count.
    pub fn formation_frame_slots(&self) -> Vec<[f64; 2]> {
        let n = self.count;
        let s = self.spacing;
        (1..=n)
            .map(|k| {
                let m = k.div_ceil(2) as f64;
                let side = if k % 2 == 1 { 1.0 } else { -1.0 };
                match self.pattern {
                    FormationPattern::Line => [0.0, side * m * s],
                    FormationPattern::Column => [-(k as f64) * s, 0.0],
                    FormationPattern::V => [-m * s, side * m * s],
                    FormationPattern::Echelon => [-(k as f64) * s, -(k as f64) * s],
                    FormationPattern::Grid => grid_cell(k, n, s),
                    FormationPattern::Circle => {
                        let radius = if n > 1 {
                            (s / (2.0 * (PI / n as f64).sin())).max(s)
                        } else {
                            s
                        };
                        // Starting behind the leader and going round counter-clockwise.
                        let theta = PI + 2.0 * PI * (k - 1) as f64 / n as f64;
                        [radius * theta.cos(), radius * theta.sin()]
                    }
                    FormationPattern::Random => {
                        let c = grid_cell(k, n, s);
                        let mut rng = SplitMix64::stream(self.seed, k as u64, STREAM_SLOT);
                        [
                            c[0] + 0.4 * s * rng.next_symmetric(),
                            c[1] + 0.4 * s * rng.next_symmetric(),
                        ]
                    }
                }
            })
            .collect()
    }

    /// The followers, placed around `leader0` (the leader's state at t = 0): slots rotated by
    /// its course, offsets from each follower's neighbour, initial states spread around the
    /// slots. Parameters that fail `validate` give no followers (so nothing huge is allocated
    /// for a bad `count`); validate first to learn why.
    pub fn followers(&self, leader0: &ReferenceState) -> Vec<FollowerSpec> {
        if self.validate().is_err() {
            return Vec::new();
        }
        let local = self.formation_frame_slots();
        let (sin_c, cos_c) = leader0.course.sin_cos();
        let rotate = |p: [f64; 2]| [cos_c * p[0] - sin_c * p[1], sin_c * p[0] + cos_c * p[1]];
        let slots: Vec<[f64; 2]> = local.iter().map(|&p| rotate(p)).collect();
        let graph = self.graph.build(&slots, self.branching);
        let speed = self.initial_speed.unwrap_or(leader0.speed);
        slots
            .iter()
            .zip(&local)
            .enumerate()
            .map(|(idx, (slot, local_slot))| {
                let id = idx + 1;
                let j = graph.neighbours()[idx];
                let anchor = if j == 0 { [0.0, 0.0] } else { slots[j - 1] };
                let mut rng = SplitMix64::stream(self.seed, id as u64, STREAM_START);
                let moved = rotate([
                    local_slot[0] + self.position_spread * rng.next_symmetric(),
                    local_slot[1] + self.position_spread * rng.next_symmetric(),
                ]);
                let psi = leader0.course + self.heading_spread * rng.next_symmetric();
                let u = (speed + self.speed_spread * rng.next_symmetric()).max(0.0);
                FollowerSpec {
                    initial: PointMassState {
                        x: leader0.x + moved[0],
                        y: leader0.y + moved[1],
                        psi,
                        u,
                        r: 0.0,
                    },
                    offset: [slot[0] - anchor[0], slot[1] - anchor[1]],
                    neighbour: j,
                    fault: None,
                }
            })
            .collect()
    }

    /// The followers around the start of `trajectory`.
    pub fn followers_for(&self, trajectory: &Trajectory) -> Vec<FollowerSpec> {
        self.followers(&trajectory.at(0.0))
    }
}

/// Cell k of the grid pattern (k = 1..=n; cell 0 is the leader's) \[forward, left\].
fn grid_cell(k: usize, n: usize, s: f64) -> [f64; 2] {
    let mut width = ((n + 1) as f64).sqrt().ceil() as usize;
    // Exact integer correction of the float square root, then make it odd.
    while width * width < n + 1 {
        width += 1;
    }
    while width > 1 && (width - 1) * (width - 1) > n {
        width -= 1;
    }
    if width.is_multiple_of(2) {
        width += 1;
    }
    let row = k / width;
    let c = k % width;
    // Columns from the centre outwards: 0, +1, −1, +2, −2, …
    let col = if c == 0 {
        0.0
    } else if c % 2 == 1 {
        c.div_ceil(2) as f64
    } else {
        -((c / 2) as f64)
    };
    [-(row as f64) * s, col * s]
}

/// Re-wires followers onto another graph, keeping every slot: each follower's slot relative
/// to the leader is recovered from its offsets along its path (s_k = Δ_kj + s_j), the new
/// graph is built over those slots, and the offsets are recomputed (Δ_kj = s_k − s_j).
/// Initial states and faults are kept. The neighbours must form a valid graph
/// ([`CommGraph::from_neighbours`]); errors name `formation.followers\[k\].neighbour`.
pub fn rewire(
    followers: &[FollowerSpec],
    graph: GraphPattern,
    branching: usize,
) -> Result<Vec<FollowerSpec>, ConfigError> {
    let neighbours: Vec<usize> = followers.iter().map(|f| f.neighbour).collect();
    let old = CommGraph::from_neighbours(&neighbours).map_err(|mut e| {
        if let Some(k) = e
            .field
            .strip_prefix("graph.neighbours[")
            .and_then(|r| r.strip_suffix(']'))
        {
            e.field = format!("formation.followers[{k}].neighbour");
        }
        e
    })?;
    let mut slots = vec![[0.0f64; 2]; followers.len() + 1];
    for v in old.evaluation_order() {
        let f = &followers[v - 1];
        let anchor = slots[f.neighbour];
        slots[v] = [anchor[0] + f.offset[0], anchor[1] + f.offset[1]];
    }
    let slots = &slots[1..];
    let new = graph.build(slots, branching);
    Ok(followers
        .iter()
        .zip(new.neighbours())
        .enumerate()
        .map(|(idx, (f, &j))| {
            let anchor = if j == 0 { [0.0, 0.0] } else { slots[j - 1] };
            FollowerSpec {
                offset: [slots[idx][0] - anchor[0], slots[idx][1] - anchor[1]],
                neighbour: j,
                ..f.clone()
            }
        })
        .collect())
}

/// Course, course rate and speed of the desired point of a follower i that tracks another
/// follower j (p_i,d = p_j + Δ_ij either way; followers tracking the leader get the
/// reference's motion in both cases). See docs/architecture.md, "Multi-hop formations".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesiredMotion {
    /// §7.1 as written: the tracked follower's own motion, course ψ_j, course rate r_j and
    /// speed u_j (its velocity direction and magnitude in the point-mass model). Default.
    /// Each hop feeds its heading transients to the next: chains deeper than about five
    /// followers are string-unstable with the paper's gains (docs/architecture.md).
    #[default]
    Neighbour,
    /// The motion of the tracked follower's own desired point, relayed along the graph: in a
    /// tree rooted at the reference that is the reference's course, course rate and speed for
    /// every follower, so heading transients do not travel down the graph (positions still do).
    Relayed,
}

/// How desired points move in multi-hop graphs (`\[tracking\]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingParams {
    /// `neighbour` (default, §7.1) or `relayed`.
    pub desired_motion: DesiredMotion,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leader0() -> ReferenceState {
        Trajectory::Paper.at(0.0)
    }

    fn generated(
        pattern: FormationPattern,
        graph: GraphPattern,
        count: usize,
    ) -> GeneratedFormation {
        GeneratedFormation {
            pattern,
            graph,
            count,
            ..GeneratedFormation::default()
        }
    }

    fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    #[test]
    fn splitmix_matches_the_reference_sequence() {
        // First outputs of SplitMix64 seeded with 0 (the published reference values).
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
        let mut u = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = u.next_symmetric();
            assert!((-1.0..1.0).contains(&x));
        }
        // Streams differ by id and by purpose.
        let a = SplitMix64::stream(3, 1, STREAM_START).next_u64();
        assert_ne!(a, SplitMix64::stream(3, 2, STREAM_START).next_u64());
        assert_ne!(a, SplitMix64::stream(3, 1, STREAM_SLOT).next_u64());
        assert_ne!(a, SplitMix64::stream(4, 1, STREAM_START).next_u64());
    }

    #[test]
    fn patterns_have_the_documented_geometry() {
        let s = 20.0;
        let slots = |p| generated(p, GraphPattern::Star, 9).formation_frame_slots();
        assert_eq!(
            slots(FormationPattern::Line)[..3],
            [[0.0, s], [0.0, -s], [0.0, 2.0 * s]]
        );
        assert_eq!(slots(FormationPattern::Column)[2], [-3.0 * s, 0.0]);
        assert_eq!(
            slots(FormationPattern::V)[..3],
            [[-s, s], [-s, -s], [-2.0 * s, 2.0 * s]]
        );
        assert_eq!(slots(FormationPattern::Echelon)[1], [-2.0 * s, -2.0 * s]);
        // 9 followers + leader: width 5 (smallest odd w with w² ≥ 10); row 0 holds 4 followers.
        let grid = slots(FormationPattern::Grid);
        assert_eq!(
            grid[..4],
            [[0.0, s], [0.0, -s], [0.0, 2.0 * s], [0.0, -2.0 * s]]
        );
        assert_eq!(grid[4], [-s, 0.0]);
        // Circle: every slot at the same radius, neighbours s apart.
        let circle = slots(FormationPattern::Circle);
        let r = distance(circle[0], [0.0, 0.0]);
        for (k, p) in circle.iter().enumerate() {
            assert!((distance(*p, [0.0, 0.0]) - r).abs() < 1e-9);
            let next = circle[(k + 1) % circle.len()];
            assert!((distance(*p, next) - s).abs() < 1e-9);
        }
        // Random: within ±0.4 s of the grid cell, hence ≥ 0.2 s apart, and seed-dependent.
        let random = slots(FormationPattern::Random);
        for (p, c) in random.iter().zip(&grid) {
            assert!((p[0] - c[0]).abs() <= 0.4 * s && (p[1] - c[1]).abs() <= 0.4 * s);
        }
        for (i, a) in random.iter().enumerate() {
            for b in &random[i + 1..] {
                assert!(distance(*a, *b) >= 0.2 * s - 1e-9);
            }
        }
        let mut other = generated(FormationPattern::Random, GraphPattern::Star, 9);
        other.seed = 1;
        assert_ne!(other.formation_frame_slots(), random);
    }

    #[test]
    fn every_slot_is_distinct_and_away_from_the_leader() {
        for (_, pattern) in FormationPattern::ALL {
            for n in [1, 2, 3, 10, 99] {
                let slots = generated(pattern, GraphPattern::Star, n).formation_frame_slots();
                assert_eq!(slots.len(), n);
                let mut all = slots.clone();
                all.push([0.0, 0.0]);
                for (i, a) in all.iter().enumerate() {
                    for b in &all[i + 1..] {
                        assert!(distance(*a, *b) > 1.0, "{pattern:?} n={n}: {a:?} {b:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn followers_sit_at_their_slots_whatever_the_graph() {
        // With no spread, every follower starts exactly on its slot, and following the offsets
        // along the graph from the leader reproduces that slot: the graph changes who tracks
        // whom, not where anyone flies.
        let leader = leader0();
        for (_, graph) in GraphPattern::ALL {
            let g = GeneratedFormation {
                position_spread: 0.0,
                heading_spread: 0.0,
                speed_spread: 0.0,
                graph,
                branching: 3,
                ..generated(FormationPattern::Grid, graph, 40)
            };
            let followers = g.followers(&leader);
            let neighbours: Vec<usize> = followers.iter().map(|f| f.neighbour).collect();
            let cg = CommGraph::from_neighbours(&neighbours).unwrap();
            let mut desired = vec![[leader.x, leader.y]; followers.len() + 1];
            for v in cg.evaluation_order() {
                let f = &followers[v - 1];
                let a = desired[f.neighbour];
                desired[v] = [a[0] + f.offset[0], a[1] + f.offset[1]];
                assert!(
                    distance(desired[v], [f.initial.x, f.initial.y]) < 1e-9,
                    "{graph:?}"
                );
                assert_eq!(f.initial.psi, leader.course);
                assert_eq!(f.initial.u, leader.speed);
            }
            match graph {
                GraphPattern::Star => assert_eq!(cg.max_depth(), 1),
                GraphPattern::Chain => assert_eq!(cg.max_depth(), 40),
                // 3-ary tree over 40 followers: 3 + 9 + 27 = 39 in three levels, one more.
                GraphPattern::Tree => assert_eq!(cg.max_depth(), 4),
                GraphPattern::Nearest => {
                    // Every follower tracks a vertex one spacing away (grid neighbours).
                    for (k, f) in followers.iter().enumerate() {
                        let len = f.offset[0].hypot(f.offset[1]);
                        assert!((len - g.spacing).abs() < 1e-9, "follower {}: {len}", k + 1);
                    }
                }
            }
        }
    }

    #[test]
    fn the_formation_points_along_the_leaders_course() {
        let leader = leader0();
        let g = GeneratedFormation {
            position_spread: 0.0,
            ..generated(FormationPattern::Column, GraphPattern::Star, 3)
        };
        let followers = g.followers(&leader);
        let (s, c) = leader.course.sin_cos();
        for (k, f) in followers.iter().enumerate() {
            // Column slots are straight behind the leader: −(k+1)·s along the course.
            let expected = [
                -c * g.spacing * (k + 1) as f64,
                -s * g.spacing * (k + 1) as f64,
            ];
            assert!(distance(f.offset, expected) < 1e-9, "{:?}", f.offset);
        }
    }

    #[test]
    fn start_spread_is_bounded_seeded_and_independent_of_count() {
        let leader = leader0();
        let g = generated(FormationPattern::V, GraphPattern::Chain, 50);
        let a = g.followers(&leader);
        assert_eq!(a, g.followers(&leader), "same parameters, same followers");
        let exact = GeneratedFormation {
            position_spread: 0.0,
            heading_spread: 0.0,
            speed_spread: 0.0,
            ..g.clone()
        }
        .followers(&leader);
        for (f, e) in a.iter().zip(&exact) {
            // ±1 m on each axis of a rotated frame: at most √2 m away.
            let d = distance([f.initial.x, f.initial.y], [e.initial.x, e.initial.y]);
            assert!(d <= g.position_spread * std::f64::consts::SQRT_2 + 1e-9);
            assert!((f.initial.psi - e.initial.psi).abs() <= g.heading_spread);
            assert!((f.initial.u - e.initial.u).abs() <= g.speed_spread);
        }
        assert!(a.iter().zip(&exact).any(|(f, e)| f.initial != e.initial));
        // Follower k's draw does not depend on how many followers there are.
        let fewer = GeneratedFormation {
            count: 10,
            ..g.clone()
        }
        .followers(&leader);
        for (f, e) in fewer.iter().zip(&a) {
            assert_eq!(f.initial.psi, e.initial.psi);
            assert_eq!(f.initial.u, e.initial.u);
        }
        let reseeded = GeneratedFormation { seed: 9, ..g }.followers(&leader);
        assert_ne!(reseeded, a);
    }

    #[test]
    fn rewire_keeps_slots_and_changes_the_graph() {
        let leader = leader0();
        let g = generated(FormationPattern::Grid, GraphPattern::Star, 12);
        let star = g.followers(&leader);
        let chain = rewire(&star, GraphPattern::Chain, 2).unwrap();
        let back = rewire(&chain, GraphPattern::Star, 2).unwrap();
        for ((s, c), b) in star.iter().zip(&chain).zip(&back) {
            assert_eq!(s.initial, c.initial);
            assert!(distance(s.offset, b.offset) < 1e-9);
        }
        assert_eq!(
            chain.iter().map(|f| f.neighbour).collect::<Vec<_>>(),
            (0..12).collect::<Vec<_>>()
        );
        // A cyclic input is reported with the scenario's field name.
        let mut bad = star.clone();
        bad[0].neighbour = 2;
        bad[1].neighbour = 1;
        let err = rewire(&bad, GraphPattern::Star, 2).unwrap_err();
        assert_eq!(err.field, "formation.followers[0].neighbour");
    }

    #[test]
    fn validation_names_the_field() {
        let ok = GeneratedFormation::default();
        assert!(ok.validate().is_ok());
        let cases = [
            (
                GeneratedFormation {
                    count: 0,
                    ..ok.clone()
                },
                "count",
            ),
            (
                GeneratedFormation {
                    count: MAX_GENERATED_FOLLOWERS + 1,
                    ..ok.clone()
                },
                "count",
            ),
            (
                GeneratedFormation {
                    spacing: 0.0,
                    ..ok.clone()
                },
                "spacing",
            ),
            (
                GeneratedFormation {
                    spacing: f64::NAN,
                    ..ok.clone()
                },
                "spacing",
            ),
            (
                GeneratedFormation {
                    spacing: 1e300,
                    ..ok.clone()
                },
                "spacing",
            ),
            (
                GeneratedFormation {
                    branching: 0,
                    ..ok.clone()
                },
                "branching",
            ),
            (
                GeneratedFormation {
                    position_spread: -1.0,
                    ..ok.clone()
                },
                "position_spread",
            ),
            (
                GeneratedFormation {
                    heading_spread: 4.0,
                    ..ok.clone()
                },
                "heading_spread",
            ),
            (
                GeneratedFormation {
                    speed_spread: f64::INFINITY,
                    ..ok.clone()
                },
                "speed_spread",
            ),
            (
                GeneratedFormation {
                    initial_speed: Some(-2.0),
                    ..ok.clone()
                },
                "initial_speed",
            ),
        ];
        for (g, field) in cases {
            assert_eq!(g.validate().unwrap_err().field, field, "{g:?}");
        }
        assert_eq!(
            FormationPattern::from_name("hexagon").unwrap_err().field,
            "formation.pattern"
        );
        assert_eq!(
            GraphPattern::from_name("mesh").unwrap_err().field,
            "formation.graph"
        );
        assert_eq!(
            FormationPattern::from_name("grid").unwrap(),
            FormationPattern::Grid
        );
    }
}
