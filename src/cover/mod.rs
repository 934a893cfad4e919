//! Adaptive subdivision: boxes of any dimension, the split rule that defines the children of a
//! box, and subdivision trees built by a per-box decision procedure.
//!
//! **Claim.** The leaves of a tree exactly cover its root: a split of side [a, b] at s gives
//! [a, s] and [s, b] with a < s < b (`split_point`), so the two children share one face and
//! their union is the parent; induction on the tree. Unbounded sides grow geometrically, so a
//! few splits reach any finite bound. The split rule and the tree code are part of the
//! certificate format (`proofs/certificate-format.md`, "Numbers and boxes"): a reader re-derives
//! every leaf box from the root and the code.
//!
//! Each level of a tree is decided in parallel (rayon) but kept in order, and budgets apply to
//! whole levels, so the tree depends only on the decisions (and on the earlier tree whose splits
//! it follows, if any), never on scheduling: the output is the same for any number of threads.

use crate::eval::scalar::I;
use serde_json::Value;

/// A closed box in extended n-space (sides may be unbounded).
#[derive(Clone, Debug, PartialEq)]
pub struct Boxd {
    /// Lower ends (may be −∞).
    pub lo: Vec<f64>,
    /// Upper ends (may be +∞).
    pub hi: Vec<f64>,
}

/// The split point of [a, b] (module doc), or `None` when no double lies strictly inside.
pub fn split_point(a: f64, b: f64) -> Option<f64> {
    let s = match (a.is_finite(), b.is_finite()) {
        (true, true) => (a + b) / 2.0,
        (false, true) => b - f64::max(1.0, b.abs()),
        (true, false) => a + f64::max(1.0, a.abs()),
        (false, false) => 0.0,
    };
    (a < s && s < b && s.is_finite()).then_some(s)
}

impl Boxd {
    /// The box with these sides.
    pub fn new(sides: &[(f64, f64)]) -> Self {
        Boxd {
            lo: sides.iter().map(|s| s.0).collect(),
            hi: sides.iter().map(|s| s.1).collect(),
        }
    }

    /// The box with these intervals as sides (the ends of each).
    pub fn of_sides(sides: &[I]) -> Self {
        Boxd {
            lo: sides.iter().map(|s| s.inf()).collect(),
            hi: sides.iter().map(|s| s.sup()).collect(),
        }
    }

    /// The number of dimensions.
    pub fn dims(&self) -> usize {
        self.lo.len()
    }

    /// Side `d` as an interval.
    pub fn side(&self, d: usize) -> I {
        I::try_from((self.lo[d], self.hi[d])).unwrap_or(I::EMPTY)
    }

    /// Every side as an interval.
    pub fn sides(&self) -> Vec<I> {
        (0..self.dims()).map(|d| self.side(d)).collect()
    }

    /// A finite point of the box: the split point of each side, or an end of a degenerate one.
    pub fn centre(&self) -> Vec<f64> {
        (0..self.dims())
            .map(|d| {
                split_point(self.lo[d], self.hi[d]).unwrap_or(if self.lo[d].is_finite() {
                    self.lo[d]
                } else {
                    self.hi[d]
                })
            })
            .collect()
    }

    /// The two children of a split along `d`, if the side can be split.
    pub fn split(&self, d: usize) -> Option<(Boxd, Boxd)> {
        let s = split_point(self.lo[d], self.hi[d])?;
        let (mut l, mut u) = (self.clone(), self.clone());
        l.hi[d] = s;
        u.lo[d] = s;
        Some((l, u))
    }

    /// Whether side `d` is unbounded.
    pub fn unbounded(&self, d: usize) -> bool {
        self.lo[d].is_infinite() || self.hi[d].is_infinite()
    }

    /// The width of side `d` (+∞ if unbounded).
    pub fn width(&self, d: usize) -> f64 {
        self.hi[d] - self.lo[d]
    }

    /// Whether the two closed boxes intersect.
    pub fn meets(&self, other: &[I]) -> bool {
        (0..self.dims()).all(|d| {
            let o = other[d];
            !o.is_empty() && o.inf() <= self.hi[d] && self.lo[d] <= o.sup()
        })
    }

