//! Claim kind `attraction`: for every parameter p of a tile, every orbit of f from a set S
//! enters the contracting ellipsoid E(p) of a contraction claim within N returns
//! (`proofs/attraction.md`: the ranked box graph that closes the gap of the oscillator paper's
//! section 4.3).
//!
//! **Proof.** The tile re-proves E(p) (the contraction cover). Every leaf of every place's
//! cover is `o` (no point of S), `k` (inside E(p)) or `a` with a rank n ≥ 1: the invariance
//! conditions hold on it (the image of its points in S is in S), and every leaf that its image
//! meets — located in every place by that place's inverse, or in the state space directly — is
//! `k` or `a` of rank < n. A point x ∈ S lies in some leaf of the place of its own branch (the
//! charts cover the domain: the model's assertion); if that leaf is `a` of rank n, f(x) ∈ S lies
//! in a leaf its image meets, of rank < n or in E. By induction every orbit from S is in E
//! within N returns, N the largest rank.
//!
//! **Refutation.** A periodic orbit, certified by Krawczyk for every p of the tile, whose points
//! all lie in S and outside E(p): it never enters E(p).
//!
//! The prover refines the leaves on cycles of the graph (Tarjan would name them; longest-path
//! ranking leaves them unranked) until every leaf is ranked or a budget is spent; these are
//! heuristics that decide only when to give up, never what is proved.

use super::ellipsoid::{Contraction, Data, Radius};
use super::invariance::{maps_into, place_for};
use super::orbit::{seed_at, Composite};
use super::place::PlaceEval;
use super::{Claim, CoverRecord, Run, Spec, Status, TileOutcome, TileProver};
use crate::cover::{leaf, Boxd, Budget, OpenLeaf, Tree};
use crate::eval::context::{Loop, Place};
use crate::eval::scalar::I;
use crate::model::Model;
use serde_json::json;

const DIGITS: &[u8] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";

/// A leaf's image located in the places: (place, coordinates) per place it may meet, or
/// `None` where the image is not proved.
type Located = Option<Vec<(usize, Vec<I>)>>;

/// A tile that can still be split is given up (and split) once the leaves on cycles of its
/// graph number at least this many and this many times the fewest seen: cycles that multiply
/// under refinement are not broken by it (the tile's parameter width keeps them; measured on
/// the oscillator near α = 1/3: such counts double every round, while the cycles of a
/// provable tile stay at a steady count as they move towards the point they avoid).
const CYCLES_GROWN: usize = 8;
const CYCLES_MANY: usize = 64;

/// A leaf whose image meets more leaves than this is refined instead of ranked.
const MAX_SUCCESSORS: usize = 256;

/// One node of a cover under refinement.
#[derive(Clone, Debug)]
enum Node {
    Leaf {
        bx: Boxd,
        letter: u8,
        depth: u32,
    },
    Split {
        dim: usize,
        at: f64,
        lower: usize,
        upper: usize,
    },
}

/// A cover that can be refined leaf by leaf.
struct Arena {
    root: Boxd,
    nodes: Vec<Node>,
}

impl Arena {
    fn new(root: Boxd) -> Self {
        Arena {
            nodes: vec![Node::Leaf {
                bx: root.clone(),
                letter: leaf::UNDECIDED,
                depth: 0,
            }],
            root,
        }
    }

