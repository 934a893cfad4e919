//! Puck-juggler certificates (`proofs/puck-certificate-format.md`): the
//! strict reader of the common schema (a wrong shape there is malformed, exit 2), the claim
//! order, a decoder of N-dimensional subdivision trees, and parallel leaf checking. The claims
//! themselves are in `claims.rs` (a wrong shape there is a rejection, exit 1), the model in
//! `model.rs`.

mod claims;
mod model;

use crate::tree::split_point;
use serde::Deserialize;
use serde_json::value::RawValue;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // informative fields are parsed (so typed) but not used
struct Certificate {
    format_version: u64,
    generator: String,
    model: Model,
    display_units: DisplayUnits,
    parameters: Parameters,
    outer_estimate: Option<Outer>,
    claims: Vec<Box<RawValue>>,
}

#[derive(Deserialize, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
struct Model {
    name: String,
    units: String,
    gravity: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DisplayUnits {
    gravity: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Parameters {
    alpha: f64,
    x: f64,
    h: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Outer {
    zdot_perturbation: f64,
    percent: f64,
    reason: String,
    informative: String,
}

/// The claims, in certificate order.
pub const CLAIMS: [&str; 5] =
    ["fixed-point", "jacobians", "controllability", "spectrum", "containment"];

/// What a valid puck certificate showed.
pub struct Checked {
    /// (α, x*, h).
    pub task: [f64; 3],
    /// Each claim's name and `None` if certified, else a note on what it still shows.
    pub claims: Vec<(String, Option<String>)>,
    /// Leaves re-proved (parameter-box and containment covers).
    pub proved: u64,
    /// For a certified controllability claim with a parameter box, what was re-proved over it
    /// ("controllability over α ∈ [0.05, 0.95], x* ∈ [2, 40], h ∈ [5, 100] (10324 parameter
    /// boxes re-proved)"), for the summary line.
    pub parameter_box: Option<String>,
}

/// Checks a puck certificate: `Err((true, …))` if it is malformed, `Err((false, …))` if it is
/// rejected.
pub fn check(bytes: &[u8]) -> Result<Checked, (bool, String)> {
    let c: Certificate = serde_json::from_slice(bytes)
        .map_err(|e| (true, format!("malformed puck certificate: {e}")))?;
    let reject = |e: String| (false, e);
    let model = Model { name: "puck".into(), units: "normalized".into(), gravity: 1.0 };
    ensure_or(c.model == model, format!(
            "model (name {:?}, units {:?}, gravity {}): this checker knows the puck in normalized units (gravity 1)",
            c.model.name, c.model.units, c.model.gravity
        ))
        .map_err(reject)?;
    let g = c.display_units.gravity;
    ensure_or(g.is_finite() && g > 0.0, format!("display_units gravity {g} is not positive"))
        .map_err(reject)?;
    let p = &c.parameters;
    let ok = 0.0 < p.alpha && p.alpha < 1.0 && p.x > 0.0 && p.h > 0.0;
    ensure_or(
        ok,
        format!(
            "parameters α = {}, x* = {}, h = {}: need 0 < α < 1, x* > 0, h > 0",
            p.alpha, p.x, p.h
        ),
    )
    .map_err(reject)?;
    #[derive(Deserialize)]
    struct Name {
        name: Option<serde_json::Value>,
    }
    let name = |r: &RawValue| {
        let n = serde_json::from_str::<Name>(r.get()).ok().and_then(|n| n.name);
        n.and_then(|n| n.as_str().map(String::from)).unwrap_or_else(|| "?".into())
    };
    let names: Vec<String> = c.claims.iter().map(|r| name(r)).collect();
    ensure_or(
        names == CLAIMS,
        format!("claims {names:?}: this checker knows exactly {CLAIMS:?}, in this order"),
    )
    .map_err(reject)?;
    let t = claims::Task::new(p.alpha, p.x, p.h);
    let mut proved = 0;
    let at = |i: usize| move |e: String| (false, format!("claim {:?}: {e}", CLAIMS[i]));
    let (spectrum, k) = claims::spectrum(&t, &c.claims[3]).map_err(at(3))?;
    let (fixed, krawczyk) = claims::fixed_point(&t, &c.claims[0], k.as_ref()).map_err(at(0))?;
    let jacobians = claims::jacobians(&t, &c.claims[1]).map_err(at(1))?;
    let (control, parameter_box) =
        claims::controllability(&t, &c.claims[2], &mut proved).map_err(at(2))?;
    let contain =
        claims::containment(&t, &c.claims[4], k.as_ref(), krawczyk, &mut proved).map_err(at(4))?;
    let notes = [fixed, jacobians, control, spectrum, contain];
    let claims = CLAIMS.iter().zip(notes).map(|(n, s)| (n.to_string(), s)).collect();
    Ok(Checked { task: [p.alpha, p.x, p.h], claims, proved, parameter_box })
}

fn ensure_or(ok: bool, e: String) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(e)
    }
}

/// Decodes the pre-order `code` of a tree over an N-dimensional `root` (a digit d < N splits
/// side d at `split_point`, then come the lower and the upper child; a lowercase letter is a
/// leaf), calling `leaf(box, letter, path)` for every leaf, path `L`/`U` per split. Iterative:
/// the stack holds one pending sibling per level, and a valid tree's depth is bounded by the
/// split rule (each split halves a finite side). Returns (leaves, greatest depth).
pub fn decode<const N: usize>(
    root: [[f64; 2]; N],
    code: &str,
    mut leaf: impl FnMut(&[[f64; 2]; N], u8, &str) -> Result<(), String>,
) -> Result<(u64, u32), String> {
    let bytes = code.as_bytes();
    let (mut leaves, mut depth_max, mut i) = (0u64, 0u32, 0usize);
    let mut stack = vec![(root, 0u32, b'L')];
    let mut path = String::new();
    while let Some((bx, depth, letter)) = stack.pop() {
        path.truncate(depth.saturating_sub(1) as usize);
        if depth > 0 {
            path.push(char::from(letter));
        }
        let c = *bytes
            .get(i)
            .ok_or_else(|| format!("tree code ends at character {i}, node {path:?} is open"))?;
        i += 1;
        match c {
            b'0'..=b'9' if usize::from(c - b'0') < N => {
                let d = usize::from(c - b'0');
                let s = split_point(bx[d][0], bx[d][1]).ok_or_else(|| {
                    format!(
                        "invalid split of side {d} at path {path:?}: {:?} has no split point",
                        bx[d]
                    )
                })?;
                let (mut lo, mut hi) = (bx, bx);
                lo[d][1] = s;
                hi[d][0] = s;
                stack.push((hi, depth + 1, b'U'));
                stack.push((lo, depth + 1, b'L'));
            }
            b'a'..=b'z' => {
                leaves += 1;
                depth_max = depth_max.max(depth);
                leaf(&bx, c, &path)?;
            }
            _ => {
                return Err(format!(
                    "tree code character {} is {:?}, not a split or a leaf",
                    i - 1,
                    char::from(c)
                ))
            }
        }
    }
    ensure_or(
        i == bytes.len(),
        format!("tree code has {} characters after the tree ends", bytes.len() - i),
    )?;
    Ok((leaves, depth_max))
}

/// Decodes the tree of `root` and proves every leaf by `check`, in parallel batches (so memory
/// does not grow with the tree); a letter must pass `letter_ok`. A failure names the leaf's
/// letter, path and box. Returns (leaves, greatest depth).
pub fn check_tree<const N: usize>(
    root: [[f64; 2]; N],
    code: &str,
    letter_ok: impl Fn(u8) -> bool,
    check: impl Fn(&[[f64; 2]; N], u8) -> Result<(), String> + Sync,
) -> Result<(u64, u32), String> {
    const BATCH: usize = 1 << 13;
    let mut batch: Vec<([[f64; 2]; N], u8)> = Vec::with_capacity(BATCH);
    let mut done = 0u64;
    let mut run = |batch: &mut Vec<([[f64; 2]; N], u8)>| {
        let first = par_first_err(batch, |(bx, c)| check(bx, *c));
        if let Some((j, e)) = first {
            let (bx, c) = batch[j];
            let path = path_of(root, code, done + j as u64);
            return Err(format!("leaf '{}' at path {path}, box {bx:?}: {e}", char::from(c)));
        }
        done += batch.len() as u64;
        batch.clear();
        Ok(())
    };
    let shape = decode(root, code, |bx, c, path| {
        ensure_or(
            letter_ok(c),
            format!("leaf {:?} at path {path} is not allowed here", char::from(c)),
        )?;
        batch.push((*bx, c));
        if batch.len() == BATCH {
            run(&mut batch)?;
        }
        Ok(())
    })?;
    run(&mut batch)?;
    Ok(shape)
}

/// The path of leaf `k` (in pre-order) of a tree that decodes.
fn path_of<const N: usize>(root: [[f64; 2]; N], code: &str, k: u64) -> String {
    let (mut i, mut found) = (0u64, String::new());
    let _ = decode(root, code, |_, _, path| {
        if i == k {
            found = path.to_string();
            return Err(String::new());
        }
        i += 1;
        Ok(())
    });
    found
}

/// Runs `f` on every item on all cores (at most 8 threads); the first failing item in order
/// and its error, if any.
fn par_first_err<T: Sync>(
    items: &[T],
    f: impl Fn(&T) -> Result<(), String> + Sync,
) -> Option<(usize, String)> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    let chunk = items.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .enumerate()
            .map(|(c, part)| {
                let f = &f;
                s.spawn(move || {
                    part.iter()
                        .enumerate()
                        .find_map(|(j, x)| f(x).err().map(|e| (c * chunk + j, e)))
                })
            })
            .collect();
        let results = handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Some((0, "a worker panicked".into()))));
        results.collect::<Vec<_>>().into_iter().flatten().next()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: [[f64; 2]; 3] = [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]];

    type Leaf = ([[f64; 2]; 3], u8, String);

    fn leaves(code: &str) -> Result<Vec<Leaf>, String> {
        let mut out = Vec::new();
        decode(UNIT, code, |b, c, p| {
            out.push((*b, c, p.to_string()));
            Ok(())
        })?;
        Ok(out)
    }

    #[test]
    fn trees_decode_into_boxes_that_cover_the_root() {
        let l = leaves("0a2bc").unwrap();
        assert_eq!(l.len(), 3);
        assert_eq!((l[0].0[0], l[0].2.as_str()), ([0.0, 0.5], "L"));
        assert_eq!(
            (l[2].0, l[2].1, l[2].2.as_str()),
            ([[0.5, 1.0], [0.0, 1.0], [0.5, 1.0]], b'c', "UU")
        );
        assert_eq!(decode(UNIT, "0a2bc", |_, _, _| Ok(())), Ok((3, 2)));
        for bad in ["", "0a", "0abc", "3ab", "0aB", "a ", "\u{e9}"] {
            assert!(leaves(bad).is_err(), "{bad:?}");
        }
        // A chain of splits towards a point runs out of doubles, whatever its length.
        let deep = "0".repeat(1100) + &"a".repeat(1101);
        assert!(leaves(&deep).unwrap_err().contains("no split point"));
    }

    #[test]
    fn a_failing_leaf_is_named_by_its_path_and_the_first_one_wins() {
        let code = "0".repeat(12) + &"a".repeat(6) + "b" + &"a".repeat(6);
        let e = check_tree(
            [[0.0, 1.0]],
            &code,
            |c| c == b'a' || c == b'b',
            |_, c| {
                if c == b'b' {
                    Err("no".into())
                } else {
                    Ok(())
                }
            },
        );
        let e = e.unwrap_err();
        assert_eq!(e, "leaf 'b' at path LLLLLLU, box [[0.0078125, 0.015625]]: no");
        let e = check_tree([[0.0, 1.0]], "0ab", |c| c == b'a', |_, _| Ok(())).unwrap_err();
        assert!(e.contains("'b' at path U is not allowed"), "{e}");
        let items: Vec<u32> = (0..1000).collect();
        let first =
            par_first_err(&items, |&i| if i % 300 == 299 { Err(i.to_string()) } else { Ok(()) });
        assert_eq!(first, Some((299, "299".into())));
    }
}
