//! Boxes, the split rule and subdivision trees (`certificate-format.md`, "Numbers and boxes"):
//! a tree code is decoded iteratively from its root box, every split re-derived by the split
//! rule and refused unless a < s < b, so the leaves exactly cover the root; a code that ends
//! early, goes on after the tree, splits a dimension the box does not have or uses a letter the
//! claim does not know is refused. Decoded trees are kept to find the leaves a box meets.

/// A box: one closed side [lo, hi] per dimension.
pub type Bx = Vec<[f64; 2]>;

/// The split point of [a, b] (binary64, round to nearest), if the split is valid.
pub fn split_point(a: f64, b: f64) -> Option<f64> {
    let s = match (a.is_finite(), b.is_finite()) {
        (true, true) => (a + b) / 2.0,
        (false, true) if a == f64::NEG_INFINITY => b - f64::max(1.0, b.abs()),
        (true, false) if b == f64::INFINITY => a + f64::max(1.0, a.abs()),
        (false, false) if a == f64::NEG_INFINITY && b == f64::INFINITY => 0.0,
        _ => return None,
    };
    (a < s && s < b).then_some(s)
}

/// The two halves of `bx` split along `d`.
pub fn split(bx: &Bx, d: usize) -> Option<(Bx, Bx)> {
    let side = bx.get(d)?;
    let s = split_point(side[0], side[1])?;
    let (mut l, mut u) = (bx.clone(), bx.clone());
    l[d][1] = s;
    u[d][0] = s;
    Some((l, u))
}

/// A box as text, its ends rounded inward to 17 digits (what is shown lies in the box).
pub fn show(bx: &[[f64; 2]]) -> String {
    let end = |x: f64, up: bool| crate::num::decimal64(x, up, 17);
    let s: Vec<String> = bx.iter().map(|[a, b]| format!("[{}, {}]", end(*a, true), end(*b, false))).collect();
    s.join(" × ")
}

/// A leaf of a decoded tree: its box, letter, rank (of an `a` leaf) and path (`L`/`U` per split).
#[derive(Clone, Debug)]
pub struct Node {
    pub bx: Bx,
    pub c: u8,
    pub rank: u32,
    pub path: String,
}

/// A decoded tree: its leaves in pre-order.
#[derive(Clone, Debug, Default)]
pub struct Tree(pub Vec<Node>);

/// Most characters a tree code may have.
pub const MAX_NODES: usize = 1 << 24;

/// Decodes `code` from `root`, with leaf letters among `letters`.
pub fn decode(root: &Bx, code: &str, letters: &str) -> Result<Tree, String> {
    let (bytes, mut leaves, mut stack) = (code.as_bytes(), Vec::new(), vec![(root.clone(), String::new())]);
    ensure!(bytes.len() <= MAX_NODES, "tree code too long");
    for i in 0.. {
        let Some((bx, path)) = stack.pop() else {
            ensure!(i == bytes.len(), "tree code has {} characters after the tree ends", bytes.len() - i);
            return Ok(Tree(leaves));
        };
        let c = *bytes.get(i).ok_or(format!("tree code ends at character {i}, node {} still open", pathname(&path)))?;
        if c.is_ascii_digit() {
            let (d, side) = (usize::from(c - b'0'), bx.get(usize::from(c - b'0')).copied().unwrap_or([f64::NAN; 2]));
            let (l, u) = split(&bx, d).ok_or(format!(
                "invalid split along dimension {d} at character {i} (path {}): side {side:?}",
                pathname(&path)
            ))?;
            stack.extend([(u, format!("{path}U")), (l, format!("{path}L"))]);
        } else {
            let ok = c.is_ascii_lowercase() && letters.as_bytes().contains(&c);
            ensure!(
                ok,
                "tree code character {i} is {:?}, neither a split nor a leaf letter of {letters:?}",
                char::from(c)
            );
            leaves.push(Node { bx, c, rank: 0, path });
        }
    }
    unreachable!()
}

/// A path as text.
pub fn pathname(p: &str) -> &str {
    if p.is_empty() {
        "(root)"
    } else {
        p
    }
}

/// Whether closed boxes meet.
pub fn meets(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x[0] <= y[1] && y[0] <= x[1])
}

