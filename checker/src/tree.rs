//! Boxes, the split rule and the decoder of subdivision trees (`proofs/certificate-format.md`,
//! "Covers and trees"). The decoder is iterative: its stack holds at most one pending sibling
//! per level, and the depth of a valid tree is bounded by the split rule itself (each split of
//! a finite side halves it, each split of an unbounded side doubles its finite end), so no
//! input can make it recurse or allocate beyond the size of its code.

use crate::interval::I;

/// A closed box [lo0, hi0] × [lo1, hi1] of extended reals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bx {
    /// Lower corner (may hold −∞).
    pub lo: [f64; 2],
    /// Upper corner (may hold +∞).
    pub hi: [f64; 2],
}

impl Bx {
    /// The box side0 × side1, each side [lo, hi].
    pub fn new(side0: [f64; 2], side1: [f64; 2]) -> Bx {
        Bx { lo: [side0[0], side1[0]], hi: [side0[1], side1[1]] }
    }

    /// The box of a `[[lo0, hi0], [lo1, hi1]]` record.
    pub fn from_record(r: [[f64; 2]; 2]) -> Bx {
        Bx::new(r[0], r[1])
    }

    /// Whether each side is an interval of extended reals: no NaN, lo ≤ hi, lo ≠ +∞, hi ≠ −∞.
    pub fn is_valid(&self) -> bool {
        (0..2).all(|d| {
            self.lo[d] <= self.hi[d] && self.lo[d] < f64::INFINITY && self.hi[d] > f64::NEG_INFINITY
        })
    }

    /// Side d as an interval.
    pub fn side(&self, d: usize) -> I {
        I::new(self.lo[d], self.hi[d])
    }

    /// The two children of a split along d, or None if the split is invalid.
    pub fn split(&self, d: usize) -> Option<(Bx, Bx)> {
        let s = split_point(self.lo[d], self.hi[d])?;
        let (mut l, mut u) = (*self, *self);
        l.hi[d] = s;
        u.lo[d] = s;
        Some((l, u))
    }

    /// "[lo0, hi0] × [lo1, hi1]" with every endpoint in round-trip form.
    pub fn show(&self) -> String {
        format!("[{:?}, {:?}] × [{:?}, {:?}]", self.lo[0], self.hi[0], self.lo[1], self.hi[1])
    }
}

/// The split point of [a, b] (every operation binary64, round to nearest):
/// (a + b)/2 if both are finite, b − max(1, |b|) if a = −∞, a + max(1, |a|) if b = +∞, 0 if
/// both are infinite; valid only if a < s < b.
pub fn split_point(a: f64, b: f64) -> Option<f64> {
    let (ninf, pinf) = (f64::NEG_INFINITY, f64::INFINITY);
    let s = if a.is_finite() && b.is_finite() {
        (a + b) / 2.0
    } else if a == ninf && b.is_finite() {
        b - f64::max(1.0, b.abs())
    } else if a.is_finite() && b == pinf {
        a + f64::max(1.0, a.abs())
    } else if a == ninf && b == pinf {
        0.0
    } else {
        return None;
    };
    (a < s && s < b).then_some(s)
}

/// A node as the decoder meets it, in pre-order.
pub struct Node<'a> {
    /// Its box, derived from the root.
    pub bx: Bx,
    /// Its character: `0`/`1` for a split, a lowercase letter for a leaf.
    pub c: u8,
    /// Its path from the root: `L` lower child, `U` upper child.
    pub path: &'a [u8],
}

impl Node<'_> {
    /// Whether the node is a leaf.
    pub fn is_leaf(&self) -> bool {
        self.c.is_ascii_lowercase()
    }
}

/// What decoding found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Number of leaves.
    pub leaves: u64,
    /// Greatest leaf depth (the root alone has depth 0).
    pub max_depth: u32,
}

/// A path as text (the root is "(root)").
pub fn path_text(p: &[u8]) -> String {
    if p.is_empty() {
        "(root)".into()
    } else {
        String::from_utf8_lossy(p).into_owned()
    }
}

