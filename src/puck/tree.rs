//! Subdivision trees of N-dimensional boxes (N = 3 for parameter boxes (α, x*, h), N = 4 for the
//! state-offset boxes of the containment claim), with the split rule of `crate::boxes` applied
//! to one side at a time.
//!
//! Encoding (`proofs/puck-certificate-format.md`): pre-order, one ASCII byte per node; a digit
//! `d` (0 ≤ d < N) splits side d of the node's box at the split point of `boxes::split_point`
//! and is followed by the code of the lower child, then of the upper child; a lowercase letter is
//! a leaf and names how it was decided. The tree is built level by level, each level decided in
//! parallel and kept in order, so it does not depend on the number of threads.

use crate::boxes::split_point;
use crate::interval::{iv, I};
use crate::subdivision::Violation;

/// A closed box [lo₀, hi₀] × … × [lo_{N−1}, hi_{N−1}].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxN<const N: usize> {
    /// Lower corner.
    pub lo: [f64; N],
    /// Upper corner.
    pub hi: [f64; N],
}

impl<const N: usize> BoxN<N> {
    /// Side `d` as an interval.
    pub fn side(&self, d: usize) -> I {
        iv(self.lo[d], self.hi[d])
    }

    /// Every side as an interval.
    pub fn sides(&self) -> [I; N] {
        std::array::from_fn(|d| self.side(d))
    }

    /// The two children of a split of side `d`, if a split point exists.
    pub fn split(&self, d: usize) -> Option<(Self, Self)> {
        let s = split_point(self.lo[d], self.hi[d])?;
        let (mut l, mut u) = (*self, *self);
        l.hi[d] = s;
        u.lo[d] = s;
        Some((l, u))
    }

    /// The midpoint.
    pub fn centre(&self) -> [f64; N] {
        std::array::from_fn(|d| split_point(self.lo[d], self.hi[d]).unwrap_or(self.lo[d]))
    }
}

/// What a box test concluded.
#[derive(Clone, Debug)]
pub enum Decision {
    /// Decided; the byte is the leaf letter.
    Leaf(u8),
    /// Split this side.
    Split(usize),
    /// Not proved and not to be split (or the budget is exhausted).
    Fail(Violation),
}

/// A per-box decision procedure; `depth == u32::MAX` asks for a final decision (no split).
pub trait Test<const N: usize>: Sync {
    /// Decides a box.
    fn decide(&self, b: &BoxN<N>, depth: u32) -> Decision;
}

/// A leaf that was not proved.
#[derive(Clone, Debug)]
pub struct Failed<const N: usize> {
    /// `L`/`U` per split from the root.
    pub path: String,
    /// The box.
    pub bx: BoxN<N>,
    /// Why it failed.
    pub violation: Violation,
}

/// A built tree.
#[derive(Clone, Debug)]
pub struct TreeN<const N: usize> {
    /// Pre-order code.
    pub code: String,
    /// Number of leaves.
    pub leaves: u64,
    /// Greatest leaf depth.
    pub max_depth: u32,
    /// Unproved leaves, shallowest first, then in path order.
    pub failures: Vec<Failed<N>>,
}

impl<const N: usize> TreeN<N> {
    /// Whether every leaf was proved.
    pub fn certified(&self) -> bool {
        self.failures.is_empty()
    }
}

#[derive(Clone, Copy)]
enum Node {
    Leaf(u8),
    Split { dim: u8, child: u32 },
}