impl Tree {
    pub fn leaves(&self) -> impl Iterator<Item = &Node> {
        self.0.iter()
    }
    /// Gives the `a` leaves their ranks (one base-62 digit each, in order).
    pub fn rank(&mut self, ranks: &str) -> Result<(), String> {
        let (mut digits, b62) = (ranks.chars(), "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz");
        for n in self.0.iter_mut().filter(|n| n.c == b'a') {
            let d = digits.next().ok_or("fewer ranks than a leaves")?;
            n.rank = b62.find(d).ok_or(format!("rank {d:?} is not a base-62 digit"))? as u32;
        }
        digits.next().map_or(Ok(()), |_| Err("more ranks than a leaves".into()))
    }
    /// Calls `hit` on every leaf that meets `q`.
    pub fn meeting(&self, q: &[[f64; 2]], hit: &mut impl FnMut(&Node) -> Result<(), String>) -> Result<(), String> {
        self.0.iter().filter(|n| meets(&n.bx, q)).try_for_each(hit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const INF: f64 = f64::INFINITY;

    #[test]
    fn the_split_rule() {
        assert_eq!(split_point(0.0, 2.0), Some(1.0));
        assert_eq!(split_point(-INF, 1.0), Some(0.0));
        assert_eq!(split_point(-INF, -4.0), Some(-8.0));
        assert_eq!(split_point(-0.5, INF), Some(0.5));
        assert_eq!(split_point(3.0, INF), Some(6.0));
        assert_eq!(split_point(-INF, INF), Some(0.0));
        assert_eq!(split_point(1.0, 1.0), None);
        assert_eq!(split_point(1.0, f64::from_bits(1f64.to_bits() + 1)), None);
        assert_eq!(split_point(-INF, -f64::MAX), None);
        assert_eq!(split_point(f64::MAX / 1.5, f64::MAX), None);
        assert_eq!(split_point(f64::NAN, 1.0), None);
    }

    #[test]
    fn decoding_and_coverage() {
        let root: Bx = vec![[0.0, 1.0], [-INF, INF]];
        let t = decode(&root, "0b1ox", "box").unwrap();
        let l: Vec<&Node> = t.leaves().collect();
        assert_eq!(l.len(), 3);
        assert_eq!(l[0].bx, vec![[0.0, 0.5], [-INF, INF]]);
        assert_eq!((l[1].bx.clone(), l[1].path.as_str()), (vec![[0.5, 1.0], [-INF, 0.0]], "UL"));
        assert_eq!(l[2].bx, vec![[0.5, 1.0], [0.0, INF]]);
        // The leaves' volume (per finite side) adds up: they tile the root.
        for bad in ["", "0", "0b", "0bbb", "2bb", "0bB", "b ", "0bq", "\u{e9}"] {
            assert!(decode(&root, bad, "box").is_err(), "{bad:?}");
        }
        assert!(decode(&root, "0bbx", "box").unwrap_err().contains("after the tree"));
        assert!(decode(&vec![[1.0, 1.0]], "0bb", "b").unwrap_err().contains("invalid split"));
        // Unbounded sides split outward until binary64 runs out.
        assert!(decode(&vec![[0.0, INF]], &"0b".repeat(1100), "b").is_err());
        let deep = "0".repeat(3000) + &"b".repeat(3001);
        assert!(decode(&vec![[0.0, 1.0]], &deep, "b").unwrap_err().contains("invalid split"));
    }

    #[test]
    fn meeting_leaves_and_ranks() {
        let mut t = decode(&vec![[0.0, 1.0], [0.0, 1.0]], "0a1ka", "ak").unwrap();
        t.rank("1Z").unwrap();
        assert!(t.clone().rank("1").is_err() && t.clone().rank("123").is_err() && t.clone().rank("1!").is_err());
        let hits = |q: Bx| {
            let mut out = Vec::new();
            t.meeting(&q, &mut |n| {
                out.push((n.c, n.rank));
                Ok(())
            })
            .unwrap();
            out
        };
        assert_eq!(hits(vec![[0.75, 0.8], [0.6, 0.7]]), [(b'a', 35)]);
        assert_eq!(hits(vec![[0.5, 0.5], [0.5, 0.5]]), [(b'a', 1), (b'k', 0), (b'a', 35)]);
        assert!(hits(vec![[2.0, 3.0], [0.0, 1.0]]).is_empty());
    }
}
