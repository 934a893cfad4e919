//! Adaptive subdivision: a box test decides each box or asks for a split, and the result is a
//! binary tree whose leaves exactly cover the root box (each split is the rule in `boxes`).
//!
//! The tree is written in pre-order as one byte per node (`proofs/certificate-format.md`):
//! a digit d is a split of dimension d (0/1 in the plane; up to N − 1 for N-dimensional boxes)
//! followed by its two subtrees, a lowercase letter is a leaf and names how the leaf was proved
//! (or `x`/`r` that it was not). Because the split points are
//! derived from the root by the split rule, coverage is evident from the structure alone and the
//! boxes need not be written out.
//!
//! Each level of the tree is decided in parallel (rayon), but the tree depends only on the box
//! test and the budget, never on scheduling, so the output is the same for any number of threads.

use crate::boxes::BoxN;
use serde::Serialize;

/// Leaf code: the box lies outside the claim's domain.
pub const LEAF_OUTSIDE: u8 = b'o';
/// Leaf code: the claim's inequality holds on the box by one interval evaluation.
pub const LEAF_BOUND: u8 = b'b';
/// Leaf code: certified monotonicity towards the maximiser (energy-loss ridge argument).
pub const LEAF_MONOTONE: u8 = b'm';
/// Leaf code: the flight branch conserves energy and lands in 𝒜 (invariance on β2).
pub const LEAF_FLIGHT: u8 = b'f';
/// Leaf code: the box maps into 𝒦 and lies in β1 ∩ R (contraction).
pub const LEAF_CONTRACT: u8 = b'c';
/// Leaf code: undecided at the depth limit (the claim is not proved on this box).
pub const LEAF_UNDECIDED: u8 = b'x';
/// Leaf code: refuted, a point of the box provably violates the claim.
pub const LEAF_REFUTED: u8 = b'r';

/// The interval values of an inequality lhs ≤ rhs that could not be established.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// The inequality, in the claim's notation (e.g. "ΔE(b̄) ≤ ΔE_sup(α)").
    pub inequality: String,
    /// Interval enclosure of the left-hand side over the box and tile.
    pub lhs: [f64; 2],
    /// Interval enclosure of the right-hand side over the box and tile.
    pub rhs: [f64; 2],
}

/// A point (state and α) at which the claim's inequality provably fails.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Witness {
    /// The state, in the chart's coordinates.
    pub point: [f64; 2],
    /// The restitution coefficient.
    pub alpha: f64,
    /// The violated inequality with its interval values at the point.
    pub violation: Violation,
}

/// What a box test concluded about one box.
#[derive(Clone, Debug)]
pub enum Decision {
    /// Proved (or outside the domain); the byte is the leaf code.
    Leaf(u8),
    /// Not decided: split along this dimension.
    Split(usize),
    /// Not decided and not to be split further.
    Fail {
        /// The inequality that could not be established on the box.
        violation: Violation,
        /// A certified counterexample point inside the box, if one was found.
        witness: Option<Witness>,
    },
}

/// A per-box decision procedure for one claim, chart and α tile. `depth == u32::MAX` asks for a
/// final decision (a leaf or a failure, no split).
pub trait BoxTest<const N: usize = 2>: Sync {
    /// Decides `b`, at `depth` splits below the root.
    fn decide(&self, b: &BoxN<N>, depth: u32) -> Decision;
}

/// A leaf on which the claim was not proved.
#[derive(Clone, Debug)]
pub struct FailedLeaf<const N: usize = 2> {
    /// Path from the root: one character per split, `L` (lower child) or `U` (upper child).
    pub path: String,
    /// The box, in chart coordinates.
    pub bx: BoxN<N>,
    /// Depth of the leaf.
    pub depth: u32,
    /// Why it failed.
    pub violation: Violation,
    /// A certified counterexample point, if any.
    pub witness: Option<Witness>,
}