    /// Leaf node numbers in pre-order.
    fn leaves(&self) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            match &self.nodes[n] {
                Node::Leaf { .. } => out.push(n),
                Node::Split { lower, upper, .. } => {
                    stack.push(*upper);
                    stack.push(*lower);
                }
            }
        }
        out
    }

    fn split(&mut self, n: usize, dim: usize) -> bool {
        let Node::Leaf { bx, depth, .. } = self.nodes[n].clone() else {
            return false;
        };
        let Some((l, u)) = bx.split(dim) else {
            return false;
        };
        let at = l.hi[dim];
        let lower = self.nodes.len();
        self.nodes.push(Node::Leaf {
            bx: l,
            letter: leaf::UNDECIDED,
            depth: depth + 1,
        });
        self.nodes.push(Node::Leaf {
            bx: u,
            letter: leaf::UNDECIDED,
            depth: depth + 1,
        });
        self.nodes[n] = Node::Split {
            dim,
            at,
            lower,
            upper: lower + 1,
        };
        true
    }

    /// Leaf nodes whose closed boxes meet `x`.
    fn meeting(&self, x: &[I]) -> Vec<usize> {
        if !self.root.meets(x) {
            return Vec::new();
        }
        let mut out = Vec::new();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            match &self.nodes[n] {
                Node::Leaf { .. } => out.push(n),
                Node::Split {
                    dim,
                    at,
                    lower,
                    upper,
                } => {
                    if x[*dim].inf() <= *at {
                        stack.push(*lower);
                    }
                    if x[*dim].sup() >= *at {
                        stack.push(*upper);
                    }
                }
            }
        }
        out
    }

    fn code(&self) -> String {
        let mut code = String::new();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            match &self.nodes[n] {
                Node::Leaf { letter, .. } => code.push(*letter as char),
                Node::Split {
                    dim, lower, upper, ..
                } => {
                    code.push(char::from(b'0' + *dim as u8));
                    stack.push(*upper);
                    stack.push(*lower);
                }
            }
        }
        code
    }

    fn letter(&self, n: usize) -> u8 {
        match &self.nodes[n] {
            Node::Leaf { letter, .. } => *letter,
            Node::Split { .. } => 0,
        }
    }

    fn set_letter(&mut self, n: usize, c: u8) {
        if let Node::Leaf { letter, .. } = &mut self.nodes[n] {
            *letter = c;
        }
    }

    fn bx(&self, n: usize) -> Option<&Boxd> {
        match &self.nodes[n] {
            Node::Leaf { bx, .. } => Some(bx),
            Node::Split { .. } => None,
        }
    }

    fn depth(&self, n: usize) -> u32 {
        match &self.nodes[n] {
            Node::Leaf { depth, .. } => *depth,
            Node::Split { .. } => 0,
        }
    }

    fn tree(&self, ranks: &std::collections::HashMap<usize, u32>, place: &str) -> (Tree, String) {
        let leaves = self.leaves();
        let mut digits = String::new();
        let mut open = Vec::new();
        let mut max_depth = 0;
        for &n in &leaves {
            let letter = self.letter(n);
            max_depth = max_depth.max(self.depth(n));
            if letter == leaf::RANKED {
                let r = ranks.get(&n).copied().unwrap_or(0) as usize;
                digits.push(DIGITS[r.min(61)] as char);
            }
            if letter == leaf::UNDECIDED {
                open.push(OpenLeaf {
                    path: String::new(),
                    bx: self.bx(n).cloned().unwrap_or_else(|| self.root.clone()),
                    reason: format!("{place}: not ranked (on a cycle of the box graph, or its image is not proved in the set)"),
                    witness: None,
                });
            }
        }
        (
            Tree {
                root: Some(self.root.clone()),
                code: self.code(),
                leaves: leaves.len() as u64,
                max_depth,
                open,
                examined: self.nodes.len() as u64,
            },
            digits,
        )
    }
}