    /// The box as JSON: `[[lo, hi], …]` with `"inf"`/`"-inf"` for unbounded ends.
    pub fn to_json(&self) -> Value {
        Value::Array(
            (0..self.dims())
                .map(|d| Value::Array(vec![number(self.lo[d]), number(self.hi[d])]))
                .collect(),
        )
    }

    /// The side along which a box is split when a rule asks for no particular one: the widest
    /// relative to its magnitude (unbounded sides first).
    pub fn widest(&self) -> usize {
        let score = |d: usize| {
            if self.unbounded(d) {
                f64::INFINITY
            } else {
                self.width(d) / (1.0 + 0.5 * (self.lo[d].abs() + self.hi[d].abs()))
            }
        };
        (0..self.dims())
            .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))
            .unwrap_or(0)
    }
}

/// A binary64 number as JSON: `"inf"`/`"-inf"` for infinities.
pub fn number(x: f64) -> Value {
    if x == f64::INFINITY {
        Value::String("inf".into())
    } else if x == f64::NEG_INFINITY {
        Value::String("-inf".into())
    } else {
        serde_json::json!(x)
    }
}

/// What a decision procedure concluded about a box.
#[derive(Clone, Debug)]
pub enum Decision {
    /// Proved (or outside the claim's set); the letter names the rule.
    Leaf(u8),
    /// Not decided: split along this dimension.
    Split(usize),
    /// Not decided, and not to be split further: why (informative).
    Undecided(String),
    /// A certified counterexample in the box (a witness, as the certificate records it).
    Refuted(Value),
    /// Not decided, and no subdivision of the box can decide it: a point of it certainly fails
    /// a condition the claim needs there (why, informative). The tree is left undecided as soon
    /// as its level is decided, like a refuted one, but nothing is refuted: a search that tries
    /// covers of several sizes stops the failing ones early.
    Hopeless(String),
}

/// Leaf letters.
pub mod leaf {
    /// Outside the claim's set.
    pub const OUTSIDE: u8 = b'o';
    /// Proved by interval bounds.
    pub const BOUND: u8 = b'b';
    /// Proved by the peak (monotonicity) rule.
    pub const PEAK: u8 = b'm';
    /// Inside the target (attraction).
    pub const TARGET: u8 = b'k';
    /// Ranked: maps into lower ranks (attraction).
    pub const RANKED: u8 = b'a';
    /// Contraction.
    pub const CONTRACT: u8 = b'c';
    /// Undecided.
    pub const UNDECIDED: u8 = b'x';
    /// Refuted by a witness.
    pub const REFUTED: u8 = b'r';
}

/// A per-box decision procedure. `depth == u32::MAX` asks for a final decision (no split).
pub trait Decide: Sync {
    /// Decides box `b`, `depth` splits below the root.
    fn decide(&self, b: &Boxd, depth: u32) -> Decision;
}

impl<F: Fn(&Boxd, u32) -> Decision + Sync> Decide for F {
    fn decide(&self, b: &Boxd, depth: u32) -> Decision {
        self(b, depth)
    }
}

/// A leaf that is not proved.
#[derive(Clone, Debug)]
pub struct OpenLeaf {
    /// Path from the root (`L`/`U` per split).
    pub path: String,
    /// The box.
    pub bx: Boxd,
    /// Why (informative), or the witness that refutes it.
    pub reason: String,
    /// The witness, for a refuted leaf.
    pub witness: Option<Value>,
}

/// A built tree.
#[derive(Clone, Debug, Default)]
pub struct Tree {
    /// The root box.
    pub root: Option<Boxd>,
    /// The pre-order code.
    pub code: String,
    /// The number of leaves.
    pub leaves: u64,
    /// Greatest leaf depth.
    pub max_depth: u32,
    /// Leaves that are not proved, in code order (all of them).
    pub open: Vec<OpenLeaf>,
    /// Box decisions run.
    pub examined: u64,
}

