//! The claims: a dispatch on the claim name to one module per claim, and the checks every claim
//! shares (α tiling, statuses, cover layout, tree decoding, leaf counts, letters).
//!
//! A claim module says which covers a tile must have (chart and proof letters of each) and,
//! for one α tile, how to prove a leaf with a given letter (`TileRules`). A new claim
//! (`attraction`, subharmonic counterexamples, puck claims) is a new module and one line in
//! `kind`.

pub mod contraction;
pub mod energy_loss;
pub mod invariance;

use crate::format::{box_numbers, Claim, Status, Tile, Witness};
use crate::interval::{show, I};
use crate::model::closed;
use crate::num::Num;
use crate::tree::{decode, path_text, Bx};
use crate::Stats;
use serde_json::Value;

/// Most counterexamples a failed tile may list.
const MAX_COUNTEREXAMPLES: usize = 16;

/// How many times a leaf that fails its rule is halved (per piece) before it is rejected.
const REFINE_DEPTH: u32 = 6;

/// A chart of 𝒜 (`proofs/certificate-format.md`, "Charts").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chart {
    /// (τ, v) ∈ [0, 2] × [−∞, 1], β̄ = τ(1 − v): β1, f̄ = f̄1.
    Impact,
    /// (σ, v) ∈ [0, ∞] × [−∞, 1], β̄ = σ + 2(1 − v): β2, f̄ = F^T.
    Flight,
    /// (β̄, v) ∈ [0, ∞] × [1, ∞]: β2, f̄ = F^T.
    Rising,
    /// (β̄, v), any box.
    Sampled,
}

impl Chart {
    /// The name in certificates.
    pub fn name(self) -> &'static str {
        match self {
            Chart::Impact => "impact",
            Chart::Flight => "flight",
            Chart::Rising => "rising",
            Chart::Sampled => "sampled",
        }
    }

    /// The full box of the chart (none for `sampled`).
    pub fn full_box(self) -> Option<Bx> {
        let inf = f64::INFINITY;
        let b = |lo0, hi0, lo1, hi1| {
            Some(Bx {
                lo: [lo0, lo1],
                hi: [hi0, hi1],
            })
        };
        match self {
            Chart::Impact => b(0.0, 2.0, -inf, 1.0),
            Chart::Flight => b(0.0, inf, -inf, 1.0),
            Chart::Rising => b(0.0, inf, 1.0, inf),
            Chart::Sampled => None,
        }
    }
}

/// The leaf rules of one claim on one α tile.
pub trait TileRules {
    /// Checks what a certified tile needs of the root of cover `k` beyond the layout.
    fn root(&self, _k: usize, _root: &Bx) -> Result<(), String> {
        Ok(())
    }
    /// Proves leaf `b` of cover `k` by the rule of `letter`, or names the failed inequality.
    fn leaf(&self, k: usize, letter: u8, b: &Bx) -> Result<(), String>;
    /// Checks a witness listed in a failed tile (claims without witnesses: none to check).
    fn witness(&self, _chart: Chart, _w: &Witness) -> Result<(), String> {
        Ok(())
    }
}

/// One claim.
pub trait ClaimKind {
    /// The covers every tile has, in order: chart and the letters that may prove a leaf.
    fn covers(&self) -> &'static [(Chart, &'static [u8])];
    /// The rules of the tile `alpha`; `certified` says whether the tile claims anything (a
    /// failed tile's parameters are only parsed).
    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&Value>,
        certified: bool,
    ) -> Result<Box<dyn TileRules>, String>;
}

/// The claim named `name` with its settings; an unknown name is rejected, never skipped.
pub fn kind(name: &str, settings: &Value) -> Result<Box<dyn ClaimKind>, String> {
    match name {
        "energy-loss" => energy_loss::new(settings),
        "invariance" => invariance::new(settings),
        "contraction" => contraction::new(settings),
        _ => {
            Err("unknown claim (this checker knows energy-loss, invariance and contraction)".into())
        }
    }
}

/// Parses settings or parameters into a strict record.
pub fn strict<T: serde::de::DeserializeOwned>(what: &str, v: &Value) -> Result<T, String> {
    serde_json::from_value(v.clone()).map_err(|e| format!("{what} {v}: {e}"))
}

/// Constants of a tile shared by the claims: α, E_c(α), s = √(2(1 + α)).
pub struct Consts {
    /// The tile.
    pub a: I,
    /// E_c over the tile.
    pub ec: I,
    /// √(2(1 + α)) over the tile.
    pub s: I,
}

