//! One-input Gaussian RBF network with σ-modified adaptive weights (§9.3–9.4):
//! output ÂᵀS(x), S_j(x) = exp(−(x − c_j)²/(2σ²)), Â̇ = k₁ S(x) e − k₂ Â.
//!
//! Written by hand because no crate offers what the control loop needs: with uniformly spaced
//! centres only the Gaussians within a few widths of x matter, so a step touches ~18 of the 301
//! nodes, and the leakage −k₂Â (which acts on *all* weights) is carried by one running scale
//! factor instead of a pass over every weight. Both tricks are exact to rounding; the tests
//! compare against the dense computation.

use crate::config::{require_finite, require_positive, ConfigError};
use core::marker::PhantomData;
use echelon_lanes::Real;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Gaussians below this value are treated as zero (they change the output by < 1e-17·|Â|).
pub const ACTIVATION_FLOOR: f64 = 1e-17;

/// Layout of the network: number of nodes, centre range and width (§9.3, A10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RbfLayout {
    /// Number of nodes n. Default 301.
    pub nodes: usize,
    /// First centre c₁. Default −15.
    pub center_min: f64,
    /// Last centre c_n. Default 15.
    pub center_max: f64,
    /// Gaussian width σ. Default 0.1.
    pub width: f64,
}

impl Default for RbfLayout {
    fn default() -> Self {
        Self {
            nodes: 301,
            center_min: -15.0,
            center_max: 15.0,
            width: 0.1,
        }
    }
}

impl RbfLayout {
    /// Checks 1 ≤ n ≤ 10⁶, an ordered range of finite length (equal ends allowed for n = 1) and
    /// σ > 0 with 1/(2σ²) finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.nodes == 0 || self.nodes > 1_000_000 {
            return Err(ConfigError::new(
                "nodes",
                format!("must be between 1 and 1000000 (got {})", self.nodes),
            ));
        }
        require_finite("center_min", self.center_min)?;
        require_finite("center_max", self.center_max)?;
        require_positive("width", self.width)?;
        if !(1.0 / (2.0 * self.width * self.width)).is_finite() {
            return Err(ConfigError::new(
                "width",
                format!(
                    "is too small: 1/(2σ²) overflows (got {}); σ must exceed about 1e-154",
                    self.width
                ),
            ));
        }
        if !(self.center_max - self.center_min).is_finite() {
            return Err(ConfigError::new(
                "center_max",
                format!(
                    "the range center_max − center_min must be a finite number (got {} − {})",
                    self.center_max, self.center_min
                ),
            ));
        }
        if self.nodes > 1 && self.center_max <= self.center_min {
            return Err(ConfigError::new(
                "center_max",
                format!(
                    "must exceed center_min = {} when nodes > 1 (got {})",
                    self.center_min, self.center_max
                ),
            ));
        }
        Ok(())
    }

    /// Spacing of the centres Δ (0 for a single node).
    pub fn spacing(&self) -> f64 {
        if self.nodes > 1 {
            (self.center_max - self.center_min) / (self.nodes - 1) as f64
        } else {
            0.0
        }
    }

    /// Centre c_j (0-based j).
    pub fn center(&self, j: usize) -> f64 {
        self.center_min + self.spacing() * j as f64
    }
}

/// Learning and leakage gains of the weight law Â̇ = k₁ S e − k₂ Â.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfGains {
    /// Learning gain k₁ (k_1,r or k_1,u).
    pub learn: f64,
    /// σ-leakage k₂ (k_2,r or k_2,u).
    pub leak: f64,
}

/// Rescale the stored weights once the running scale drops below this.
const RENORMALISE_BELOW: f64 = 1e-64;

/// The Gaussian basis S(x) on uniformly spaced centres, evaluated sparsely.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfBasis {
    layout: RbfLayout,
    spacing: f64,
    inv_two_var: f64,
    /// Distance beyond which a Gaussian is below ACTIVATION_FLOOR.
    reach: f64,
    /// Nodes on each side of the nearest centre that can be active.
    half_window: usize,
    /// exp(−m²Δ²/(2σ²)) for m = −half_window..=half_window.
    offsets: Vec<f64>,
}

/// The nodes that matter for one input: S_{lo+i}(x) = start · qⁱ · offsets\[i\].
#[derive(Debug, Clone, Copy)]
pub struct ActiveWindow<'a> {
    /// Index of the first node of the window.
    pub lo: usize,
    /// exp(−m²Δ²/(2σ²)) for the window's offsets m from the nearest centre.
    pub offsets: &'a [f64],
    /// S_nearest(x) · q^{−(nearest − lo)}.
    pub start: f64,
    /// q = exp((x − c_nearest)Δ/σ²).
    pub ratio: f64,
}

impl RbfBasis {
    /// Precomputes the geometry of a validated layout.
    pub fn new(layout: RbfLayout) -> Self {
        let spacing = layout.spacing();
        let inv_two_var = 1.0 / (2.0 * layout.width * layout.width);
        let reach = (ACTIVATION_FLOOR.ln() / -inv_two_var).sqrt();
        let half_window = if spacing > 0.0 {
            ((reach / spacing).ceil() as usize).min(layout.nodes)
        } else {
            0
        };
        let w = half_window as isize;
        let offsets = (-w..=w)
            .map(|m| {
                let d = m as f64 * spacing;
                (-d * d * inv_two_var).exp()
            })
            .collect();
        Self {
            layout,
            spacing,
            inv_two_var,
            reach,
            half_window,
            offsets,
        }
    }

