//! Claim `attraction` (section 4.3, repaired): for every α of the tile, every orbit of f̄ that
//! starts in R enters 𝒦(α) within N returns, and 𝒦(α) is invariant and contracting (the
//! `contraction` claim, proved again on the same tile), so every orbit from R converges to e1.
//!
//! The paper argues that the kinetic energy decreases on R, but orbits in R leave β1 and fly
//! whole periods without impact (`proofs/attraction.md`), so the argument is replaced by a finite
//! box graph. R is covered in the three charts of 𝒜 (impact, flight, rising), whose faces are the
//! guards, so every box has one branch of f̄. Each leaf is
//! - `o`: disjoint from R (E > E_c on the box);
//! - `k`: inside 𝒦(α) for every α of the tile (rank 0);
//! - `a` with rank n ≥ 1: its image f̄(B) lies in R (by energy conservation in flight, by an
//!   interval bound of E∘f̄1 at impact) and meets only leaves that are `o`, `k`, or `a` of rank
//!   < n. Ranks are written beside the tree, so the absence of cycles is evident: an orbit from
//!   a rank-n box is in 𝒦 after at most n returns.
//!
//! The cover is refined where the graph has cycles (strongly connected components of unranked
//! boxes) until every box is ranked or the budget is spent; then the boxes left on cycles are the
//! counterexample boxes. For α > 1/3 the claim is false: the tile is refuted by a certified
//! subharmonic orbit (`periodic_orbit`) inside R.

use super::contraction::{self, KSet};
use super::periodic_orbit;
use super::{bounds, Claim, ClaimName, CoverProof, Limits, TileConstants, TileProof};
use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::{certainly_nonneg, iv, pt, I};
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::subdivision::{FailedLeaf, Tree, Violation, LEAF_OUTSIDE};
use rayon::prelude::*;
use serde_json::json;
use std::collections::HashMap;

/// Leaf code: the box lies in 𝒦(α) for every α of the tile.
pub const LEAF_IN_K: u8 = b'k';
/// Leaf code: every orbit from the box enters 𝒦 within its rank of returns.
pub const LEAF_ATTRACTED: u8 = b'a';

/// Ranks are written one base-62 digit per `a` leaf.
pub const RANK_DIGITS: &[u8; 62] =
    b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";

/// The attraction claim.
pub struct Attraction;

impl Claim for Attraction {
    fn name(&self) -> ClaimName {
        ClaimName::Attraction
    }

    fn statement(&self) -> String {
        "every orbit that starts in R enters K(alpha) within N returns, and K(alpha) is \
         invariant and contracting, for every alpha in the tile; with energy-loss and invariance \
         this makes e1 globally asymptotically stable on A (∀ b̄ ∈ R ∃ n ≤ N: f̄ⁿ(b̄) ∈ 𝒦)"
            .into()
    }

    fn settings(&self) -> serde_json::Value {
        json!({"norm": "max(|d beta|, c |d beta_dot|)"})
    }

    fn prove_tile(&self, tile: AlphaTile, limits: Limits) -> TileProof {
        if periodic_orbit::max_period(tile) >= 2 {
            if let Some(orbit) = periodic_orbit::certify_any(tile) {
                return refuted_by(orbit);
            }
        }
        let kset = KSet {
            weight: KSet::weight_for(tile),
            radius: KSet::radius_guess(tile, KSet::weight_for(tile)),
        };
        let mut proof = contraction::prove_with(tile, kset, limits);
        if !proof.certified() {
            return proof;
        }
        let graph = Graph::new(tile, kset, limits);
        let outcome = graph.solve();
        if let Some(p) = proof.parameters.as_mut() {
            p["returns"] = json!(outcome.returns);
        }
        proof.covers.extend(outcome.covers);
        proof
    }
}