/// A built subdivision tree.
#[derive(Clone, Debug, Default)]
pub struct Tree<const N: usize = 2> {
    /// Pre-order encoding (module doc).
    pub code: String,
    /// Number of leaves.
    pub leaves: u64,
    /// Greatest leaf depth.
    pub max_depth: u32,
    /// Number of leaves that were not proved.
    pub failed: u64,
    /// Number of box tests run to build the tree (its leaves and inner nodes).
    pub examined: u64,
    /// A sample of them (`KEPT_FAILURES` at most): certified counterexamples first, then the
    /// deepest (smallest) boxes, in tree order.
    pub failures: Vec<FailedLeaf<N>>,
}

impl<const N: usize> Tree<N> {
    /// Whether every leaf was proved.
    pub fn certified(&self) -> bool {
        self.failed == 0
    }

    /// Records a failed leaf, keeping only the most informative `KEPT_FAILURES`.
    pub fn record_failure(&mut self, f: FailedLeaf<N>) {
        self.failed += 1;
        self.failures.push(f);
        if self.failures.len() > 2 * KEPT_FAILURES {
            self.trim_failures();
        }
    }

    /// Keeps the `KEPT_FAILURES` most informative failed leaves, in a deterministic order.
    pub fn trim_failures(&mut self) {
        self.failures.sort_by(report_order);
        self.failures.truncate(KEPT_FAILURES);
    }
}

/// The inequality of a failed leaf that was never tested: once a tree has a failed leaf and the
/// run stops at the first failure, the boxes still waiting are recorded under this name, with
/// undefined (NaN, `null` in JSON) sides.
pub const NOT_EXAMINED: &str = "not examined further: the tile failed elsewhere";

impl Violation {
    /// Whether this records a box that was never tested (`NOT_EXAMINED`).
    pub fn not_examined(&self) -> bool {
        self.inequality == NOT_EXAMINED
    }
}

/// The order in which failed leaves are reported: certified counterexamples first, the largest
/// violation first; then boxes where the inequality failed before boxes never examined; then
/// the deepest (smallest) boxes; then by tree path.
pub fn report_order<const N: usize>(a: &FailedLeaf<N>, b: &FailedLeaf<N>) -> std::cmp::Ordering {
    let margin = |f: &FailedLeaf<N>| {
        f.witness
            .as_ref()
            .map_or(0.0, |w| w.violation.lhs[0] - w.violation.rhs[1])
    };
    a.witness
        .is_none()
        .cmp(&b.witness.is_none())
        .then(margin(b).total_cmp(&margin(a)))
        .then(a.violation.not_examined().cmp(&b.violation.not_examined()))
        .then(b.depth.cmp(&a.depth))
        .then(a.path.cmp(&b.path))
}

/// How many failed leaves a tree keeps for its report.
pub const KEPT_FAILURES: usize = 64;

/// Limits that keep a failing subdivision finite.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// No leaf deeper than this (at most 64).
    pub max_depth: u32,
    /// No more leaves than this in one tree.
    pub max_leaves: u64,
    /// Stop refining after the first level with a failed leaf (the remaining boxes become
    /// failed leaves without being examined).
    pub stop_at_first_failure: bool,
}

/// One node of a level of the breadth-first construction.
#[derive(Clone, Copy, Debug)]
enum Node {
    Leaf(u8),
    Split { dim: u8, child: u32 },
}

/// A box waiting for its decision, with its path from the root (bit i set: upper child at
/// depth i + 1).
#[derive(Clone, Copy, Debug)]
struct Pending<const N: usize> {
    bx: BoxN<N>,
    path: u64,
}

fn path_string(path: u64, depth: u32) -> String {
    (0..depth)
        .map(|i| if path >> i & 1 == 1 { 'U' } else { 'L' })
        .collect()
}