impl Consts {
    /// The constants of α ∈ `a`.
    pub fn new(a: &I) -> Consts {
        let s = (I::int(2) * (I::int(1) + a.clone())).sqrt();
        Consts {
            a: a.clone(),
            ec: closed::energy_cap(a.clone()),
            s,
        }
    }
}

/// `Err("<inequality> fails: lhs ∈ …, rhs ∈ …")` unless `ok`.
pub fn need(ok: bool, inequality: &str, lhs: &I, rhs: &I) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{inequality} fails: lhs ∈ {}, rhs ∈ {}",
            show(lhs),
            show(rhs)
        ))
    }
}

/// Checks a claim over `range` (already known to be a valid α range).
pub fn check_claim(claim: &Claim, range: [f64; 2], stats: &mut Stats) -> Result<(), String> {
    let kind = kind(&claim.name, &claim.settings)?;
    let tiles = &claim.tiles;
    let (first, last) = match (tiles.first(), tiles.last()) {
        (Some(f), Some(l)) => (f, l),
        _ => return Err("no tiles".into()),
    };
    ensure!(
        first.alpha[0] == range[0] && last.alpha[1] == range[1],
        "tiles cover [{:?}, {:?}], not alpha_range {range:?}",
        first.alpha[0],
        last.alpha[1]
    );
    let point_range = range[0] == range[1];
    let mut merged: Vec<[f64; 2]> = Vec::new();
    let mut previous: Option<(&Tile, bool)> = None;
    for t in tiles {
        let [lo, hi] = t.alpha;
        let at = || format!("tile α ∈ [{lo:?}, {hi:?}]");
        let lo_ok = lo < hi || (point_range && lo == hi);
        ensure!(lo_ok, "{}: lo < hi unless alpha_range is a point", at());
        let end = previous.map_or(lo, |(p, _)| p.alpha[1]);
        ensure!(
            end == lo,
            "{}: does not start where the previous tile ends ({end:?})",
            at()
        );
        check_tile(kind.as_ref(), t, stats).map_err(|e| format!("{}: {e}", at()))?;
        let certified = t.status == Status::Certified;
        match (certified, previous) {
            (true, Some((_, true))) => {
                if let Some(m) = merged.last_mut() {
                    m[1] = hi;
                }
            }
            (true, _) => merged.push([lo, hi]),
            _ => {}
        }
        previous = Some((t, certified));
    }
    let all = tiles.iter().all(|t| t.status == Status::Certified);
    ensure!(
        (claim.status == Status::Certified) == all,
        "status is {:?} but {} of its tiles are certified",
        claim.status,
        if all { "all" } else { "not all" }
    );
    ensure!(
        claim.alpha_certified == merged,
        "alpha_certified is {:?}, the certified tiles give {merged:?}",
        claim.alpha_certified
    );
    Ok(())
}