/// A tile refuted by a certified periodic orbit in R.
fn refuted_by(orbit: periodic_orbit::PeriodicOrbit) -> TileProof {
    TileProof {
        covers: Vec::new(),
        parameters: Some(orbit.to_json()),
        tile_failures: vec![Violation {
            inequality: format!(
                "every orbit from R enters 𝒦 (refuted: a certified period-{} orbit e_{} lies in R)",
                orbit.period, orbit.period
            ),
            lhs: [f64::NAN; 2],
            rhs: [f64::NAN; 2],
        }],
        refuted: true,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Outside,
    InK,
    Transient,
}

#[derive(Clone, Debug)]
enum Node {
    Leaf {
        bx: Box2,
        kind: Kind,
        depth: u32,
        path: u64,
    },
    Split {
        bx: Box2,
        dim: u8,
        lower: u32,
        upper: u32,
    },
}

impl Node {
    fn bx(&self) -> &Box2 {
        match self {
            Node::Leaf { bx, .. } | Node::Split { bx, .. } => bx,
        }
    }
}

/// The cover of one chart, as an arena of nodes (index 0 is the root).
struct ChartCover {
    chart: Chart,
    nodes: Vec<Node>,
}

/// A leaf of some chart: (chart index, node index).
type LeafId = (usize, u32);

fn intersects(a: &Box2, b: &Box2) -> bool {
    (0..2).all(|d| a.lo[d] <= b.hi[d] && b.lo[d] <= a.hi[d])
}

impl ChartCover {
    /// Appends to `out` every leaf whose closed box meets `q`.
    fn overlapping(&self, q: &Box2, out: &mut Vec<u32>) {
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i as usize];
            if !intersects(node.bx(), q) {
                continue;
            }
            match node {
                Node::Leaf { .. } => out.push(i),
                Node::Split { lower, upper, .. } => {
                    stack.push(*upper);
                    stack.push(*lower);
                }
            }
        }
    }

    /// Pre-order tree code, the ranks of the `a` leaves, and the leaf count and depth.
    fn encode(&self, ranks: &HashMap<LeafId, u32>, index: usize) -> (Tree, String) {
        let mut code = String::new();
        let mut rank_code = String::new();
        let mut tree = Tree::default();
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            match &self.nodes[i as usize] {
                Node::Leaf { kind, depth, .. } => {
                    tree.leaves += 1;
                    tree.max_depth = tree.max_depth.max(*depth);
                    code.push(match kind {
                        Kind::Outside => LEAF_OUTSIDE,
                        Kind::InK => LEAF_IN_K,
                        Kind::Transient => LEAF_ATTRACTED,
                    } as char);
                    if *kind == Kind::Transient {
                        let r = ranks.get(&(index, i)).copied().unwrap_or(0) as usize;
                        rank_code.push(RANK_DIGITS[r.min(61)] as char);
                    }
                }
                Node::Split {
                    dim, lower, upper, ..
                } => {
                    code.push(if *dim == 0 { '0' } else { '1' });
                    stack.push(*upper);
                    stack.push(*lower);
                }
            }
        }
        tree.code = code;
        (tree, rank_code)
    }
}

/// The box graph of one tile.
struct Graph {
    k: TileConstants,
    kset: KSet,
    fixed: (I, I),
    limits: Limits,
    covers: Vec<ChartCover>,
    /// Box tests run so far (classifications and image computations).
    examined: u64,
}

/// What `Graph::solve` produced.
struct Outcome {
    covers: Vec<CoverProof>,
    returns: u32,
}

/// A tile that can still be split in α gives up when the number of unranked boxes has not
/// decreased over this many refinement rounds …
const STALL_ITERATIONS: usize = 4;
/// … and exceeds this.
const STALL_MIN_BOXES: usize = 512;

/// Below this many boxes to split, the α-width heuristic is not consulted.
const ALPHA_LIMITED_MIN_BOXES: usize = 64;

/// Initial resolution of the covers, in chart units.
const INITIAL_SIDE: f64 = 0.25;