/// Decodes the pre-order `code` of a tree of `root`, calling `visit` on every node in order
/// (a split before its children). Fails on a character that is neither `0`/`1` nor a lowercase
/// letter, an invalid split, a code that ends before the tree does or goes on after it, or the
/// first error of `visit`.
pub fn decode(
    root: Bx,
    code: &str,
    mut visit: impl FnMut(&Node) -> Result<(), String>,
) -> Result<Shape, String> {
    let bytes = code.as_bytes();
    let mut shape = Shape { leaves: 0, max_depth: 0 };
    // Pending subtrees (box, depth, last path letter); `path` is the path of the node being read.
    let mut stack: Vec<(Bx, u32, u8)> = vec![(root, 0, b'L')];
    let mut path: Vec<u8> = Vec::new();
    let mut i = 0usize;
    while let Some((bx, depth, letter)) = stack.pop() {
        path.truncate(depth.saturating_sub(1) as usize);
        if depth > 0 {
            path.push(letter);
        }
        let Some(&c) = bytes.get(i) else {
            return Err(format!(
                "tree code ends at character {i} but node {} is still open",
                path_text(&path)
            ));
        };
        match c {
            b'0' | b'1' => {
                let d = usize::from(c - b'0');
                let (l, u) = bx.split(d).ok_or_else(|| {
                    format!(
                        "invalid split along dimension {d} at character {i} (path {}): side [{:?}, {:?}] has no split point",
                        path_text(&path), bx.lo[d], bx.hi[d]
                    )
                })?;
                stack.push((u, depth + 1, b'U'));
                stack.push((l, depth + 1, b'L'));
            }
            b'a'..=b'z' => {
                shape.leaves += 1;
                shape.max_depth = shape.max_depth.max(depth);
            }
            _ => {
                return Err(format!(
                    "tree code character {i} is {:?}, neither a split (0, 1) nor a leaf letter",
                    char::from(c)
                ))
            }
        }
        visit(&Node { bx, c, path: &path })?;
        i += 1;
    }
    if i != bytes.len() {
        return Err(format!(
            "tree code has {} characters after the tree ends at character {i}",
            bytes.len() - i
        ));
    }
    Ok(shape)
}

/// A node of a tree kept in memory.
#[derive(Clone, Copy, Debug)]
pub struct Kept {
    /// Its box.
    pub bx: Bx,
    /// Its character (split or letter).
    pub c: u8,
    /// The rank of an `a` leaf (0 otherwise).
    pub rank: u8,
    /// The index just past its subtree.
    end: usize,
}

/// A decoded tree kept for overlap searches: its nodes in pre-order, so that a split at i has
/// its lower child at i + 1 and its upper child where the lower child's subtree ends.
#[derive(Default)]
pub struct Tree(Vec<Kept>);

impl Tree {
    /// Appends the next node in pre-order.
    pub fn push(&mut self, bx: Bx, c: u8, rank: u8) {
        self.0.push(Kept { bx, c, rank, end: 0 });
    }

    /// Its number of nodes.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Its nodes.
    pub fn nodes(&self) -> &[Kept] {
        &self.0
    }

    /// Links the nodes once all are pushed (a backward pass: a subtree ends where its upper
    /// child's does).
    pub fn link(&mut self) {
        for i in (0..self.0.len()).rev() {
            let end = |j: usize| self.0.get(j).map_or(j, |n| n.end);
            self.0[i].end = if self.0[i].c.is_ascii_lowercase() { i + 1 } else { end(end(i + 1)) };
        }
    }