    /// The layout of this basis.
    pub fn layout(&self) -> &RbfLayout {
        &self.layout
    }

    /// S_j(x) computed directly (the dense definition, §6.1).
    pub fn gaussian(&self, j: usize, x: f64) -> f64 {
        let d = x - self.layout.center(j);
        (-d * d * self.inv_two_var).exp()
    }

    /// The window of nodes within reach of x (all others are below ACTIVATION_FLOOR), or
    /// None when x is out of reach of every centre or NaN. Uses S_{k+m} = S_k · q^m ·
    /// exp(−m²Δ²/(2σ²)) with q = exp((x − c_k)Δ/σ²) around the nearest centre c_k: two `exp`
    /// calls per evaluation instead of one per node, and one multiplication per node for q^m.
    #[inline]
    pub fn window(&self, x: f64) -> Option<ActiveWindow<'_>> {
        let n = self.layout.nodes;
        let nearest = if self.spacing > 0.0 {
            ((x - self.layout.center_min) / self.spacing)
                .round()
                .clamp(0.0, (n - 1) as f64) as usize
        } else {
            0
        };
        let d = x - (self.layout.center_min + self.spacing * nearest as f64);
        if d.is_nan() || d.abs() > self.reach {
            return None;
        }
        let g0 = (-d * d * self.inv_two_var).exp();
        let ratio = (2.0 * d * self.spacing * self.inv_two_var).exp();
        let lo = nearest.saturating_sub(self.half_window);
        let hi = (nearest + self.half_window).min(n - 1);
        let left = nearest - lo;
        let first = self.half_window - left;
        Some(ActiveWindow {
            lo,
            offsets: &self.offsets[first..first + (hi - lo) + 1],
            start: g0 * (1.0 / ratio).powi(left as i32),
            ratio,
        })
    }

    /// For each lane of `x`: the nearest centre and how far the window reaches on each side of
    /// it, or None when x is out of reach of every centre or NaN (as [`RbfBasis::window`]).
    /// The two `exp` calls are made once for all lanes.
    #[inline(always)]
    fn centres<T: Real>(&self, x: T) -> [Option<Centre>; MAX_LANES] {
        let n = self.layout.nodes;
        let mut nearest = T::Array::default();
        if self.spacing > 0.0 {
            let position = ((x - T::splat(self.layout.center_min)) / T::splat(self.spacing))
                .clamp(T::splat(0.0), T::splat((n - 1) as f64));
            // Non-negative, so truncation of position + ½ rounds to nearest (NaN gives 0 and is
            // rejected below); no call to the C library's `round`.
            let rounded = (position + T::splat(0.5)).to_lanes();
            for (k, r) in nearest.as_mut().iter_mut().zip(rounded.as_ref()) {
                *k = (*r as usize) as f64;
            }
        }
        let d = x
            - (T::splat(self.layout.center_min) + T::splat(self.spacing) * T::from_lanes(nearest));
        let offsets = d.to_lanes();
        let within = |d: f64| !(d.is_nan() || d.abs() > self.reach);
        let mut out = [None; MAX_LANES];
        if !offsets.as_ref().iter().any(|&d| within(d)) {
            return out;
        }
        let inv = T::splat(self.inv_two_var);
        let g0 = (-d * d * inv).exp().to_lanes();
        let ratio = (T::splat(2.0) * d * T::splat(self.spacing) * inv)
            .exp()
            .to_lanes();
        for (lane, slot) in out.iter_mut().enumerate().take(offsets.as_ref().len()) {
            if within(offsets.as_ref()[lane]) {
                let k = nearest.as_ref()[lane] as usize;
                *slot = Some(Centre {
                    nearest: k,
                    g0: g0.as_ref()[lane],
                    ratio: ratio.as_ref()[lane],
                    below: k.min(self.half_window),
                    above: (n - 1 - k).min(self.half_window),
                });
            }
        }
        out
    }

    /// The window every lane of `x` shares, when all lanes have the same nearest centre, are
    /// within reach of it and have usable product chains ([`chains_finite`]); `None` otherwise
    /// (then [`RbfBasis::centres`] sorts the lanes out one by one). Decided with vector
    /// compares, so the usual case (neighbouring agents near zero error) builds no per-lane
    /// centres. Gives exactly the values `centres` and [`shared_centre`] would.
    #[inline(always)]
    fn shared_window<T: Real>(&self, x: T) -> Option<Centre<T>> {
        // A single node (Δ = 0), or a NaN spacing: the lane-by-lane route.
        if self.spacing.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return None;
        }
        let n = self.layout.nodes;
        let position = ((x - T::splat(self.layout.center_min)) / T::splat(self.spacing))
            .clamp(T::splat(0.0), T::splat((n - 1) as f64));
        // As in `centres`: truncating position + ½ (non-negative, or NaN) rounds to nearest.
        let rounded = position + T::splat(0.5);
        let k = rounded.to_lanes().as_ref()[0] as usize;
        let kf = k as f64;
        // Every lane truncates to k: k ≤ rounded < k + 1 (false for NaN).
        if !T::all(T::and(
            T::splat(kf).le(rounded),
            rounded.lt(T::splat(kf + 1.0)),
        )) {
            return None;
        }
        let d = x - (T::splat(self.layout.center_min) + T::splat(self.spacing) * T::splat(kf));
        if !T::all(d.abs().le(T::splat(self.reach))) {
            return None;
        }
        let inv = T::splat(self.inv_two_var);
        let ratio = (T::splat(2.0) * d * T::splat(self.spacing) * inv).exp();
        // `chains_finite` in every lane.
        let infinity = T::splat(f64::INFINITY);
        let usable = T::and(
            T::and(T::splat(0.0).lt(ratio), ratio.lt(infinity)),
            (T::splat(1.0) / ratio).lt(infinity),
        );
        if !T::all(usable) {
            return None;
        }
        Some(Centre {
            nearest: k,
            below: k.min(self.half_window),
            above: (n - 1 - k).min(self.half_window),
            g0: (-d * d * inv).exp(),
            ratio,
        })
    }

    /// Calls `visit(j, S_j(x))` for every node of the window of x, in index order.
    pub fn for_each_active(&self, x: f64, mut visit: impl FnMut(usize, f64)) {
        if let Some(w) = self.window(x) {
            let mut power = w.start;
            for (i, &c) in w.offsets.iter().enumerate() {
                visit(w.lo + i, power * c);
                power *= w.ratio;
            }
        }
    }
}