impl Graph {
    fn new(tile: AlphaTile, kset: KSet, limits: Limits) -> Self {
        let alpha = tile.interval();
        let mut g = Graph {
            k: TileConstants::new(tile),
            kset,
            fixed: model::fixed_point(alpha),
            limits,
            covers: Vec::new(),
            examined: 0,
        };
        for chart in [Chart::Impact, Chart::Flight, Chart::Rising] {
            let root = chart.full_box();
            let kind = g.classify(chart, &root);
            g.covers.push(ChartCover {
                chart,
                nodes: vec![Node::Leaf {
                    bx: root,
                    kind,
                    depth: 0,
                    path: 0,
                }],
            });
        }
        g.initial_refinement();
        g
    }

    /// Energy in the chart's best form (flight chart: E = σ + (v − 2)²/2).
    fn energy(chart: Chart, b: &Box2) -> I {
        let [a, v] = b.sides();
        match chart {
            Chart::Flight => a + (v - crate::interval::TWO).sqr() * crate::interval::HALF,
            _ => {
                let (h, v) = chart.to_sampled(a, v);
                model::energy(h, v)
            }
        }
    }

    fn classify(&self, chart: Chart, b: &Box2) -> Kind {
        let energy = Self::energy(chart, b);
        if crate::interval::certainly_lt(self.k.energy_cap, energy) {
            return Kind::Outside;
        }
        let [a, v] = b.sides();
        let (h, v) = chart.to_sampled(a, v);
        let r = pt(self.kset.radius);
        // Inner enclosures of 𝒦's ball (box ⊆ ball must hold for the true ball): ρ is a double,
        // so [−ρ, ρ] is exact; ρ/c is rounded down.
        let ball_h = iv(-1.0, 1.0) * r;
        let rv = (r / pt(self.kset.weight)).inf();
        let ball_v = iv(-rv, rv);
        let in_k = !b.unbounded(0)
            && !b.unbounded(1)
            && crate::interval::certainly_subset(h - self.fixed.0, ball_h)
            && crate::interval::certainly_subset(v - self.fixed.1, ball_v);
        if in_k {
            Kind::InK
        } else {
            Kind::Transient
        }
    }

    /// The sampled image of a transient leaf, after checking that it lies in R ∩ 𝒜.
    fn image(&self, chart: Chart, b: &Box2) -> Result<(I, I), Violation> {
        let [a, v] = b.sides();
        let alpha = self.k.alpha;
        let (h1, v1) = chart.image(a, v, alpha).ok_or_else(|| Violation {
            inequality: "a chart with a branch of f̄".into(),
            lhs: [f64::NAN; 2],
            rhs: [f64::NAN; 2],
        })?;
        if h1.is_empty() || v1.is_empty() {
            return Err(Violation {
                inequality: "a defined image enclosure".into(),
                lhs: bounds(h1),
                rhs: bounds(v1),
            });
        }
        let energy_ok = match chart {
            // E∘F^T = E: the image of a point of R is in R.
            Chart::Flight | Chart::Rising => true,
            _ => {
                if !super::invariance::image_stays_in_r(a, v, &self.k) {
                    let e1 = super::invariance::image_energy(a, v, alpha);
                    return Err(Violation {
                        inequality: "E(f̄(b̄)) ≤ E_c(α)".into(),
                        lhs: bounds(e1),
                        rhs: bounds(self.k.energy_cap),
                    });
                }
                true
            }
        };
        if !(energy_ok && certainly_nonneg(h1)) {
            return Err(Violation {
                inequality: "f̄(b̄) ∈ 𝒜 (image height ≥ 0)".into(),
                lhs: bounds(h1),
                rhs: [0.0, 0.0],
            });
        }
        Ok((h1, v1))
    }

    /// The leaves (other than `o`) that the image of a transient leaf meets.
    fn successors(&self, id: LeafId) -> Result<Vec<LeafId>, Violation> {
        let cover = &self.covers[id.0];
        let b = *cover.nodes[id.1 as usize].bx();
        let (h1, v1) = self.image(cover.chart, &b)?;
        let mut out = Vec::new();
        let mut hits = Vec::new();
        for (ci, c) in self.covers.iter().enumerate() {
            let Some((a, v)) = c.chart.from_sampled(h1, v1) else {
                continue;
            };
            hits.clear();
            c.overlapping(&Box2::new(a.inf(), a.sup(), v.inf(), v.sup()), &mut hits);
            for &n in &hits {
                if let Node::Leaf { kind, .. } = c.nodes[n as usize] {
                    if kind != Kind::Outside {
                        out.push((ci, n));
                    }
                }
            }
        }
        Ok(out)
    }