/// Checks one tile: layout, roots, trees, letters and counts; re-proves every leaf of a
/// certified tile; checks the witnesses of a failed one.
fn check_tile(kind: &dyn ClaimKind, t: &Tile, stats: &mut Stats) -> Result<(), String> {
    let certified = t.status == Status::Certified;
    let alpha = I::new(t.alpha[0], t.alpha[1]);
    let rules = kind.tile(&alpha, t.parameters.as_ref(), certified)?;
    let layout = kind.covers();
    let n = t.covers.len();
    ensure!(
        n == layout.len(),
        "{n} covers, the claim needs {}",
        layout.len()
    );
    let mut failed_leaves = 0u64;
    for (k, (cover, &(chart, letters))) in t.covers.iter().zip(layout).enumerate() {
        let at = format!("cover {k} ({})", chart.name());
        ensure!(
            cover.chart == chart.name(),
            "{at}: chart is {:?}",
            cover.chart
        );
        ensure!(
            cover.ranks.is_none(),
            "{at}: ranks belong to attraction covers"
        );
        let root = Bx::from_record(box_numbers(&cover.root));
        ensure!(root.is_valid(), "{at}: root {} is not a box", root.show());
        if let Some(full) = chart.full_box() {
            let (r, f) = (root.show(), full.show());
            ensure!(root == full, "{at}: root {r} is not the full chart {f}");
        }
        if certified {
            rules
                .root(k, &root)
                .map_err(|e| format!("{at}: root {}: {e}", root.show()))?;
        }
        let shape = decode(root, &cover.tree, |leaf| {
            let l = leaf.letter;
            stats.decoded += 1;
            let here = || {
                format!(
                    "leaf '{}' at path {}, box {}",
                    char::from(l),
                    path_text(leaf.path),
                    leaf.bx.show()
                )
            };
            if l == b'x' || l == b'r' {
                failed_leaves += 1;
                return if certified {
                    Err(format!("{}: unproved leaf in a certified tile", here()))
                } else {
                    Ok(())
                };
            }
            ensure!(
                letters.contains(&l),
                "{}: letter not valid for this claim and chart",
                here()
            );
            if certified {
                prove(rules.as_ref(), k, l, &leaf.bx, stats)
                    .map_err(|e| format!("{}: {e}", here()))?;
            }
            Ok(())
        })
        .map_err(|e| format!("{at}: {e}"))?;
        ensure!(
            (shape.leaves, shape.max_depth) == (cover.leaves, cover.max_depth),
            "{at}: the tree has {} leaves and depth {}, the cover says {} and {}",
            shape.leaves,
            shape.max_depth,
            cover.leaves,
            cover.max_depth
        );
    }
    let listed = t.failed_leaves;
    ensure!(
        listed == failed_leaves,
        "failed_leaves is {listed}, the trees have {failed_leaves} x/r leaves"
    );
    if certified {
        let none = t.tile_failures.is_empty() && t.counterexamples.is_empty();
        ensure!(none, "a certified tile lists failures");
        return Ok(());
    }
    let n = t.counterexamples.len();
    ensure!(
        n <= MAX_COUNTEREXAMPLES,
        "{n} counterexamples (at most {MAX_COUNTEREXAMPLES})"
    );
    for (i, ce) in t.counterexamples.iter().enumerate() {
        let at = format!("counterexample {i} (path {})", ce.path);
        let chart = layout.iter().map(|c| c.0).find(|c| c.name() == ce.chart);
        let chart = chart.ok_or_else(|| format!("{at}: chart {:?} has no cover", ce.chart))?;
        let bx = Bx::from_record(box_numbers(&ce.box_chart));
        let path_ok = ce.path.bytes().all(|c| c == b'L' || c == b'U');
        ensure!(
            ce.alpha == t.alpha && bx.is_valid() && path_ok,
            "{at}: not a box of this tile"
        );
        if let Some(w) = &ce.witness {
            let inside = (0..2).all(|d| bx.lo[d] <= w.point[d] && w.point[d] <= bx.hi[d]);
            let ok = inside
                && w.point.iter().all(|x| x.is_finite())
                && t.alpha[0] <= w.alpha
                && w.alpha <= t.alpha[1];
            ensure!(
                ok,
                "{at}: witness {:?} at α = {:?} is not in the box and tile",
                w.point,
                w.alpha
            );
            rules
                .witness(chart, w)
                .map_err(|e| format!("{at}: witness {:?} at α = {:?}: {e}", w.point, w.alpha))?;
            stats.witnesses += 1;
        }
    }
    Ok(())
}

/// Proves a leaf by its rule; if the rule fails on the whole box, the box is halved (by the
/// split rule, alternating sides) up to `REFINE_DEPTH` times and every piece must satisfy the
/// same rule. Each rule is a statement about every point of the box it is given, so pieces
/// that cover the leaf prove it.
fn prove(
    rules: &dyn TileRules,
    k: usize,
    letter: u8,
    b: &Bx,
    stats: &mut Stats,
) -> Result<(), String> {
    stats.proved += 1;
    let Err(first) = rules.leaf(k, letter, b) else {
        return Ok(());
    };
    let mut pending = vec![(*b, 0u32)];
    while let Some((p, depth)) = pending.pop() {
        if depth > 0 && rules.leaf(k, letter, &p).is_ok() {
            continue;
        }
        let d = (depth % 2) as usize;
        let halves = p.split(d).or_else(|| p.split(1 - d));
        match halves {
            Some((l, u)) if depth < REFINE_DEPTH => {
                pending.push((u, depth + 1));
                pending.push((l, depth + 1));
            }
            _ => return Err(first),
        }
    }
    stats.refined += 1;
    Ok(())
}

/// The smallest of several upper bounds (the empty ones are ignored; all empty gives ∅).
pub fn min_upper(xs: &[I]) -> I {
    xs.iter()
        .filter_map(|x| x.sup().cloned())
        .reduce(|m, s| m.min(&s))
        .map(I::point)
        .unwrap_or(I::EMPTY)
}

/// A point interval of an f64.
pub fn pt(x: f64) -> I {
    I::new(x, x)
}