    /// Calls `hit` on every leaf whose closed box meets `q`, searching from the root with an
    /// explicit stack; every node visited spends one unit of `budget` (an error when it runs out).
    pub fn meeting(
        &self,
        q: &Bx,
        budget: &std::cell::Cell<u64>,
        mut hit: impl FnMut(&Kept) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let Some(n) = self.0.get(i) else { continue };
            let left =
                budget.get().checked_sub(1).ok_or("the overlap search exceeds its budget")?;
            budget.set(left);
            if !(0..2).all(|d| n.bx.lo[d] <= q.hi[d] && q.lo[d] <= n.bx.hi[d]) {
                continue;
            } else if n.c.is_ascii_lowercase() {
                hit(n)?;
            } else {
                stack.push(self.0.get(i + 1).map_or(usize::MAX, |l| l.end));
                stack.push(i + 1);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: f64 = f64::INFINITY;

    fn unit() -> Bx {
        Bx { lo: [0.0, 0.0], hi: [1.0, 1.0] }
    }

    fn leaves(code: &str) -> Result<Vec<(Bx, u8, String)>, String> {
        let mut out = Vec::new();
        decode(unit(), code, |l| {
            if l.is_leaf() {
                out.push((l.bx, l.c, path_text(l.path)));
            }
            Ok(())
        })?;
        Ok(out)
    }

    #[test]
    fn split_rule() {
        assert_eq!(split_point(0.0, 2.0), Some(1.0));
        assert_eq!(split_point(-INF, 1.0), Some(0.0));
        assert_eq!(split_point(-INF, 0.0), Some(-1.0));
        assert_eq!(split_point(-INF, -4.0), Some(-8.0));
        assert_eq!(split_point(3.0, INF), Some(6.0));
        assert_eq!(split_point(-0.5, INF), Some(0.5));
        assert_eq!(split_point(-INF, INF), Some(0.0));
        assert_eq!(split_point(1.0, 1.0), None);
        assert_eq!(split_point(1.0, f64::from_bits(1.0f64.to_bits() + 1)), None);
        assert_eq!(split_point(-INF, -f64::MAX), None);
        assert_eq!(split_point(f64::MAX / 1.5, f64::MAX), None, "(a + b)/2 overflows");
        assert_eq!(split_point(INF, INF), None);
        assert_eq!(split_point(f64::NAN, 1.0), None);
    }

    #[test]
    fn decoding_derives_boxes_and_paths() {
        let l = leaves("0b1ox").unwrap();
        assert_eq!(l.len(), 3);
        assert_eq!(l[0].0, Bx { lo: [0.0, 0.0], hi: [0.5, 1.0] });
        assert_eq!((l[1].0.lo, l[1].0.hi, l[1].1), ([0.5, 0.0], [1.0, 0.5], b'o'));
        assert_eq!((l[2].2.as_str(), l[2].1), ("UU", b'x'));
        assert_eq!(l[0].2, "L");
        let s = decode(unit(), "0b1ox", |_| Ok(())).unwrap();
        assert_eq!(s, Shape { leaves: 3, max_depth: 2 });
        assert_eq!(decode(unit(), "b", |_| Ok(())).unwrap(), Shape { leaves: 1, max_depth: 0 });
    }

    #[test]
    fn malformed_codes_are_rejected() {
        for bad in ["", "0", "0b", "0bbb", "2", "0bB", "b ", "1b0b", "\u{e9}"] {
            assert!(leaves(bad).is_err(), "{bad:?}");
        }
        // A chain of splits towards a point runs out of doubles, whatever its length.
        let deep = "0".repeat(2000) + &"b".repeat(2001);
        assert!(leaves(&deep).unwrap_err().contains("no split point"));
        let r = Bx { lo: [-INF, 0.0], hi: [INF, 1.0] };
        let unbounded = "0".repeat(5000);
        assert!(decode(r, &unbounded, |_| Ok(())).is_err());
    }

    #[test]
    fn kept_trees_find_the_leaves_a_box_meets() {
        let mut t = Tree::default();
        decode(unit(), "0b1ox", |n| {
            t.push(n.bx, n.c, 0);
            Ok(())
        })
        .unwrap();
        t.link();
        let hits = |q: Bx| {
            let mut out = Vec::new();
            let budget = std::cell::Cell::new(100);
            t.meeting(&q, &budget, |n| {
                out.push(n.c);
                Ok(())
            })
            .unwrap();
            out
        };
        let q = |a: f64, b: f64, c: f64, d: f64| Bx { lo: [a, c], hi: [b, d] };
        assert_eq!(hits(q(0.75, 0.8, 0.1, 0.2)), b"o");
        assert_eq!(hits(q(0.6, 0.7, 0.6, 0.7)), b"x");
        assert_eq!(hits(q(0.5, 0.5, 0.5, 0.5)), b"box", "closed boxes meet at a corner");
        assert_eq!(hits(q(0.0, 1.0, 0.0, 1.0)), b"box");
        assert!(hits(q(2.0, 3.0, 0.0, 1.0)).is_empty());
        let budget = std::cell::Cell::new(3);
        let e = t.meeting(&unit(), &budget, |_| Ok(()));
        assert!(e.unwrap_err().contains("budget"));
    }

    #[test]
    fn visitor_errors_stop_decoding() {
        let e = decode(unit(), "0bo", |l| if l.c == b'o' { Err("no".into()) } else { Ok(()) });
        assert_eq!(e, Err("no".into()));
    }

    #[test]
    fn validity_of_boxes() {
        assert!(unit().is_valid());
        assert!(Bx { lo: [-INF, 0.0], hi: [INF, 0.0] }.is_valid());
        assert!(!Bx { lo: [INF, 0.0], hi: [INF, 1.0] }.is_valid());
        assert!(!Bx { lo: [0.0, 0.0], hi: [-INF, 1.0] }.is_valid());
        assert!(!Bx { lo: [1.0, 0.0], hi: [0.0, 1.0] }.is_valid());
        assert!(!Bx { lo: [f64::NAN, 0.0], hi: [1.0, 1.0] }.is_valid());
    }
}