    fn transient_leaves(&self) -> Vec<LeafId> {
        let mut out = Vec::new();
        for (ci, c) in self.covers.iter().enumerate() {
            for (i, n) in c.nodes.iter().enumerate() {
                if let Node::Leaf {
                    kind: Kind::Transient,
                    ..
                } = n
                {
                    out.push((ci, i as u32));
                }
            }
        }
        out
    }

    fn leaf_count(&self) -> u64 {
        self.covers
            .iter()
            .map(|c| {
                c.nodes
                    .iter()
                    .filter(|n| matches!(n, Node::Leaf { .. }))
                    .count() as u64
            })
            .sum()
    }

    /// Splits a leaf in two (along its unbounded or relatively widest side).
    fn split(&mut self, id: LeafId) -> bool {
        let chart = self.covers[id.0].chart;
        let Node::Leaf {
            bx, depth, path, ..
        } = self.covers[id.0].nodes[id.1 as usize].clone()
        else {
            return false;
        };
        let dim = if bx.unbounded(0) {
            0
        } else if bx.unbounded(1) {
            1
        } else {
            let w0 = bx.hi[0] - bx.lo[0];
            let w1 = bx.hi[1] - bx.lo[1];
            usize::from(w1 > w0)
        };
        if depth >= self.limits.max_depth.min(63) {
            return false;
        }
        let Some((lo, hi)) = bx.split(dim) else {
            return false;
        };
        let (klo, khi) = (self.classify(chart, &lo), self.classify(chart, &hi));
        self.examined += 2;
        let nodes = &mut self.covers[id.0].nodes;
        let lower = nodes.len() as u32;
        nodes.push(Node::Leaf {
            bx: lo,
            kind: klo,
            depth: depth + 1,
            path,
        });
        nodes.push(Node::Leaf {
            bx: hi,
            kind: khi,
            depth: depth + 1,
            path: path | 1 << depth,
        });
        nodes[id.1 as usize] = Node::Split {
            bx,
            dim: dim as u8,
            lower,
            upper: lower + 1,
        };
        true
    }

    fn initial_refinement(&mut self) {
        loop {
            let coarse: Vec<LeafId> = self
                .transient_leaves()
                .into_iter()
                .filter(|&(c, n)| {
                    let b = self.covers[c].nodes[n as usize].bx();
                    b.unbounded(0)
                        || b.unbounded(1)
                        || b.hi[0] - b.lo[0] > INITIAL_SIDE
                        || b.hi[1] - b.lo[1] > INITIAL_SIDE
                })
                .collect();
            if coarse.is_empty() {
                return;
            }
            for id in coarse {
                if !self.split(id) {
                    return;
                }
            }
        }
    }