/// Builds the subdivision tree of `root` under `test`, level by level.
///
/// Each level is decided in parallel but kept in order, and the budget is applied to whole
/// levels, so the tree is the same for any number of threads. When splitting a level would
/// exceed the leaf budget, its undecided boxes become failed leaves instead.
pub fn build<const N: usize>(test: &dyn BoxTest<N>, root: BoxN<N>, budget: Budget) -> Tree<N> {
    use rayon::prelude::*;
    let max_depth = budget.max_depth.min(64);
    let mut levels: Vec<Vec<Node>> = Vec::new();
    let mut tree = Tree::default();
    let mut current = vec![Pending { bx: root, path: 0 }];
    let mut leaves_so_far: u64 = 0;
    let mut depth = 0u32;
    while !current.is_empty() {
        let decisions: Vec<Decision> = current
            .par_iter()
            .map(|p| test.decide(&p.bx, depth))
            .collect();
        tree.examined += current.len() as u64;
        let splits = decisions
            .iter()
            .filter(|d| matches!(d, Decision::Split(_)))
            .count() as u64;
        let settled = current.len() as u64 - splits;
        let over_budget = depth >= max_depth
            || leaves_so_far + settled + 2 * splits > budget.max_leaves
            || (budget.stop_at_first_failure && tree.failed > 0);
        let mut nodes = Vec::with_capacity(current.len());
        let mut next = Vec::new();
        for (p, d) in current.iter().zip(decisions) {
            let d = match d {
                Decision::Split(_) if budget.stop_at_first_failure && tree.failed > 0 => {
                    Decision::Fail {
                        violation: Violation {
                            inequality: NOT_EXAMINED.into(),
                            lhs: [f64::NAN; 2],
                            rhs: [f64::NAN; 2],
                        },
                        witness: None,
                    }
                }
                Decision::Split(_) if over_budget => test.decide(&p.bx, u32::MAX),
                d => d,
            };
            let mut fail = |violation: Violation, witness: Option<Witness>| {
                let code = if witness.is_some() {
                    LEAF_REFUTED
                } else {
                    LEAF_UNDECIDED
                };
                tree.record_failure(FailedLeaf {
                    path: path_string(p.path, depth),
                    bx: p.bx,
                    depth,
                    violation,
                    witness,
                });
                Node::Leaf(code)
            };
            let node = match d {
                Decision::Leaf(code) => Node::Leaf(code),
                Decision::Fail { violation, witness } => fail(violation, witness),
                Decision::Split(dim) => match p.bx.split(dim) {
                    Some((lower, upper)) => {
                        let child = next.len() as u32;
                        next.push(Pending {
                            bx: lower,
                            path: p.path,
                        });
                        next.push(Pending {
                            bx: upper,
                            path: p.path | 1 << depth,
                        });
                        Node::Split {
                            dim: dim as u8,
                            child,
                        }
                    }
                    None => fail(
                        Violation {
                            inequality: "box too small to split".into(),
                            lhs: [p.bx.lo[dim], p.bx.hi[dim]],
                            rhs: [p.bx.lo[dim], p.bx.hi[dim]],
                        },
                        None,
                    ),
                },
            };
            if !matches!(node, Node::Split { .. }) {
                leaves_so_far += 1;
            }
            nodes.push(node);
        }
        levels.push(nodes);
        current = next;
        depth += 1;
    }
    encode(&levels, &mut tree);
    tree.trim_failures();
    tree
}

/// Writes the levels in pre-order into `tree`.
fn encode<const N: usize>(levels: &[Vec<Node>], tree: &mut Tree<N>) {
    let mut code = String::new();
    let mut leaves = 0u64;
    let mut max_depth = 0u32;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((level, index)) = stack.pop() {
        match levels[level][index as usize] {
            Node::Leaf(c) => {
                code.push(c as char);
                leaves += 1;
                max_depth = max_depth.max(level as u32);
            }
            Node::Split { dim, child } => {
                code.push(char::from(b'0' + dim));
                stack.push((level + 1, child + 1));
                stack.push((level + 1, child));
            }
        }
    }
    tree.code = code;
    tree.leaves = leaves;
    tree.max_depth = max_depth;
}