/// The most lanes a number type may have (four f64 in 256 bits; eight with AVX-512).
const MAX_LANES: usize = 8;

/// One node of the weight update: returns Â_j·S_j with the old weight and adds push·S_j.
#[inline(always)]
fn visit<W: Real>(weight: &mut [f64], s: W, push: W) -> W {
    let old = load::<W>(weight);
    store(old + push * s, weight);
    old * s
}

/// The first lanes of `from` as a `W` (as many as `W` has).
#[inline(always)]
fn load<W: Real>(from: &[f64]) -> W {
    let mut lanes = W::Array::default();
    let width = lanes.as_ref().len();
    lanes.as_mut().copy_from_slice(&from[..width]);
    W::from_lanes(lanes)
}

/// `value`'s lanes into the first lanes of `to`.
#[inline(always)]
fn store<W: Real>(value: W, to: &mut [f64]) {
    let lanes = value.to_lanes();
    to[..lanes.as_ref().len()].copy_from_slice(lanes.as_ref());
}

/// The window around a nearest centre c_k, the same k for all of `W`'s lanes: S_k(x) = g0 and
/// q = exp((x − c_k)Δ/σ²) per lane, and the number of window nodes below and above k.
#[derive(Debug, Clone, Copy)]
struct Centre<W = f64> {
    nearest: usize,
    below: usize,
    above: usize,
    g0: W,
    ratio: W,
}

/// Sums w_j·S_j over the window and adds push·S_j to each w_j, walking outwards from the
/// centre on both sides at once: S_{k±m} = g0·q^{±m}·exp(−m²Δ²/(2σ²)), two independent product
/// chains (no power with a negative exponent, half the dependency length). `centre` holds the
/// weights of node k, `up` those of nodes k + 1, k + 2, … and `down` those of k − 1, k − 2, …
/// (`c.above` and `c.below` of them), each as the first `W` lanes of a slice. `tail` holds
/// exp(−m²Δ²/(2σ²)) for m = 0..=half_window. Every lane gets the operations of the one-lane
/// walk in the same order, so a lane's result depends neither on `W` nor on its neighbours.
/// q must be positive and finite with a finite 1/q in every lane.
#[inline(always)]
fn update_window<'w, W: Real>(
    centre: &mut [f64],
    mut up: impl Iterator<Item = &'w mut [f64]>,
    mut down: impl Iterator<Item = &'w mut [f64]>,
    c: Centre<W>,
    tail: &[f64],
    push: W,
) -> W {
    let offsets = &tail[1..];
    let inv = W::splat(1.0) / c.ratio;
    let mut acc_up = visit(centre, c.g0 * W::splat(tail[0]), push);
    let mut acc_down = W::splat(0.0);
    let mut p_up = c.g0 * c.ratio;
    let mut p_down = c.g0 * inv;
    let both = c.above.min(c.below);
    // `offsets` first: once it ends, neither side gives up a node it still needs.
    for (&o, (wu, wd)) in offsets[..both].iter().zip(up.by_ref().zip(down.by_ref())) {
        acc_up = acc_up + visit(wu, p_up * W::splat(o), push);
        acc_down = acc_down + visit(wd, p_down * W::splat(o), push);
        p_up = p_up * c.ratio;
        p_down = p_down * inv;
    }
    for (wu, &o) in up.zip(&offsets[both..]) {
        acc_up = acc_up + visit(wu, p_up * W::splat(o), push);
        p_up = p_up * c.ratio;
    }
    for (wd, &o) in down.zip(&offsets[both..]) {
        acc_down = acc_down + visit(wd, p_down * W::splat(o), push);
        p_down = p_down * inv;
    }
    acc_up + acc_down
}

/// [`update_window`] for all `W`'s lanes of weights stored node by node with `W` lanes per
/// node, around a centre they share.
#[inline(always)]
fn update_shared<W: Real>(stored: &mut [f64], c: Centre<W>, tail: &[f64], push: W) -> W {
    let lanes = W::Array::default().as_ref().len();
    let half = tail.len() - 1;
    if c.below == half && c.above == half {
        let window = (c.nearest - half) * lanes..(c.nearest + half + 1) * lanes;
        if let Some(window) = stored.get_mut(window) {
            return update_interior(window, c, tail, push);
        }
    }
    let (lower, upper) = stored.split_at_mut(c.nearest * lanes);
    let (centre, upper) = upper.split_at_mut(lanes);
    let up = upper.chunks_exact_mut(lanes).take(c.above);
    let down = lower.rchunks_exact_mut(lanes).take(c.below);
    update_window(centre, up, down, c, tail, push)
}