    /// Refines until every transient leaf is ranked, or the budget is spent.
    fn solve(mut self) -> Outcome {
        let mut history: Vec<usize> = Vec::new();
        loop {
            let transient = self.transient_leaves();
            let results: Vec<Result<Vec<LeafId>, Violation>> = transient
                .par_iter()
                .map(|&id| self.successors(id))
                .collect();
            let pos: HashMap<LeafId, usize> = transient
                .iter()
                .enumerate()
                .map(|(i, &id)| (id, i))
                .collect();
            let edges: Vec<Option<Vec<usize>>> = results
                .iter()
                .map(|r| {
                    r.as_ref().ok().map(|s| {
                        let mut e: Vec<usize> =
                            s.iter().filter_map(|id| pos.get(id).copied()).collect();
                        e.sort_unstable();
                        e.dedup();
                        e
                    })
                })
                .collect();
            let ranks = longest_paths(&edges);
            let unranked: Vec<usize> = (0..transient.len())
                .filter(|&i| ranks[i].is_none())
                .collect();
            if unranked.is_empty() {
                let rank_map: HashMap<LeafId, u32> = transient
                    .iter()
                    .zip(&ranks)
                    .map(|(&id, r)| (id, r.unwrap_or(0)))
                    .collect();
                let returns = ranks.iter().flatten().copied().max().unwrap_or(0);
                if returns as usize >= RANK_DIGITS.len() {
                    return self.failure(
                        &transient,
                        &results,
                        &[],
                        "rank ≤ 61 (the format's limit)",
                    );
                }
                return self.success(&rank_map, returns);
            }
            let mut to_split: Vec<usize> = unranked
                .iter()
                .copied()
                .filter(|&i| edges[i].is_none())
                .collect();
            to_split.extend(on_cycles(&edges, &unranked));
            to_split.sort_unstable();
            to_split.dedup();
            if to_split.is_empty() {
                to_split = unranked.clone();
            }
            if self.leaf_count() + to_split.len() as u64 > self.limits.max_leaves {
                return self.failure(&transient, &results, &to_split, "box budget");
            }
            history.push(unranked.len());
            let stalled = history.len() > STALL_ITERATIONS
                && unranked.len() > STALL_MIN_BOXES
                && unranked.len() >= history[history.len() - 1 - STALL_ITERATIONS];
            let alpha_limited = to_split.len() >= ALPHA_LIMITED_MIN_BOXES
                && self.alpha_limited(&transient, &to_split);
            if self.limits.alpha_splittable && (stalled || alpha_limited) {
                return self.failure(&transient, &results, &to_split, "the α tile is too wide");
            }
            let mut progressed = false;
            for &i in &to_split {
                progressed |= self.split(transient[i]);
            }
            if !progressed {
                return self.failure(&transient, &results, &to_split, "depth limit");
            }
        }
    }

    /// Whether the images of most of these leaves are wide because the α tile is wide rather
    /// than because the boxes are: then splitting boxes cannot break the cycles, the α tile must
    /// be split instead. (A heuristic that only decides when to give up; it proves nothing.)
    fn alpha_limited(&self, transient: &[LeafId], subset: &[usize]) -> bool {
        let alpha_mid = pt(self.k.alpha.mid());
        let limited = subset
            .iter()
            .filter(|&&i| {
                let (ci, n) = transient[i];
                let chart = self.covers[ci].chart;
                let [a, v] = self.covers[ci].nodes[n as usize].bx().sides();
                let width = |(h, v): (I, I)| crate::interval::width(h) + crate::interval::width(v);
                match (
                    chart.image(a, v, self.k.alpha),
                    chart.image(a, v, alpha_mid),
                ) {
                    (Some(wide), Some(narrow)) => width(wide) > 2.0 * width(narrow),
                    _ => false,
                }
            })
            .count();
        2 * limited > subset.len()
    }

    fn success(&self, ranks: &HashMap<LeafId, u32>, returns: u32) -> Outcome {
        let mut covers: Vec<CoverProof> = self
            .covers
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (tree, rank_code) = c.encode(ranks, i);
                CoverProof {
                    chart: c.chart,
                    root: *c.nodes[0].bx(),
                    tree,
                    ranks: Some(rank_code),
                }
            })
            .collect();
        covers[0].tree.examined = self.examined;
        Outcome { covers, returns }
    }

    fn failure(
        &self,
        transient: &[LeafId],
        results: &[Result<Vec<LeafId>, Violation>],
        bad: &[usize],
        why: &str,
    ) -> Outcome {
        let mut covers: Vec<CoverProof> = self
            .covers
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (tree, _) = c.encode(&HashMap::new(), i);
                let code = tree.code.replace(LEAF_ATTRACTED as char, "x");
                CoverProof {
                    chart: c.chart,
                    root: *c.nodes[0].bx(),
                    tree: Tree {
                        failed: code.matches('x').count() as u64,
                        code,
                        ..tree
                    },
                    ranks: None,
                }
            })
            .collect();
        for &i in bad {
            let (ci, n) = transient[i];
            let Node::Leaf {
                bx, depth, path, ..
            } = self.covers[ci].nodes[n as usize]
            else {
                continue;
            };
            let violation = match &results[i] {
                Err(v) => v.clone(),
                Ok(_) => Violation {
                    inequality: format!(
                        "orbits from the box enter 𝒦 (the box lies on a cycle of the box graph; {why})"
                    ),
                    lhs: [f64::NAN; 2],
                    rhs: [f64::NAN; 2],
                },
            };
            covers[ci].tree.failures.push(FailedLeaf {
                path: (0..depth)
                    .map(|d| if path >> d & 1 == 1 { 'U' } else { 'L' })
                    .collect(),
                bx,
                depth,
                violation,
                witness: None,
            });
        }
        for c in &mut covers {
            c.tree.trim_failures();
        }
        covers[0].tree.examined = self.examined;
        Outcome { covers, returns: 0 }
    }
}