/// Decodes a tree code back into its leaves (box and leaf code), in pre-order.
/// Returns `None` if the code is malformed or a split is invalid.
pub fn leaves<const N: usize>(root: BoxN<N>, code: &str) -> Option<Vec<(BoxN<N>, u8)>> {
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    let mut stack = vec![root];
    let mut i = 0;
    while let Some(b) = stack.pop() {
        let c = *bytes.get(i)?;
        i += 1;
        match c {
            b'0'..=b'9' if usize::from(c - b'0') < N => {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boxes::Box2;

    /// Proves boxes that avoid the point (0.3, 0.3) by at least their own width.
    struct AvoidPoint;
    impl BoxTest for AvoidPoint {
        fn decide(&self, b: &Box2, depth: u32) -> Decision {
            let far = b.lo[0] > 0.3 || b.hi[0] < 0.3 || b.lo[1] > 0.3 || b.hi[1] < 0.3;
            if far {
                Decision::Leaf(LEAF_BOUND)
            } else if depth >= 8 {
                Decision::Fail {
                    violation: Violation {
                        inequality: "x ≠ 0.3".into(),
                        lhs: [b.lo[0], b.hi[0]],
                        rhs: [0.3, 0.3],
                    },
                    witness: None,
                }
            } else {
                Decision::Split((depth % 2) as usize)
            }
        }
    }

    #[test]
    fn tree_round_trips_and_names_the_failing_box() {
        let root = Box2::new(0.0, 1.0, 0.0, 1.0);
        let t = build(
            &AvoidPoint,
            root,
            Budget {
                max_depth: 64,
                max_leaves: 1 << 20,
                stop_at_first_failure: false,
            },
        );
        assert!(!t.certified());
        assert_eq!(t.failures.len(), 1);
        let f = &t.failures[0];
        assert!(f.bx.lo[0] <= 0.3 && 0.3 <= f.bx.hi[0]);
        assert_eq!(f.path.len(), 8);
        let leaves = leaves(root, &t.code).unwrap();
        assert_eq!(leaves.len() as u64, t.leaves);
        let area: f64 = leaves
            .iter()
            .map(|(b, _)| (b.hi[0] - b.lo[0]) * (b.hi[1] - b.lo[1]))
            .sum();
        assert!((area - 1.0).abs() < 1e-12);
    }

    /// A three-dimensional test: proves boxes that avoid the origin.
    struct AwayFromOrigin;
    impl BoxTest<3> for AwayFromOrigin {
        fn decide(&self, b: &BoxN<3>, depth: u32) -> Decision {
            if (0..3).any(|d| b.lo[d] > 0.0 || b.hi[d] < 0.0) || b.lo.iter().all(|&l| l > 0.1) {
                Decision::Leaf(LEAF_BOUND)
            } else if depth >= 9 {
                Decision::Fail {
                    violation: Violation {
                        inequality: "box avoids 0".into(),
                        lhs: [b.lo[0], b.hi[0]],
                        rhs: [0.0, 0.0],
                    },
                    witness: None,
                }
            } else {
                Decision::Split(depth as usize % 3)
            }
        }
    }

    #[test]
    fn three_dimensional_leaves_cover_the_root_and_failures_are_named() {
        let root = BoxN {
            lo: [-1.0, -1.0, -1.0],
            hi: [1.0, 1.0, 1.0],
        };
        let budget = Budget {
            max_depth: 64,
            max_leaves: 1 << 20,
            stop_at_first_failure: false,
        };
        let t = build(&AwayFromOrigin, root, budget);
        assert!(!t.certified());
        assert!(t.code.contains('2'), "dimension 2 is split");
        let ls = leaves(root, &t.code).unwrap();
        assert_eq!(ls.len() as u64, t.leaves);
        let vol: f64 = ls
            .iter()
            .map(|(b, _)| (0..3).map(|d| b.hi[d] - b.lo[d]).product::<f64>())
            .sum();
        assert!((vol - 8.0).abs() < 1e-12);
        assert!(t.failures.iter().all(|f| f.path.len() == 9));
        assert_eq!(build(&AwayFromOrigin, root, budget).code, t.code);
        assert!(leaves::<2>(Box2::new(0.0, 1.0, 0.0, 1.0), &t.code).is_none());
    }

    #[test]
    fn malformed_codes_are_rejected() {
        let root = Box2::new(0.0, 1.0, 0.0, 1.0);
        assert!(leaves(root, "0b").is_none());
        assert!(leaves(root, "0bbb").is_none());
        assert!(leaves(root, "2").is_none());
        assert_eq!(leaves(root, "0b1bb").unwrap().len(), 3);
    }
}