impl Tree {
    /// Whether every leaf is proved.
    pub fn proved(&self) -> bool {
        self.open.is_empty()
    }

    /// Whether some leaf carries a certified counterexample.
    pub fn refuted(&self) -> bool {
        self.open.iter().any(|o| o.witness.is_some())
    }

    /// Why the tree is not proved: its first open leaf that was decided (not one left
    /// unexamined after a refuted or hopeless box), with the limit that stopped it if any
    /// (`max-boxes` or `max-depth`) and the rule's reason.
    pub fn why_open(&self) -> Option<(Option<&str>, &str)> {
        let o = (self
            .open
            .iter()
            .find(|o| !o.reason.starts_with(NOT_EXAMINED)))
        .or(self.open.first())?;
        Some(match o.reason.split_once(": ") {
            Some((limit @ ("max-boxes" | "max-depth"), why)) => (Some(limit), why),
            _ => (None, o.reason.as_str()),
        })
    }
}

/// How the reason of a leaf left unexamined begins.
const NOT_EXAMINED: &str = "not examined: ";

/// Limits that keep a subdivision finite.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// No leaf deeper than this (at most 200).
    pub max_depth: u32,
    /// No more leaves than this.
    pub max_leaves: u64,
}

#[derive(Clone, Debug)]
enum Node {
    Leaf(u8),
    Split { dim: u8, child: u32 },
}