/// [`update_window`] for a window that lies inside the grid (as many nodes on each side of the
/// centre as `tail` has offsets beyond m = 0, the usual case): `window` holds exactly its
/// nodes, `W` lanes per node. The same operations in the same order as `update_window`, in one
/// loop of fixed length (no adaptors deciding per node which side still has nodes).
#[inline(always)]
fn update_interior<W: Real>(window: &mut [f64], c: Centre<W>, tail: &[f64], push: W) -> W {
    let lanes = W::Array::default().as_ref().len();
    let half = tail.len() - 1;
    let (lower, upper) = window.split_at_mut(half * lanes);
    let (centre, upper) = upper.split_at_mut(lanes);
    let inv = W::splat(1.0) / c.ratio;
    let mut acc_up = visit(centre, c.g0 * W::splat(tail[0]), push);
    let mut acc_down = W::splat(0.0);
    let mut p_up = c.g0 * c.ratio;
    let mut p_down = c.g0 * inv;
    let up = upper.chunks_exact_mut(lanes);
    let down = lower.rchunks_exact_mut(lanes);
    for ((&o, wu), wd) in tail[1..].iter().zip(up).zip(down) {
        acc_up = acc_up + visit(wu, p_up * W::splat(o), push);
        acc_down = acc_down + visit(wd, p_down * W::splat(o), push);
        p_up = p_up * c.ratio;
        p_down = p_down * inv;
    }
    acc_up + acc_down
}

/// Whether q and 1/q are usable for the product chains. They over- or underflow only when
/// |x − c_k|·Δ/σ² > 709 with |x − c_k| ≤ Δ/2, i.e. when the neighbouring Gaussians are below
/// e^(−177), far under ACTIVATION_FLOOR: the centre node is then the whole window.
fn chains_finite(ratio: f64) -> bool {
    let inv = 1.0 / ratio;
    ratio > 0.0 && ratio.is_finite() && inv.is_finite()
}

/// One lane's window update ([`update_window`] for lane `lane` of weights stored `stride`
/// lanes per node), the centre node alone where q is unusable ([`chains_finite`]).
#[inline]
fn update_lane(
    stored: &mut [f64],
    (stride, lane): (usize, usize),
    c: Centre,
    tail: &[f64],
    push: f64,
) -> f64 {
    let (lower, upper) = stored.split_at_mut(c.nearest * stride);
    let (centre, upper) = upper.split_at_mut(stride);
    let centre = &mut centre[lane..];
    if !chains_finite(c.ratio) {
        return visit(centre, c.g0 * tail[0], push);
    }
    let node = core::slice::from_mut;
    let up = upper.iter_mut().skip(lane).step_by(stride).take(c.above);
    // Below the centre, nearest first: lane `lane` of node k − 1 is the (stride − lane)-th
    // value from the end of `lower`.
    let down = lower.iter_mut().rev().skip(stride - 1 - lane);
    let down = down.step_by(stride).take(c.below);
    update_window(centre, up.map(node), down.map(node), c, tail, push)
}

/// The adaptive network (one per lane for SIMD lanes: the networks of several agents side by
/// side), owning its weights: a [`DetachedRbfNetwork`] and the weights it steps. Weights are
/// stored as Â_j = scale · w_j so that the leakage, which shrinks every weight by (1 − h k₂)
/// each step, is one multiplication of `scale`; the scale depends only on the gains and the
/// step, so the lanes share it.
///
/// The basis is immutable and shared (`Arc`): a clone of a network, or networks built with
/// [`RbfNetwork::with_basis`], use one copy of it, so a swarm of controllers keeps a single hot
/// copy in cache and each network carries only its weights.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfNetwork<T = f64> {
    detached: DetachedRbfNetwork<T>,
    /// The stored weights w ([`DetachedRbfNetwork::weights_len`] of them).
    stored: Vec<f64>,
}

/// An adaptive network whose weights live in a slice its caller keeps: the basis, the running
/// scale and where each lane last looked, without the weights. Each method takes the weights,
/// [`DetachedRbfNetwork::weights_len`] of them, node by node: node j of lane l at
/// `j·lanes + l`. Neighbouring agents' windows mostly sit on the same nodes (near zero error),
/// where the lanes' weights share cache lines and one vector walk updates them all. The
/// engine's fast arithmetic keeps every group's weights in one arena this way; an
/// [`RbfNetwork`] keeps its own. Weights start at zero (§15.4).
#[derive(Debug, Clone, PartialEq)]
pub struct DetachedRbfNetwork<T = f64> {
    basis: Arc<RbfBasis>,
    scale: f64,
    /// First node of each lane's latest window (where its next step will most likely look).
    last_lo: [u32; MAX_LANES],
    lanes: PhantomData<T>,
}

impl RbfNetwork {
    /// A network with all weights zero (§15.4). The layout must have passed `validate`.
    pub fn new(layout: RbfLayout) -> Self {
        Self::with_basis(Arc::new(RbfBasis::new(layout)))
    }

    /// Weight Â_j (0-based).
    pub fn weight(&self, j: usize) -> f64 {
        self.detached.scale * self.stored[j]
    }

    /// Euclidean norm ‖Â‖ (touches every weight; for diagnostics, not the step loop).
    pub fn weight_norm(&self) -> f64 {
        self.weight_norms()
    }

    /// Number of nodes active at `x` (≈ 18 for the paper's layout).
    pub fn active_nodes(&self, x: f64) -> usize {
        let mut n = 0;
        self.basis().for_each_active(x, |_, _| n += 1);
        n
    }