/// Which nodes lie on a cycle of the graph (a strongly connected component with more than one
/// node, or a self-loop): Tarjan's algorithm, iteratively.
fn cyclic(
    succ: &[Option<Vec<(usize, usize)>>],
    index: &std::collections::HashMap<(usize, usize), usize>,
) -> Vec<bool> {
    let n = succ.len();
    let adj: Vec<Vec<usize>> = succ
        .iter()
        .map(|s| {
            s.iter()
                .flatten()
                .filter_map(|t| index.get(t).copied())
                .collect()
        })
        .collect();
    let (mut idx, mut low, mut on_stack) = (vec![usize::MAX; n], vec![0usize; n], vec![false; n]);
    let (mut stack, mut out, mut counter) = (Vec::new(), vec![false; n], 0usize);
    for start in 0..n {
        if idx[start] != usize::MAX {
            continue;
        }
        let mut work: Vec<(usize, usize)> = vec![(start, 0)];
        while let Some(&mut (v, ref mut next)) = work.last_mut() {
            if *next == 0 {
                idx[v] = counter;
                low[v] = counter;
                counter += 1;
                stack.push(v);
                on_stack[v] = true;
            }
            if *next < adj[v].len() {
                let w = adj[v][*next];
                *next += 1;
                if idx[w] == usize::MAX {
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(idx[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(parent, _)) = work.last() {
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == idx[v] {
                let mut comp = Vec::new();
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                let cycle = comp.len() > 1 || adj[v].contains(&v);
                for w in comp {
                    out[w] = cycle;
                }
            }
        }
    }
    out
}

/// A compiled `attraction` claim.
pub struct Prover {
    contraction: Contraction,
    places: Vec<PlaceEval>,
    refute: Option<(Composite, Vec<crate::model::expr::Expr>)>,
}

impl Prover {
    /// Compiles the claim.
    pub fn new(model: &Model, claim: &Claim, claims: &[Claim]) -> Result<Self, String> {
        let Spec::Attraction {
            set,
            into,
            places,
            refute,
        } = &claim.spec
        else {
            return Err("not an attraction claim".into());
        };
        let target = Claim::find(claims, into).ok_or("no such contraction claim")?;
        let refute = match refute {
            Some(r) => Some((
                Composite::new(model, &r.branches, None, Some(set), Loop::Open)?,
                r.seed.clone(),
            )),
            None => None,
        };
        Ok(Prover {
            contraction: Contraction::new(model, target, claims)?,
            places: places
                .iter()
                .map(|&p| place_for(model, p, set, true))
                .collect::<Result<_, _>>()?,
            refute,
        })
    }

    fn inside_target(&self, d: &Data, pe: &PlaceEval, vals: &[I], tile: &Boxd) -> bool {
        let c = self.contraction.center(tile, None);
        let v = self.contraction.v(d, &pe.state(vals), &c);
        let r2 = I::try_from((d.radius, d.radius)).unwrap_or(I::EMPTY).sqr();
        !v.is_empty() && v.sup() <= r2.inf()
    }

    /// Classifies a fresh leaf: `o`, `k`, a candidate for ranking (`a`), or split further.
    fn classify(
        &self,
        d: &Data,
        pe: &PlaceEval,
        bx: &Boxd,
        tile: &Boxd,
        size: &[f64],
    ) -> Result<u8, usize> {
        let vals = pe.eval(bx, tile, None, true);
        if pe.outside(&vals) {
            return Ok(leaf::OUTSIDE);
        }
        if self.inside_target(d, pe, &vals, tile) {
            return Ok(leaf::TARGET);
        }
        for dim in 0..bx.dims() {
            if bx.unbounded(dim) || bx.width(dim) > size.get(dim).copied().unwrap_or(0.25) {
                return Err(dim);
            }
        }
        Ok(leaf::RANKED)
    }

    /// The image of a leaf of place `k`, located in every place (`None` if the invariance
    /// conditions fail or a location is undefined).
    fn image(&self, k: usize, bx: &Boxd, tile: &Boxd) -> Option<Vec<(usize, Vec<I>)>> {
        let pe = &self.places[k];
        let vals = pe.eval(bx, tile, None, true);
        if !maps_into(pe, &vals) {
            return None;
        }
        let mut out = Vec::new();
        for b in pe.possible(&vals)? {
            for (t, target) in self.places.iter().enumerate() {
                let coords: Vec<I> = match target.ctx.place {
                    Place::Chart(c) => b
                        .located
                        .get(c)?
                        .iter()
                        .map(|s| vals[*s as usize])
                        .collect(),
                    Place::State => b
                        .located
                        .last()?
                        .iter()
                        .map(|s| vals[*s as usize])
                        .collect(),
                };
                if coords.iter().any(|x| x.is_empty()) {
                    return None;
                }
                out.push((t, coords));
            }
        }
        Some(out)
    }

    fn refutation(&self, d: &Data, tile: &Boxd, model: &Model) -> Option<serde_json::Value> {
        let (comp, seed) = self.refute.as_ref()?;
        let m0 = seed_at(model, seed, tile)?;
        let c = self.contraction.center(tile, None);
        let r2 = I::try_from((d.radius, d.radius)).unwrap_or(I::EMPTY).sqr();
        let ok = |pe: &PlaceEval, vals: &[I]| {
            let inside = pe.in_set(vals);
            let v = self.contraction.v(d, &pe.state(vals), &c);
            inside && !v.is_empty() && v.inf() > r2.sup()
        };
        let (data, _) = comp.find(m0, tile, None, &ok)?;
        Some(json!({"orbit": data}))
    }
}

impl TileProver for Prover {
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome {
        let budget = Budget {
            max_depth: run.limits.max_depth,
            max_leaves: run.limits.max_boxes,
        };
        // A refutation needs only some certified ellipsoid that its orbit stays outside, and the
        // smallest is the easiest to stay outside: the largest (same P, larger r) is not tried.
        if self.refute.is_some() {
            if let Some((d, ccover)) =
                self.contraction
                    .search(run.searches, tile, None, budget, Radius::First)
            {
                if let Some(r) = self.refutation(&d, tile, run.model) {
                    let mut o = TileOutcome::from_covers(vec![ccover], Some(d.to_json(true)));
                    o.status = Status::Refuted;
                    o.refutation = Some(r);
                    o.split_may_help = false;
                    return o;
                }
            }
        }
        let Some((d, ccover)) =
            self.contraction
                .search(run.searches, tile, None, budget, Radius::Largest)
        else {
            let may_help = self.contraction.contracting_somewhere(tile, None);
            return TileOutcome::undecided(
                if may_help {
                    "no contracting ellipsoid was proved on the tile"
                } else {
                    "no proof rule applies: the Jacobian at the centre has spectral radius ≥ 1 at the tile's middle and corners (floating point), so no contracting ellipsoid is sought"
                },
                may_help,
            );
        };
        let mut data = d.to_json(true);
        // An orbit that refutes the claim at the tile's centre: a narrower tile will refute it,
        // and trying to prove attraction here is futile.
        let centre = Boxd::new(
            &super::tile_mid(tile)
                .iter()
                .map(|&x| (x, x))
                .collect::<Vec<_>>(),
        );
        if tile.dims() > 0
            && (0..tile.dims()).any(|d| tile.width(d) > 0.0)
            && self.refutation(&d, &centre, run.model).is_some()
        {
            return TileOutcome::undecided(
                "a periodic orbit refutes the claim at the tile's centre",
                true,
            );
        }
        // The size below which transient leaves are ranked: the ellipsoid's extent.
        let size: Vec<f64> = d.extents().iter().map(|h| h.clamp(1e-3, 0.25)).collect();
        let mut arenas: Vec<Arena> = self
            .places
            .iter()
            .map(|pe| Arena::new(super::place_root(run.model, pe.ctx.place)))
            .collect();
        let mut fresh: Vec<Vec<usize>> = arenas.iter().map(|_| vec![0]).collect();
        let mut ranks: Vec<std::collections::HashMap<usize, u32>> =
            vec![Default::default(); arenas.len()];
        let mut fewest_on_cycles = usize::MAX;
        let mut images: std::collections::HashMap<(usize, usize), Located> = Default::default();
        for _round in 0..400 {
            // Classify fresh leaves, splitting those that are too large.
            for (k, pe) in self.places.iter().enumerate() {
                while let Some(n) = fresh[k].pop() {
                    let Some(bx) = arenas[k].bx(n).cloned() else {
                        continue;
                    };
                    let depth = arenas[k].depth(n);
                    match self.classify(&d, pe, &bx, tile, &size) {
                        Ok(c) => arenas[k].set_letter(n, c),
                        Err(dim) if depth < run.limits.max_depth && arenas[k].split(n, dim) => {
                            if let Node::Split { lower, upper, .. } = arenas[k].nodes[n] {
                                fresh[k].push(lower);
                                fresh[k].push(upper);
                            }
                        }
                        Err(_) => arenas[k].set_letter(n, leaf::UNDECIDED),
                    }
                }
            }
            let total: usize = arenas.iter().map(|a| a.leaves().len()).sum();
            // The graph: successors of every ranked candidate.
            let candidates: Vec<(usize, usize)> = arenas
                .iter()
                .enumerate()
                .flat_map(|(k, a)| {
                    a.leaves()
                        .into_iter()
                        .filter(move |&n| a.letter(n) == leaf::RANKED)
                        .map(move |n| (k, n))
                })
                .collect();
            use rayon::prelude::*;
            // Each leaf's image, located in every place, is computed once.
            let missing: Vec<(usize, usize)> = candidates
                .iter()
                .filter(|c| !images.contains_key(*c))
                .copied()
                .collect();
            let computed: Vec<((usize, usize), Located)> = missing
                .par_iter()
                .map(|&(k, n)| {
                    (
                        (k, n),
                        arenas[k].bx(n).and_then(|bx| self.image(k, bx, tile)),
                    )
                })
                .collect();
            images.extend(computed);
            let succ: Vec<Option<Vec<(usize, usize)>>> = candidates
                .par_iter()
                .map(|c| {
                    let located = images.get(c)?.as_ref()?;
                    let mut out = Vec::new();
                    for (t, coords) in located {
                        for m in arenas[*t].meeting(coords) {
                            match arenas[*t].letter(m) {
                                c if c == leaf::OUTSIDE || c == leaf::TARGET => {}
                                c if c == leaf::RANKED => out.push((*t, m)),
                                _ => return None,
                            }
                        }
                    }
                    // An image that meets very many leaves is too wide to rank: refine the leaf.
                    (out.len() <= MAX_SUCCESSORS).then_some(out)
                })
                .collect();
            // Longest-path ranks; leaves on or leading to cycles stay unranked.
            let index: std::collections::HashMap<(usize, usize), usize> = candidates
                .iter()
                .enumerate()
                .map(|(i, c)| (*c, i))
                .collect();
            let mut rank: Vec<Option<u32>> = vec![None; candidates.len()];
            let mut remaining: Vec<usize> = succ
                .iter()
                .map(|s| s.as_ref().map_or(usize::MAX, |v| v.len()))
                .collect();
            let mut preds: Vec<Vec<usize>> = vec![Vec::new(); candidates.len()];
            for (i, s) in succ.iter().enumerate() {
                for t in s.iter().flatten() {
                    if let Some(&j) = index.get(t) {
                        preds[j].push(i);
                    }
                }
            }
            let mut queue: Vec<usize> = (0..candidates.len())
                .filter(|&i| remaining[i] == 0)
                .collect();
            for &i in &queue {
                rank[i] = Some(1);
            }
            while let Some(j) = queue.pop() {
                for &i in &preds[j] {
                    if remaining[i] == usize::MAX {
                        continue;
                    }
                    let r = rank[j].unwrap_or(0) + 1;
                    rank[i] = Some(rank[i].map_or(r, |x| x.max(r)));
                    remaining[i] -= 1;
                    if remaining[i] == 0 {
                        queue.push(i);
                    }
                }
            }
            // A ranked leaf's rank is final only once all its successors are ranked.
            let unranked: Vec<usize> = (0..candidates.len())
                .filter(|&i| remaining[i] != 0)
                .collect();
            let too_deep = rank.iter().flatten().any(|&r| r as usize >= DIGITS.len());
            if unranked.is_empty() && !too_deep {
                for (i, &(k, n)) in candidates.iter().enumerate() {
                    ranks[k].insert(n, rank[i].unwrap_or(1));
                }
                let mut covers = vec![ccover];
                for (k, a) in arenas.iter().enumerate() {
                    let (tree, digits) = a.tree(&ranks[k], &self.places[k].name);
                    covers.push(CoverRecord {
                        place: self.places[k].name.clone(),
                        tree,
                        ranks: Some(digits),
                    });
                }
                data["returns"] = json!(rank.iter().flatten().max().copied().unwrap_or(0));
                return TileOutcome::from_covers(covers, Some(data));
            }
            // Refine the leaves on cycles of the graph and those whose image failed; the
            // leaves that merely lead to them are ranked once the cycles are broken.
            let on_cycles = cyclic(&succ, &index);
            let to_split: Vec<usize> = unranked
                .iter()
                .copied()
                .filter(|&i| succ[i].is_none() || on_cycles[i])
                .collect();
            fewest_on_cycles = fewest_on_cycles.min(to_split.len());
            let multiplying =
                to_split.len() >= CYCLES_MANY && to_split.len() > CYCLES_GROWN * fewest_on_cycles;
            if total as u64 > run.limits.max_boxes || (run.splittable && multiplying) {
                break;
            }
            let to_split = if to_split.is_empty() {
                unranked.clone()
            } else {
                to_split
            };
            let mut refined = false;
            for &i in &to_split {
                let (k, n) = candidates[i];
                let Some(bx) = arenas[k].bx(n).cloned() else {
                    continue;
                };
                if arenas[k].depth(n) >= run.limits.max_depth {
                    continue;
                }
                if arenas[k].split(n, bx.widest()) {
                    refined = true;
                    if let Node::Split { lower, upper, .. } = arenas[k].nodes[n] {
                        fresh[k].push(lower);
                        fresh[k].push(upper);
                    }
                }
            }
            if !refined {
                break;
            }
        }
        // Undecided: the leaves that were not ranked.
        let mut covers = vec![ccover];
        for (k, a) in arenas.iter_mut().enumerate() {
            for n in a.leaves() {
                if a.letter(n) == leaf::RANKED && !ranks[k].contains_key(&n) {
                    a.set_letter(n, leaf::UNDECIDED);
                }
            }
            let (tree, digits) = a.tree(&ranks[k], &self.places[k].name);
            covers.push(CoverRecord {
                place: self.places[k].name.clone(),
                tree,
                ranks: Some(digits),
            });
        }
        let mut o = TileOutcome::from_covers(covers, Some(data));
        o.split_may_help = true;
        o
    }
}