/// Longest-path ranks of a graph given as successor lists (`None`: the node failed its own test):
/// rank = 1 + the largest rank of a successor (0 without successors); nodes on or leading to a
/// cycle, or to a failed node, get `None`.
fn longest_paths(edges: &[Option<Vec<usize>>]) -> Vec<Option<u32>> {
    let n = edges.len();
    let mut pending: Vec<usize> = edges
        .iter()
        .map(|e| e.as_ref().map_or(usize::MAX, Vec::len))
        .collect();
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, e) in edges.iter().enumerate() {
        for &j in e.iter().flatten() {
            preds[j].push(i);
        }
    }
    let mut rank: Vec<Option<u32>> = vec![None; n];
    let mut best = vec![0u32; n];
    let mut ready: Vec<usize> = (0..n).filter(|&i| pending[i] == 0).collect();
    while let Some(i) = ready.pop() {
        let r = best[i] + 1;
        rank[i] = Some(r);
        for &p in &preds[i] {
            best[p] = best[p].max(r);
            if pending[p] != usize::MAX {
                pending[p] -= 1;
                if pending[p] == 0 {
                    ready.push(p);
                }
            }
        }
    }
    rank
}

/// The nodes of `subset` that lie on a cycle of the subgraph induced by `subset` (Tarjan's
/// strongly connected components, iteratively).
fn on_cycles(edges: &[Option<Vec<usize>>], subset: &[usize]) -> Vec<usize> {
    let n = edges.len();
    let mut inside = vec![false; n];
    for &i in subset {
        inside[i] = true;
    }
    let succ = |i: usize| -> Vec<usize> {
        edges[i]
            .iter()
            .flatten()
            .copied()
            .filter(|&j| inside[j])
            .collect()
    };
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut next = 0usize;
    let mut out = Vec::new();
    for &start in subset {
        if index[start] != usize::MAX {
            continue;
        }
        let mut call: Vec<(usize, Vec<usize>, usize)> = vec![(start, succ(start), 0)];
        index[start] = next;
        low[start] = next;
        next += 1;
        stack.push(start);
        on_stack[start] = true;
        while let Some((v, children, k)) = call.last_mut() {
            let v = *v;
            if *k < children.len() {
                let w = children[*k];
                *k += 1;
                if index[w] == usize::MAX {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, succ(w), 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some((u, _, _)) = call.last() {
                    let u = *u;
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut component = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        component.push(w);
                        if w == v {
                            break;
                        }
                    }
                    let self_loop = succ(v).contains(&v);
                    if component.len() > 1 || self_loop {
                        out.extend(component);
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_follow_longest_paths_and_cycles_stay_unranked() {
        // 0 → 1 → 2, 3 ↔ 4, 5 → 3, 6 failed.
        let edges = vec![
            Some(vec![1]),
            Some(vec![2]),
            Some(vec![]),
            Some(vec![4]),
            Some(vec![3]),
            Some(vec![3]),
            None,
        ];
        let r = longest_paths(&edges);
        assert_eq!(r[..3], [Some(3), Some(2), Some(1)]);
        assert_eq!(r[3..], [None, None, None, None]);
        let mut c = on_cycles(&edges, &[3, 4, 5, 6]);
        c.sort_unstable();
        assert_eq!(c, vec![3, 4]);
    }
}