    /// Network output ÂᵀS(x) with the current weights.
    pub fn output(&self, x: f64) -> f64 {
        let mut acc = 0.0;
        self.basis()
            .for_each_active(x, |j, s| acc += self.stored[j] * s);
        self.detached.scale * acc
    }
}

impl<T: Real> RbfNetwork<T> {
    /// Networks (one per lane) with all weights zero on a shared basis.
    pub fn with_basis(basis: Arc<RbfBasis>) -> Self {
        let detached = DetachedRbfNetwork::with_basis(basis);
        Self {
            stored: vec![0.0; detached.weights_len()],
            detached,
        }
    }

    /// The shared basis (to build more networks on it).
    pub fn shared_basis(&self) -> &Arc<RbfBasis> {
        &self.detached.basis
    }

    /// The basis S(x) of this network.
    pub fn basis(&self) -> &RbfBasis {
        &self.detached.basis
    }

    /// ‖Â‖ of each lane's network (touches every weight; for diagnostics).
    pub fn weight_norms(&self) -> T {
        self.detached.weight_norms(&self.stored)
    }

    /// A hint that [`RbfNetwork::step`] is about to run ([`DetachedRbfNetwork::prefetch`]).
    #[inline]
    pub fn prefetch(&self) {
        self.detached.prefetch(&self.stored);
    }

    /// Returns ÂᵀS(x) with the current weights, then advances the weights by one explicit-Euler
    /// step of Â̇ = k₁ S(x) e − k₂ Â (§9.4); the leakage reaches every weight. Each lane's
    /// network sees its own x and e.
    #[inline(always)]
    pub fn step(&mut self, gains: &RbfGains, x: T, error: T, h: f64) -> T {
        self.detached.step_as(&mut self.stored, gains, x, error, h)
    }
}

impl<T: Real> DetachedRbfNetwork<T> {
    /// Networks (one per lane) on a shared basis, their weights (all zero) kept by the caller.
    pub fn with_basis(basis: Arc<RbfBasis>) -> Self {
        let lanes = T::Array::default().as_ref().len();
        assert!(lanes <= MAX_LANES, "at most {MAX_LANES} lanes");
        Self {
            basis,
            scale: 1.0,
            last_lo: [0; MAX_LANES],
            lanes: PhantomData,
        }
    }

    /// How many weights the methods take: one per node and lane.
    pub fn weights_len(&self) -> usize {
        self.basis.layout.nodes * T::Array::default().as_ref().len()
    }

    /// ‖Â‖ of each lane's network, of these weights (touches every one; for diagnostics).
    pub fn weight_norms(&self, stored: &[f64]) -> T {
        let mut norms = T::Array::default();
        let lanes = norms.as_ref().len();
        for (lane, norm) in norms.as_mut().iter_mut().enumerate() {
            let weights = stored.iter().skip(lane).step_by(lanes);
            *norm = self.scale * weights.map(|w| w * w).sum::<f64>().sqrt();
        }
        T::from_lanes(norms)
    }

    /// A hint that a step on `stored` is about to run: asks the processor to bring the weights
    /// of every lane's latest window into cache. Changes nothing; a no-op off x86-64.
    #[inline]
    pub fn prefetch(&self, stored: &[f64]) {
        let lanes = T::Array::default().as_ref().len();
        let len = self.basis.offsets.len();
        let last = &self.last_lo[..lanes];
        let (lo, hi) = last
            .iter()
            .fold((u32::MAX, 0), |(lo, hi), &l| (lo.min(l), hi.max(l)));
        let window = |lo: usize, hi: usize| stored.get(lo * lanes..(hi + len) * lanes);
        let (lo, hi) = (lo as usize, hi as usize);
        if hi - lo <= len {
            // The lanes' windows overlap (the usual case): their union.
            if let Some(w) = window(lo, hi).or_else(|| stored.get(lo * lanes..)) {
                crate::hint::prefetch(w);
            }
        } else {
            for &l in last {
                let l = l as usize;
                if let Some(w) = window(l, l).or_else(|| stored.get(l * lanes..)) {
                    crate::hint::prefetch(w);
                }
            }
        }
    }

    /// [`RbfNetwork::step`] on the weights `stored` ([`DetachedRbfNetwork::weights_len`] of
    /// them), computed in lane type `W` of the same width (the weights are stored as f64,
    /// whatever the lane type: see [`crate::relane`]).
    #[inline(always)]
    pub fn step_as<W: Real<Array = T::Array>>(
        &mut self,
        stored: &mut [f64],
        gains: &RbfGains,
        x: W,
        error: W,
        h: f64,
    ) -> W {
        debug_assert_eq!(stored.len(), self.weights_len());
        let old_scale = self.scale;
        let new_scale = old_scale * (1.0 - h * gains.leak);
        let push = (W::splat(h * gains.learn) * error / W::splat(new_scale)).to_lanes();
        let basis = &*self.basis;
        let tail = &basis.offsets[basis.half_window..];
        let mut acc = W::Array::default();
        let lanes = acc.as_ref().len();
        let sum = if let Some(centre) = basis.shared_window(x) {
            // Every lane on the same nearest centre: one walk over all of them.
            // Node counts are at most 10⁶ (RbfLayout::validate).
            self.last_lo[..lanes].fill((centre.nearest - centre.below) as u32);
            update_shared(stored, centre, tail, W::from_lanes(push))
        } else {
            let centres = basis.centres(x);
            let centres = &centres[..lanes];
            for (lane, c) in centres.iter().enumerate() {
                if let Some(c) = c {
                    self.last_lo[lane] = (c.nearest - c.below) as u32;
                }
            }
            match shared_centre::<W>(centres) {
                Some(centre) => update_shared(stored, centre, tail, W::from_lanes(push)),
                None => {
                    for (lane, (sum, c)) in acc.as_mut().iter_mut().zip(centres).enumerate() {
                        if let Some(c) = *c {
                            let push = push.as_ref()[lane];
                            *sum = update_lane(stored, (lanes, lane), c, tail, push);
                        }
                    }
                    W::from_lanes(acc)
                }
            }
        };
        self.scale = new_scale;
        if self.scale < RENORMALISE_BELOW {
            for w in stored.iter_mut() {
                *w *= self.scale;
            }
            self.scale = 1.0;
        }
        W::splat(old_scale) * sum
    }
}