/// Builds the tree of `root` under `test`, with at most `max_depth` splits to a leaf and at most
/// `max_leaves` leaves; boxes left undecided by the budget fail.
pub fn build<const N: usize>(
    test: &dyn Test<N>,
    root: BoxN<N>,
    max_depth: u32,
    max_leaves: u64,
) -> TreeN<N> {
    use rayon::prelude::*;
    let mut levels: Vec<Vec<Node>> = Vec::new();
    let mut failures = Vec::new();
    let mut current: Vec<(BoxN<N>, String)> = vec![(root, String::new())];
    let mut leaves = 0u64;
    let mut depth = 0u32;
    while !current.is_empty() {
        let decisions: Vec<Decision> = current
            .par_iter()
            .map(|(b, _)| test.decide(b, depth))
            .collect();
        let splits = decisions
            .iter()
            .filter(|d| matches!(d, Decision::Split(_)))
            .count() as u64;
        let settled = current.len() as u64 - splits;
        let over = depth >= max_depth.min(64) || leaves + settled + 2 * splits > max_leaves;
        let finals: Vec<Decision> = current
            .par_iter()
            .zip(decisions)
            .map(|((b, _), d)| match d {
                Decision::Split(_) if over => test.decide(b, u32::MAX),
                d => d,
            })
            .collect();
        let mut nodes = Vec::with_capacity(current.len());
        let mut next = Vec::new();
        for ((b, path), d) in current.iter().zip(finals) {
            let mut fail = |violation: Violation| {
                failures.push(Failed {
                    path: path.clone(),
                    bx: *b,
                    violation,
                });
                Node::Leaf(b'x')
            };
            let node = match d {
                Decision::Leaf(c) => Node::Leaf(c),
                Decision::Fail(v) => fail(v),
                Decision::Split(dim) => match b.split(dim) {
                    Some((l, u)) => {
                        let child = next.len() as u32;
                        next.push((l, format!("{path}L")));
                        next.push((u, format!("{path}U")));
                        Node::Split {
                            dim: dim as u8,
                            child,
                        }
                    }
                    None => fail(Violation {
                        inequality: "box too small to split".into(),
                        lhs: [b.lo[dim], b.hi[dim]],
                        rhs: [b.lo[dim], b.hi[dim]],
                    }),
                },
            };
            if matches!(node, Node::Leaf(_)) {
                leaves += 1;
            }
            nodes.push(node);
        }
        levels.push(nodes);
        current = next;
        depth += 1;
    }
    let mut code = String::new();
    let mut max_d = 0u32;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((level, index)) = stack.pop() {
        match levels[level][index as usize] {
            Node::Leaf(c) => {
                code.push(c as char);
                max_d = max_d.max(level as u32);
            }
            Node::Split { dim, child } => {
                code.push((b'0' + dim) as char);
                stack.push((level + 1, child + 1));
                stack.push((level + 1, child));
            }
        }
    }
    TreeN {
        code,
        leaves,
        max_depth: max_d,
        failures,
    }
}

/// Decodes a tree code into its leaves (box, letter) in pre-order; `None` if malformed.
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

    struct AwayFromOrigin;
    impl Test<3> for AwayFromOrigin {
        fn decide(&self, b: &BoxN<3>, depth: u32) -> Decision {
            if (0..3).any(|d| b.lo[d] > 0.0 || b.hi[d] < 0.0) || b.lo.iter().all(|&l| l > 0.1) {
                Decision::Leaf(b'b')
            } else if depth >= 9 {
                Decision::Fail(Violation {
                    inequality: "box avoids 0".into(),
                    lhs: [b.lo[0], b.hi[0]],
                    rhs: [0.0, 0.0],
                })
            } else {
                Decision::Split(depth as usize % 3)
            }
        }
    }

    #[test]
    fn leaves_cover_the_root_and_failures_are_named() {
        let root = BoxN {
            lo: [-1.0, -1.0, -1.0],
            hi: [1.0, 1.0, 1.0],
        };
        let t = build(&AwayFromOrigin, root, 64, 1 << 20);
        assert!(!t.certified());
        let ls = leaves(root, &t.code).unwrap();
        assert_eq!(ls.len() as u64, t.leaves);
        let vol: f64 = ls
            .iter()
            .map(|(b, _)| (0..3).map(|d| b.hi[d] - b.lo[d]).product::<f64>())
            .sum();
        assert!((vol - 8.0).abs() < 1e-12);
        assert!(t.failures.iter().all(|f| f.path.len() == 9));
        let one = build(&AwayFromOrigin, root, 64, 1 << 20);
        assert_eq!(one.code, t.code);
    }
}