/// Builds the tree of `root` under `decide` (module doc). When a level would exceed the
/// budget, its boxes are asked for a final decision; a box that still wants a split becomes an
/// undecided leaf naming the limit. Once a level has a refuted leaf, the claim is refuted on
/// the tile, and once it has a hopeless one, it cannot be proved there: either way the boxes
/// still to be split become undecided leaves without further work.
///
/// With `splits`, the tree of an earlier, similar problem (an ellipsoid of a smaller radius, in
/// coordinates that scale with it): a box at one of its split nodes is split the same way
/// without a decision (unless it cannot be split that way: then it is decided), and boxes are
/// decided as usual below its leaves. Only leaves prove anything, and every leaf is still
/// decided, so the tree is as valid as one built from scratch. It saves the decisions at the
/// followed nodes, where the new rule would mostly ask for a split too; where it would have
/// proved a leaf, the tree is larger than from scratch (and may meet its budget sooner). A
/// followed node is never decided, so a rule whose refutations matter must not follow splits
/// (the ellipsoid rules do not refute).
pub fn build(decide: &dyn Decide, root: Boxd, budget: Budget, splits: Option<&LeafIndex>) -> Tree {
    use rayon::prelude::*;
    let max_depth = budget.max_depth.min(200);
    let mut levels: Vec<Vec<Node>> = Vec::new();
    let mut open_by_level: Vec<Vec<(u32, String, Option<Value>)>> = Vec::new();
    let mut current: Vec<Boxd> = vec![root.clone()];
    // The node of `splits` each box of `current` stands at, if any.
    let mut followed: Vec<Option<usize>> = vec![splits.map(|_| 0)];
    let split_of = |node: Option<usize>| splits.zip(node).and_then(|(s, n)| s.split_of(n));
    let mut leaves_so_far: u64 = 0;
    let mut examined = 0u64;
    let mut depth = 0u32;
    let mut stopped: Option<&str> = None;
    while !current.is_empty() {
        if let Some(why) = stopped {
            let n = current.len() as u32;
            levels.push((0..n).map(|_| Node::Leaf(leaf::UNDECIDED)).collect());
            open_by_level.push(
                (0..n)
                    .map(|i| (i, format!("{NOT_EXAMINED}{why}"), None))
                    .collect(),
            );
            break;
        }
        // The followed split of each box, where the box can be split that way.
        let follow: Vec<Option<usize>> = current
            .iter()
            .zip(&followed)
            .map(|(b, n)| {
                let dim = split_of(*n)?.0;
                split_point(b.lo[dim], b.hi[dim]).map(|_| dim)
            })
            .collect();
        let decisions: Vec<Decision> = current
            .par_iter()
            .zip(&follow)
            .map(|(b, f)| f.map_or_else(|| decide.decide(b, depth), Decision::Split))
            .collect();
        examined += follow.iter().filter(|f| f.is_none()).count() as u64;
        let splits = decisions
            .iter()
            .filter(|d| matches!(d, Decision::Split(_)))
            .count() as u64;
        let settled = current.len() as u64 - splits;
        let limit = if depth >= max_depth {
            Some("max-depth")
        } else if leaves_so_far + settled + 2 * splits > budget.max_leaves {
            Some("max-boxes")
        } else {
            None
        };
        // At a limit, a box that would be split is decided once more as a last box; if it stays
        // undecided, its reason names the limit that stopped it.
        let decisions: Vec<Decision> = match limit {
            Some(lim) => current
                .par_iter()
                .zip(decisions)
                .map(|(b, d)| match d {
                    Decision::Split(_) => match decide.decide(b, u32::MAX) {
                        Decision::Undecided(r) => Decision::Undecided(format!("{lim}: {r}")),
                        d => d,
                    },
                    d => d,
                })
                .collect(),
            None => decisions,
        };
        let mut nodes = Vec::with_capacity(current.len());
        let mut opens = Vec::new();
        let mut next = Vec::new();
        let mut next_followed = Vec::new();
        for (i, (b, d)) in current.iter().zip(decisions).enumerate() {
            let node = match d {
                Decision::Leaf(c) => Node::Leaf(c),
                Decision::Undecided(reason) => {
                    opens.push((i as u32, reason, None));
                    Node::Leaf(leaf::UNDECIDED)
                }
                Decision::Refuted(w) => {
                    opens.push((i as u32, "refuted".into(), Some(w)));
                    stopped = Some("the tile is refuted");
                    Node::Leaf(leaf::REFUTED)
                }
                Decision::Hopeless(reason) => {
                    opens.push((i as u32, reason, None));
                    stopped = stopped.or(Some("a box of the tree cannot be proved"));
                    Node::Leaf(leaf::UNDECIDED)
                }
                Decision::Split(dim) => match (limit, b.split(dim)) {
                    (None, Some((l, u))) => {
                        let child = next.len() as u32;
                        next.push(l);
                        next.push(u);
                        match split_of(followed[i]) {
                            Some((_, lower, upper)) if follow[i] == Some(dim) => {
                                next_followed.extend([Some(lower), Some(upper)])
                            }
                            _ => next_followed.extend([None, None]),
                        }
                        Node::Split {
                            dim: dim as u8,
                            child,
                        }
                    }
                    (Some(lim), _) => {
                        opens.push((
                            i as u32,
                            format!("{lim}: no rule proved the box before the limit"),
                            None,
                        ));
                        Node::Leaf(leaf::UNDECIDED)
                    }
                    (None, None) => {
                        opens.push((i as u32, "the box is too small to split".into(), None));
                        Node::Leaf(leaf::UNDECIDED)
                    }
                },
            };
            if !matches!(node, Node::Split { .. }) {
                leaves_so_far += 1;
            }
            nodes.push(node);
        }
        levels.push(nodes);
        open_by_level.push(opens);
        current = next;
        followed = next_followed;
        depth += 1;
    }
    encode(&levels, &open_by_level, root, examined)
}

fn encode(
    levels: &[Vec<Node>],
    opens: &[Vec<(u32, String, Option<Value>)>],
    root: Boxd,
    examined: u64,
) -> Tree {
    let mut tree = Tree {
        root: Some(root.clone()),
        examined,
        ..Tree::default()
    };
    let mut stack = vec![(0usize, 0u32, root, String::new())];
    while let Some((level, index, bx, path)) = stack.pop() {
        match &levels[level][index as usize] {
            Node::Leaf(c) => {
                tree.code.push(*c as char);
                tree.max_depth = tree.max_depth.max(level as u32);
                // Each level's open leaves are in index order.
                let found = opens[level].binary_search_by_key(&index, |o| o.0).ok();
                if let Some((_, reason, witness)) = found.map(|k| &opens[level][k]) {
                    tree.open.push(OpenLeaf {
                        path,
                        bx,
                        reason: reason.clone(),
                        witness: witness.clone(),
                    });
                }
                tree.leaves += 1;
            }
            Node::Split { dim, child } => {
                tree.code.push(char::from(b'0' + dim));
                if let Some((l, u)) = bx.split(*dim as usize) {
                    stack.push((level + 1, child + 1, u, format!("{path}U")));
                    stack.push((level + 1, *child, l, format!("{path}L")));
                }
            }
        }
    }
    tree
}