/// The lanes' centres as one, when every lane has a window around the same nearest centre
/// with usable product chains ([`chains_finite`]); `None` when any lane differs.
#[inline(always)]
fn shared_centre<T: Real>(centres: &[Option<Centre>]) -> Option<Centre<T>> {
    let first = centres.first().copied().flatten()?;
    let mut g0 = T::Array::default();
    let mut ratio = T::Array::default();
    for (lane, c) in centres.iter().enumerate() {
        let c = (*c).filter(|c| c.nearest == first.nearest && chains_finite(c.ratio))?;
        g0.as_mut()[lane] = c.g0;
        ratio.as_mut()[lane] = c.ratio;
    }
    Some(Centre {
        nearest: first.nearest,
        below: first.below,
        above: first.above,
        g0: T::from_lanes(g0),
        ratio: T::from_lanes(ratio),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook computation: every Gaussian, every weight, every step.
    struct DenseNetwork {
        centers: Vec<f64>,
        width: f64,
        weights: Vec<f64>,
    }

    impl DenseNetwork {
        fn new(layout: &RbfLayout) -> Self {
            Self {
                centers: (0..layout.nodes).map(|j| layout.center(j)).collect(),
                width: layout.width,
                weights: vec![0.0; layout.nodes],
            }
        }
        fn regressor(&self, x: f64) -> Vec<f64> {
            self.centers
                .iter()
                .map(|c| (-(x - c) * (x - c) / (2.0 * self.width * self.width)).exp())
                .collect()
        }
        fn step(&mut self, g: &RbfGains, x: f64, e: f64, h: f64) -> f64 {
            let s = self.regressor(x);
            let out: f64 = self.weights.iter().zip(&s).map(|(w, s)| w * s).sum();
            for (w, s) in self.weights.iter_mut().zip(&s) {
                *w += h * (g.learn * s * e - g.leak * *w);
            }
            out
        }
    }

    use crate::test_support::splitmix;

    #[test]
    fn sparse_equals_dense_over_a_long_random_sequence() {
        let layout = RbfLayout::default();
        let gains = RbfGains {
            learn: 8.0,
            leak: 0.01,
        };
        let mut sparse = RbfNetwork::new(layout);
        let mut dense = DenseNetwork::new(&layout);
        let mut seed = 7u64;
        let mut x: f64 = 0.0;
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            // A random walk that covers the range, plus occasional jumps outside it.
            x = (x + (splitmix(&mut seed) - 0.5) * 0.6).clamp(-16.5, 16.5);
            if k % 997 == 0 {
                x = (splitmix(&mut seed) - 0.5) * 40.0;
            }
            let e = (splitmix(&mut seed) - 0.5) * 4.0;
            let a = sparse.step(&gains, x, e, 0.01);
            let b = dense.step(&gains, x, e, 0.01);
            worst = worst.max((a - b).abs());
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "step {k}: {a} vs {b}"
            );
        }
        for j in 0..layout.nodes {
            let (a, b) = (sparse.weight(j), dense.weights[j]);
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "weight {j}: {a} vs {b}"
            );
        }
        assert!(worst > 0.0 || sparse.weight_norm() == 0.0);
        assert!(
            sparse.weight_norm() > 1.0,
            "the test must have exercised learning"
        );
    }

    /// Four networks side by side in lanes give each lane's network alone (its input in every
    /// lane), bit for bit: while the lanes' inputs share their nearest centre (one walk over
    /// all four), while they do not (one walk per lane), with lanes out of reach or NaN, and
    /// with q unusable in some lanes. (Alone means in lanes too: lanes compute their Gaussians
    /// with the fast `exp`, `f64` with libm's.)
    /// The vector check for a shared window and the lane-by-lane route (`centres`, then
    /// `shared_centre`) find a shared window for the same inputs, with the same values.
    #[test]
    fn shared_window_is_the_lane_by_lane_shared_centre() {
        use echelon_lanes::F64x4;
        let narrow = RbfLayout {
            nodes: 11,
            center_min: -5.0,
            center_max: 5.0,
            width: 0.001,
        };
        for layout in [RbfLayout::default(), narrow] {
            let basis = RbfBasis::new(layout);
            let spacing = layout.spacing();
            let mut seed = 5u64;
            let mut found = 0;
            for k in 0..20_000 {
                let centre = (splitmix(&mut seed) - 0.5) * 2.4 * layout.center_max;
                let x: [f64; 4] = core::array::from_fn(|_| match k % 5 {
                    // Around one centre; ties at half the spacing now and then.
                    0 | 1 => centre + (splitmix(&mut seed) - 0.5) * 0.3 * spacing,
                    2 => layout.center_min + (centre / spacing).round() * spacing + 0.5 * spacing,
                    // At the grid's ends and beyond.
                    3 => layout.center_max + (splitmix(&mut seed) - 0.3) * 12.0 * spacing,
                    _ => match splitmix(&mut seed) {
                        u if u < 0.1 => f64::NAN,
                        u if u < 0.2 => f64::INFINITY,
                        _ => centre,
                    },
                });
                let x = F64x4::from(x);
                let fast = basis.shared_window(x);
                let centres = basis.centres(x);
                let slow = shared_centre::<F64x4>(&centres[..4]);
                match (fast, slow) {
                    (None, None) => {}
                    (Some(a), Some(b)) => {
                        found += 1;
                        assert_eq!((a.nearest, a.below, a.above), (b.nearest, b.below, b.above));
                        for (u, v) in [(a.g0, b.g0), (a.ratio, b.ratio)] {
                            let (u, v) = (u.to_array(), v.to_array());
                            assert_eq!(u.map(f64::to_bits), v.map(f64::to_bits), "step {k}");
                        }
                    }
                    (a, b) => panic!("step {k}: {a:?} against {b:?}"),
                }
            }
            // (The narrow layout's chains are mostly unusable: the count says nothing there.)
            if layout == RbfLayout::default() {
                assert!(found > 1000, "{found} shared windows");
            }
        }
    }

    /// The fixed-length walk of an interior window and the general walk give the same sum and
    /// the same weights, bit for bit.
    #[test]
    fn interior_walk_is_the_general_walk() {
        use echelon_lanes::F64x4;
        let basis = RbfBasis::new(RbfLayout::default());
        let tail = &basis.offsets[basis.half_window..];
        let half = basis.half_window;
        let mut seed = 9u64;
        for _ in 0..200 {
            let lanes = |seed: &mut u64, scale: f64| {
                F64x4::from(core::array::from_fn::<f64, 4, _>(|_| {
                    (splitmix(seed) - 0.5) * scale
                }))
            };
            let c = Centre {
                nearest: 100,
                below: half,
                above: half,
                g0: lanes(&mut seed, 1.0).abs(),
                ratio: lanes(&mut seed, 2.0).abs() + F64x4::splat(0.1),
            };
            let push = lanes(&mut seed, 3.0);
            let weights: Vec<f64> = (0..4 * 301).map(|_| splitmix(&mut seed) - 0.5).collect();
            let (mut a, mut b) = (weights.clone(), weights);
            let sum_a = update_shared(&mut a, c, tail, push);
            let (lower, upper) = b.split_at_mut(c.nearest * 4);
            let (centre, upper) = upper.split_at_mut(4);
            let up = upper.chunks_exact_mut(4).take(c.above);
            let down = lower.rchunks_exact_mut(4).take(c.below);
            let sum_b = update_window(centre, up, down, c, tail, push);
            let bits = |v: F64x4| v.to_array().map(f64::to_bits);
            assert_eq!(bits(sum_a), bits(sum_b));
            assert!(a.iter().zip(&b).all(|(u, v)| u.to_bits() == v.to_bits()));
            assert!(a.iter().zip(&b).filter(|(u, _)| u.to_bits() != 0).count() > 0);
        }
    }

    #[test]
    fn lanes_side_by_side_give_each_network_alone_bit_for_bit() {
        side_by_side::<echelon_lanes::F64x4>();
        side_by_side::<echelon_lanes::Lanes8>();
    }

    /// [`lanes_side_by_side_give_each_network_alone_bit_for_bit`] for one vector type.
    fn side_by_side<T: Real>() {
        let width = T::Array::default().as_ref().len();
        let vector = |values: &[f64]| {
            let mut lanes = T::Array::default();
            lanes.as_mut().copy_from_slice(values);
            T::from_lanes(lanes)
        };
        for layout in [
            RbfLayout::default(),
            // σ = 0.001 with Δ = 1: q over- or underflows for most inputs.
            RbfLayout {
                nodes: 11,
                center_min: -5.0,
                center_max: 5.0,
                width: 0.001,
            },
        ] {
            let gains = RbfGains {
                learn: 8.0,
                leak: 0.01,
            };
            let spacing = layout.spacing();
            let nearest = |x: f64| ((x - layout.center_min) / spacing).round();
            let mut lanes = RbfNetwork::<T>::with_basis(Arc::new(RbfBasis::new(layout)));
            let mut alone: Vec<RbfNetwork<T>> = (0..width)
                .map(|_| RbfNetwork::with_basis(Arc::clone(lanes.shared_basis())))
                .collect();
            let mut seed = 11u64;
            let (mut shared, mut apart) = (0, 0);
            for k in 0..6000 {
                let centre = (splitmix(&mut seed) - 0.5) * 2.0 * layout.center_max;
                let x: Vec<f64> = (0..width)
                    .map(|l| match (k / 500) % 4 {
                        // Close together: mostly one nearest centre.
                        0 | 2 => centre + (splitmix(&mut seed) - 0.5) * 0.2 * spacing,
                        // Far apart, sometimes out of reach or NaN.
                        1 => match splitmix(&mut seed) {
                            u if u < 0.05 => f64::NAN,
                            u if u < 0.1 => 3.0 * layout.center_max,
                            u => (u - 0.5) * 2.2 * layout.center_max,
                        },
                        _ => centre + (l as f64 - 1.5) * spacing,
                    })
                    .collect();
                if x.iter().all(|&v| nearest(v) == nearest(x[0])) {
                    shared += 1;
                } else {
                    apart += 1;
                }
                let e: Vec<f64> = (0..width)
                    .map(|_| (splitmix(&mut seed) - 0.5) * 4.0)
                    .collect();
                lanes.prefetch();
                let out = lanes.step(&gains, vector(&x), vector(&e), 0.01).to_lanes();
                for l in 0..width {
                    let (x, e) = (T::splat(x[l]), T::splat(e[l]));
                    let want = alone[l].step(&gains, x, e, 0.01).to_lanes().as_ref()[0];
                    assert_eq!(
                        out.as_ref()[l].to_bits(),
                        want.to_bits(),
                        "step {k} lane {l}"
                    );
                }
            }
            // Both walks exercised (with the narrow layout most inputs are out of reach, so the
            // count says nothing there).
            if layout == RbfLayout::default() {
                assert!(
                    shared > 1000 && apart > 1000,
                    "{shared} shared, {apart} apart"
                );
            }
            let norms = lanes.weight_norms().to_lanes();
            for (l, (one, norm)) in alone.iter().zip(norms.as_ref()).enumerate() {
                let want = one.weight_norms().to_lanes().as_ref()[0];
                assert_eq!(norm.to_bits(), want.to_bits(), "lane {l}");
            }
            assert!(
                norms.as_ref().iter().all(|&n| n > 0.0),
                "learning was exercised: {:?}",
                norms.as_ref()
            );
        }
    }

    #[test]
    fn narrow_gaussians_on_a_wide_grid_stay_finite_and_match_dense() {
        // σ = 0.001 with Δ = 1: q = exp((x − c)Δ/σ²) overflows for most inputs.
        let layout = RbfLayout {
            nodes: 11,
            center_min: -5.0,
            center_max: 5.0,
            width: 0.001,
        };
        let gains = RbfGains {
            learn: 2.0,
            leak: 0.1,
        };
        let mut sparse = RbfNetwork::new(layout);
        let mut dense = DenseNetwork::new(&layout);
        for k in 0..2000 {
            let x = -5.2 + k as f64 * 0.0052;
            let a = sparse.step(&gains, x, 1.0, 0.01);
            let b = dense.step(&gains, x, 1.0, 0.01);
            assert!(
                a.is_finite() && (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{x}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn recurrence_matches_direct_gaussians() {
        let basis = RbfBasis::new(RbfLayout::default());
        for k in -400..=400 {
            let x = k as f64 * 0.0391;
            let mut count = 0;
            basis.for_each_active(x, |j, s| {
                let direct = basis.gaussian(j, x);
                assert!(
                    (s - direct).abs() <= 1e-12 * direct,
                    "{x} node {j}: {s} vs {direct}"
                );
                count += 1;
            });
            // 8.85σ reach with spacing σ: 17 or 18 nodes inside the range.
            if x.abs() <= 14.0 {
                assert!((17..=19).contains(&count), "x={x}: {count} active");
            } else {
                assert!(count >= 1, "x={x}: nothing active");
            }
        }
    }

    #[test]
    fn leakage_reaches_inactive_weights_and_renormalisation_is_exact() {
        let layout = RbfLayout::default();
        let gains = RbfGains {
            learn: 5.0,
            leak: 0.5,
        };
        let mut net = RbfNetwork::new(layout);
        net.step(&gains, -10.0, 1.0, 0.1);
        let w0 = net.weight(50); // centre −10: active in the first step
        assert!(w0 > 0.0);
        // Keep learning far away: node 50 only leaks, by (1 − h k₂) per step.
        let steps = 3000; // scale falls to 0.95^3000 ≈ 1e-67: renormalisation happens
        for _ in 0..steps {
            net.step(&gains, 12.0, 0.2, 0.1);
        }
        let expected = w0 * (0.95f64).powi(steps);
        assert!(
            (net.weight(50) - expected).abs() <= 1e-12 * expected,
            "{} vs {expected}",
            net.weight(50)
        );
    }

    #[test]
    fn inputs_far_outside_or_nan_activate_nothing() {
        let net = RbfNetwork::new(RbfLayout::default());
        assert_eq!(net.active_nodes(100.0), 0);
        assert_eq!(net.active_nodes(f64::NAN), 0);
        assert!(net.active_nodes(15.5) > 0);
    }

    #[test]
    fn layout_validation() {
        assert!(RbfLayout::default().validate().is_ok());
        let bad = RbfLayout {
            width: 0.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "width");
        let bad = RbfLayout {
            center_max: -20.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "center_max");
        let bad = RbfLayout {
            nodes: 0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "nodes");
    }

    #[test]
    fn layouts_whose_arithmetic_overflows_are_refused() {
        // σ so small that 1/(2σ²) is infinite would make every activation NaN.
        let tiny = RbfLayout {
            width: 1e-160,
            ..Default::default()
        };
        assert_eq!(tiny.validate().unwrap_err().field, "width");
        let small = RbfLayout {
            width: 1e-150,
            ..Default::default()
        };
        assert!(small.validate().is_ok());
        let basis = RbfBasis::new(small);
        assert!(basis.offsets.iter().all(|o| o.is_finite()));
        // Finite ends whose difference overflows would give infinite spacing and NaN centres.
        let wide = RbfLayout {
            center_min: -1e308,
            center_max: 1e308,
            ..Default::default()
        };
        assert_eq!(wide.validate().unwrap_err().field, "center_max");
        let ok = RbfLayout {
            center_min: -1e307,
            center_max: 1e307,
            ..Default::default()
        };
        assert!(ok.validate().is_ok());
        assert!(ok.center(ok.nodes - 1).is_finite() && ok.center(0).is_finite());
    }
}