/// The leaves (box and letter) of a tree code, in pre-order; `None` if the code is malformed.
pub fn decode(root: &Boxd, code: &str) -> Option<Vec<(Boxd, u8)>> {
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    let mut stack = vec![root.clone()];
    let mut i = 0;
    while let Some(b) = stack.pop() {
        let c = *bytes.get(i)?;
        i += 1;
        match c {
            b'0'..=b'9' if usize::from(c - b'0') < root.dims() => {
                let (l, u) = b.split(usize::from(c - b'0'))?;
                stack.push(u);
                stack.push(l);
            }
            b'a'..=b'z' => out.push((b, c)),
            _ => return None,
        }
    }
    (i == bytes.len()).then_some(out)
}

/// Leaves of a tree, indexed for the question "which leaves meet this box?".
pub struct LeafIndex {
    nodes: Vec<IndexNode>,
}

enum IndexNode {
    Leaf(usize),
    Split {
        dim: usize,
        at: f64,
        lower: usize,
        upper: usize,
    },
}

impl LeafIndex {
    /// The index of a tree (leaf numbers are positions in `tree.leaves`).
    pub fn new(root: &Boxd, code: &str) -> Option<LeafIndex> {
        let bytes = code.as_bytes();
        let mut nodes = Vec::new();
        let mut i = 0;
        let mut leaf_no = 0;
        fn walk(
            bytes: &[u8],
            i: &mut usize,
            b: Boxd,
            nodes: &mut Vec<IndexNode>,
            leaf_no: &mut usize,
        ) -> Option<usize> {
            let c = *bytes.get(*i)?;
            *i += 1;
            let me = nodes.len();
            match c {
                b'0'..=b'9' => {
                    let dim = usize::from(c - b'0');
                    let (l, u) = b.split(dim)?;
                    let at = l.hi[dim];
                    nodes.push(IndexNode::Leaf(0));
                    let lower = walk(bytes, i, l, nodes, leaf_no)?;
                    let upper = walk(bytes, i, u, nodes, leaf_no)?;
                    nodes[me] = IndexNode::Split {
                        dim,
                        at,
                        lower,
                        upper,
                    };
                }
                _ => {
                    nodes.push(IndexNode::Leaf(*leaf_no));
                    *leaf_no += 1;
                }
            }
            Some(me)
        }
        walk(bytes, &mut i, root.clone(), &mut nodes, &mut leaf_no)?;
        (i == bytes.len()).then_some(LeafIndex { nodes })
    }

    /// Node `n`'s split: its dimension and its two children's nodes (`None` at a leaf).
    fn split_of(&self, n: usize) -> Option<(usize, usize, usize)> {
        match self.nodes.get(n)? {
            IndexNode::Split {
                dim, lower, upper, ..
            } => Some((*dim, *lower, *upper)),
            IndexNode::Leaf(_) => None,
        }
    }

    /// The leaves whose closed boxes meet the box `x` (given inside the root).
    pub fn meeting(&self, x: &[I]) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            match &self.nodes[n] {
                IndexNode::Leaf(k) => out.push(*k),
                IndexNode::Split {
                    dim,
                    at,
                    lower,
                    upper,
                } => {
                    let s = x[*dim];
                    if s.inf() <= *at {
                        stack.push(*lower);
                    }
                    if s.sup() >= *at {
                        stack.push(*upper);
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget() -> Budget {
        Budget {
            max_depth: 64,
            max_leaves: 1 << 20,
        }
    }

    #[test]
    fn leaves_cover_the_root_and_the_code_round_trips() {
        let root = Boxd::new(&[(-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)]);
        let decide = |b: &Boxd, depth: u32| {
            if (0..3).any(|d| b.lo[d] > 0.0 || b.hi[d] < 0.0) || b.lo.iter().all(|&l| l > 0.1) {
                Decision::Leaf(leaf::BOUND)
            } else if depth >= 9 {
                Decision::Undecided("near 0".into())
            } else {
                Decision::Split(depth as usize % 3)
            }
        };
        let t = build(&decide, root.clone(), budget(), None);
        assert!(!t.proved());
        let ls = decode(&root, &t.code).unwrap();
        assert_eq!(ls.len() as u64, t.leaves);
        let open: Vec<&Boxd> = ls
            .iter()
            .filter(|l| l.1 == leaf::UNDECIDED)
            .map(|l| &l.0)
            .collect();
        assert_eq!(open, t.open.iter().map(|o| &o.bx).collect::<Vec<_>>());
        let vol: f64 = ls
            .iter()
            .map(|(b, _)| (0..3).map(|d| b.hi[d] - b.lo[d]).product::<f64>())
            .sum();
        assert!((vol - 8.0).abs() < 1e-12);
        assert!(t.open.iter().all(|o| o.path.len() == 9));
        assert_eq!(build(&decide, root, budget(), None).code, t.code);
    }

    /// A decision that scales with the root: [−r, r]² split (along the wider side) until a box
    /// is outside the disc of radius r/2 about (r/3, −r/5) or narrower than r/8.
    fn disc(r: f64) -> impl Fn(&Boxd, u32) -> Decision + Sync {
        move |b: &Boxd, _| {
            let centre = [r / 3.0, -r / 5.0];
            let gap = |d: usize| (b.lo[d] - centre[d]).max(centre[d] - b.hi[d]).max(0.0);
            if gap(0).hypot(gap(1)) > r / 2.0 {
                Decision::Leaf(leaf::OUTSIDE)
            } else if b.width(0) < r / 8.0 && b.width(1) < r / 8.0 {
                Decision::Leaf(leaf::BOUND)
            } else {
                Decision::Split(usize::from(b.width(1) > b.width(0)))
            }
        }
    }

    #[test]
    fn an_earlier_trees_splits_give_the_tree_built_from_scratch() {
        let square = |r: f64| Boxd::new(&[(-r, r), (-r, r)]);
        let small = build(&disc(1.0), square(1.0), budget(), None);
        let index = LeafIndex::new(&square(1.0), &small.code).unwrap();
        let scratch = build(&disc(2.0), square(2.0), budget(), None);
        let followed = build(&disc(2.0), square(2.0), budget(), Some(&index));
        assert_eq!(followed.code, scratch.code);
        assert!(
            followed.examined < scratch.examined,
            "the splits were decided again"
        );
        // Where the new problem needs fewer splits, the earlier ones are still made, and every
        // leaf is still decided by the new rule.
        let coarse = |b: &Boxd, d: u32| {
            if d >= 2 {
                Decision::Leaf(leaf::BOUND)
            } else {
                Decision::Split(b.widest())
            }
        };
        let t = build(&coarse, square(2.0), budget(), Some(&index));
        assert_eq!(t.leaves, small.leaves);
        assert!(
            t.proved()
                && decode(&square(2.0), &t.code)
                    .unwrap()
                    .iter()
                    .all(|l| l.1 == leaf::BOUND)
        );
    }

    #[test]
    fn a_followed_tree_keeps_its_budget_and_decides_every_leaf() {
        let square = |r: f64| Boxd::new(&[(-r, r), (-r, r)]);
        let small = build(&disc(1.0), square(1.0), budget(), None);
        let index = LeafIndex::new(&square(1.0), &small.code).unwrap();
        let tight = Budget {
            max_depth: 64,
            max_leaves: small.leaves / 3,
        };
        let t = build(&disc(2.0), square(2.0), tight, Some(&index));
        assert!(t.leaves <= tight.max_leaves && !t.proved());
        assert!(t.open.iter().all(|o| o.reason.starts_with("max-boxes")));
        // Every settled leaf carries the letter the rule gives its box.
        let rule = disc(2.0);
        for (bx, letter) in decode(&square(2.0), &t.code).unwrap() {
            match rule(&bx, 0) {
                Decision::Leaf(c) => assert_eq!(c, letter),
                _ => assert_eq!(letter, leaf::UNDECIDED),
            }
        }
    }

    #[test]
    fn budgets_name_the_limit() {
        let root = Boxd::new(&[(0.0, 1.0)]);
        let t = build(
            &|_: &Boxd, _: u32| Decision::Split(0),
            root,
            Budget {
                max_depth: 3,
                max_leaves: 100,
            },
            None,
        );
        assert_eq!(t.leaves, 8);
        assert!(t.open.iter().all(|o| o.reason.starts_with("max-depth")));
    }

    /// A hopeless box stops the tree after its level: the level is still decided (its other
    /// boxes keep their letters), the boxes it would split are left undecided unexamined, the
    /// hopeless box keeps its reason, and nothing is refuted.
    #[test]
    fn a_hopeless_box_stops_the_tree_without_refuting_it() {
        let root = Boxd::new(&[(0.0, 1.0)]);
        let decide = |b: &Boxd, _: u32| {
            if b.hi[0] <= 0.25 {
                Decision::Leaf(leaf::BOUND)
            } else if b.lo[0] >= 0.75 && b.hi[0] <= 0.875 {
                Decision::Hopeless("a point fails".into())
            } else {
                Decision::Split(0)
            }
        };
        let t = build(&decide, root.clone(), budget(), None);
        assert!(!t.proved() && !t.refuted());
        // Depth 3 holds the hopeless [¾, ⅞] and five boxes to split: their ten halves are the
        // unexamined leaves, beside [0, ¼] proved at depth 2.
        assert_eq!(t.leaves, 12);
        assert_eq!(t.code.matches('b').count(), 1);
        let hopeless: Vec<&OpenLeaf> = t
            .open
            .iter()
            .filter(|o| o.reason == "a point fails")
            .collect();
        assert_eq!(hopeless.len(), 1);
        assert_eq!((hopeless[0].bx.lo[0], hopeless[0].bx.hi[0]), (0.75, 0.875));
        let rest = t.open.iter().filter(|o| o.reason != "a point fails");
        assert!(rest
            .clone()
            .all(|o| o.reason == "not examined: a box of the tree cannot be proved"));
        assert_eq!(rest.count(), 10);
        // Without the hopeless box the same rule splits to the depth limit.
        let deep = build(
            &|b: &Boxd, d: u32| match decide(b, d) {
                Decision::Hopeless(_) => Decision::Split(0),
                other => other,
            },
            root,
            budget(),
            None,
        );
        assert!(deep.leaves > 60);
    }

    #[test]
    fn unbounded_sides_and_malformed_codes() {
        assert_eq!(split_point(f64::NEG_INFINITY, 1.0), Some(0.0));
        assert_eq!(split_point(3.0, f64::INFINITY), Some(6.0));
        let root = Boxd::new(&[(0.0, 1.0), (0.0, 1.0)]);
        assert!(decode(&root, "0b").is_none());
        assert!(decode(&root, "2bb").is_none());
        assert_eq!(decode(&root, "0b1bb").unwrap().len(), 3);
    }

    #[test]
    fn the_index_finds_the_leaves_a_box_meets() {
        let root = Boxd::new(&[(0.0, 4.0), (0.0, 4.0)]);
        let code = "0b0bb";
        let idx = LeafIndex::new(&root, code).unwrap();
        let q = [
            I::try_from((2.5, 2.6)).unwrap(),
            I::try_from((0.0, 1.0)).unwrap(),
        ];
        assert_eq!(idx.meeting(&q), vec![1]);
        let q = [
            I::try_from((1.0, 3.5)).unwrap(),
            I::try_from((0.0, 1.0)).unwrap(),
        ];
        let mut m = idx.meeting(&q);
        m.sort();
        assert_eq!(m, vec![0, 1, 2]);
    }
}
