//! The claims: a dispatch on the claim name to one module per claim, and the checks every claim
//! shares (α tiling, statuses, cover layout, tree decoding, leaf counts, letters).
//!
//! A claim module says which covers a tile must have (chart, proof letters, ranks) and, for
//! one α tile, how to prove a leaf with a given letter (`TileRules`). A new claim (puck claims)
//! is a new module and one line in `kind`.

pub mod attraction;
pub mod contraction;
pub mod energy_loss;
pub mod invariance;
pub mod periodic_orbit;

use crate::format::{box_numbers, Claim, Cover, Status, Tile, Witness};
use crate::interval::{show, I};
use crate::model::closed;
use crate::num::Num;
use crate::tree::{decode, path_text, Bx, Node, Tree};
use crate::{ClaimSummary, Stats};
use serde_json::value::RawValue;

/// Most counterexamples a failed tile may list.
const MAX_COUNTEREXAMPLES: usize = 16;

/// How many times a leaf that fails its rule is halved (per piece) before it is rejected.
const REFINE_DEPTH: u32 = 6;

/// Most nodes of the ranked covers of one tile kept in memory (40 bytes each).
const MAX_KEPT: usize = 1 << 21;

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
        match self {
            Chart::Impact => Some(Bx::new([0.0, 2.0], [-inf, 1.0])),
            Chart::Flight => Some(Bx::new([0.0, inf], [-inf, 1.0])),
            Chart::Rising => Some(Bx::new([0.0, inf], [1.0, inf])),
            Chart::Sampled => None,
        }
    }
}

/// A cover a claim's tiles have: its chart, the letters that may prove a leaf, and whether it
/// carries `ranks` (one base-62 digit per `a` leaf; such covers of certified tiles are kept in
/// memory for the claim's rules).
pub type CoverSpec = (Chart, &'static [u8], bool);

/// The leaf rules of one claim on one α tile.
pub trait TileRules {
    /// Checks what a certified tile needs of the root of cover `k` beyond the layout.
    fn root(&self, _k: usize, _root: &Bx) -> Result<(), String> {
        Ok(())
    }
    /// Proves leaf `b` (of rank `rank` if ranked) of cover `k` by the rule of `letter`, or names
    /// the failed inequality.
    fn leaf(&self, k: usize, letter: u8, rank: u8, b: &Bx) -> Result<(), String>;
    /// Checks a witness listed in a failed tile; a claim without a witness rule rejects any
    /// witness, so that every witness counted as confirmed was checked.
    fn witness(&self, _chart: Chart, _w: &Witness) -> Result<(), String> {
        Err("this claim has no witnesses".into())
    }
    /// The period K if this failed tile is refuted by a validated period-K orbit.
    fn refuted(&self) -> Option<u32> {
        None
    }
}

/// One claim.
pub trait ClaimKind {
    /// The claim's statement in words and symbols, exactly as a certificate must carry it
    /// (`proofs/certificate-format.md`), so that the text a reader sees is the claim checked.
    fn statement(&self) -> String;
    /// The covers every certified tile has, in order.
    fn covers(&self) -> &'static [CoverSpec];
    /// Whether a failed tile may list only the first few covers.
    fn partial(&self) -> bool {
        false
    }
    /// Checks the claim's `consequences` over the whole (certified) α range; a claim that has
    /// none rejects them.
    fn consequences(&self, _range: &I, _c: &RawValue) -> Result<(), String> {
        Err("this claim has no consequences".into())
    }
    /// What the summary line adds to the claim's name when its settings weaken the standard
    /// statement (an energy-loss bound other than ΔE_sup).
    fn qualifier(&self) -> Option<String> {
        None
    }
    /// The rules of the tile `alpha`; `certified` says whether the tile claims anything (a
    /// failed tile's parameters are only parsed); `trees` are its ranked covers, decoded.
    fn tile(
        &self,
        alpha: &I,
        parameters: Option<&RawValue>,
        certified: bool,
        trees: Vec<Tree>,
    ) -> Result<Box<dyn TileRules>, String>;
}

/// The claim named `name` with its settings; an unknown name is rejected, never skipped.
pub fn kind(name: &str, settings: &RawValue) -> Result<Box<dyn ClaimKind>, String> {
    match name {
        "energy-loss" => energy_loss::new(settings),
        "invariance" => invariance::new(settings),
        "contraction" => contraction::new(settings),
        "attraction" => attraction::new(settings),
        _ => Err("unknown claim (this checker knows energy-loss, invariance, contraction and attraction)".into()),
    }
}

/// Parses settings or parameters into a strict record.
pub fn strict<T: serde::de::DeserializeOwned>(what: &str, v: &RawValue) -> Result<T, String> {
    serde_json::from_str(v.get()).map_err(|e| format!("{what} {}: {e}", shown(v)))
}

/// A record as one line for messages: compacted, at most 120 characters.
pub fn shown(v: &RawValue) -> String {
    let text = v.get().split_whitespace().collect::<Vec<_>>().join(" ");
    text.chars().take(120).collect()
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
        Consts { a: a.clone(), ec: closed::energy_cap(a.clone()), s }
    }
}

/// `Err("<inequality> fails: lhs ∈ …, rhs ∈ …")` unless `ok`.
pub fn need(ok: bool, inequality: &str, lhs: &I, rhs: &I) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!("{inequality} fails: lhs ∈ {}, rhs ∈ {}", show(lhs), show(rhs)))
    }
}

/// Appends the tile [lo, hi] to `ranges`, extending the last range if the previous tile was
/// also in it.
fn extend(ranges: &mut Vec<[f64; 2]>, [lo, hi]: [f64; 2], previous_too: bool) {
    match ranges.last_mut() {
        Some(last) if previous_too => last[1] = hi,
        _ => ranges.push([lo, hi]),
    }
}

/// Checks a claim over `range` (already known to be a valid α range).
pub fn check_claim(
    claim: &Claim,
    range: [f64; 2],
    stats: &mut Stats,
) -> Result<ClaimSummary, String> {
    let kind = kind(&claim.name, &claim.settings)?;
    let expected = kind.statement();
    if claim.statement != expected {
        let at = claim.statement.chars().zip(expected.chars()).take_while(|(a, b)| a == b).count();
        let from = |s: &str| s.chars().skip(at.saturating_sub(20)).take(60).collect::<String>();
        return Err(format!(
            "statement differs from this claim's with these settings at character {at}: \
             …{:?}… where the claim reads …{:?}…",
            from(&claim.statement),
            from(&expected)
        ));
    }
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
    let mut out = ClaimSummary {
        name: match kind.qualifier() {
            Some(q) => format!("{} ({q})", claim.name),
            None => claim.name.clone(),
        },
        certified: claim.status == Status::Certified,
        alpha_certified: Vec::new(),
        refuted: Vec::new(),
        periods: Vec::new(),
        note: None,
    };
    // (end of the previous tile, whether it was certified, whether it was refuted)
    let mut previous: Option<(f64, bool, bool)> = None;
    for t in tiles {
        let [lo, hi] = t.alpha;
        let at = || format!("tile α ∈ [{lo:?}, {hi:?}]");
        let lo_ok = lo < hi || (point_range && lo == hi);
        ensure!(lo_ok, "{}: lo < hi unless alpha_range is a point", at());
        let end = previous.map_or(lo, |p| p.0);
        ensure!(end == lo, "{}: does not start where the previous tile ends ({end:?})", at());
        let refuted = check_tile(kind.as_ref(), t, stats).map_err(|e| format!("{}: {e}", at()))?;
        let certified = t.status == Status::Certified;
        let (was_certified, was_refuted) = previous.map_or((false, false), |p| (p.1, p.2));
        if certified {
            extend(&mut out.alpha_certified, t.alpha, was_certified);
        }
        if let Some(k) = refuted {
            extend(&mut out.refuted, t.alpha, was_refuted);
            if !out.periods.contains(&k) {
                out.periods.push(k);
            }
        }
        previous = Some((hi, certified, refuted.is_some()));
    }
    out.periods.sort_unstable();
    let all = tiles.iter().all(|t| t.status == Status::Certified);
    if let Some(c) = &claim.consequences {
        ensure!(all, "consequences are listed but not every tile is certified");
        kind.consequences(&I::new(range[0], range[1]), c)
            .map_err(|e| format!("consequences: {e}"))?;
    }
    ensure!(
        out.certified == all,
        "status is {:?} but {} of its tiles are certified",
        claim.status,
        if all { "all" } else { "not all" }
    );
    ensure!(
        claim.alpha_certified == out.alpha_certified,
        "alpha_certified is {:?}, the certified tiles give {:?}",
        claim.alpha_certified,
        out.alpha_certified
    );
    Ok(out)
}

/// Decodes a cover's tree, giving `visit` every node with its rank: the next digit of `ranks`
/// (base 62, at least 1) for an `a` leaf when the cover has ranks, else 0.
fn walk(
    root: Bx,
    cover: &Cover,
    mut visit: impl FnMut(&Node, u8) -> Result<(), String>,
) -> Result<crate::tree::Shape, String> {
    let mut digits = cover.ranks.as_deref().map(str::bytes);
    let shape = decode(root, &cover.tree, |node| {
        let rank = match (digits.as_mut(), node.c) {
            (Some(d), b'a') => {
                let rank = match d.next() {
                    Some(c @ b'1'..=b'9') => c - b'0',
                    Some(c @ b'A'..=b'Z') => c - b'A' + 10,
                    Some(c @ b'a'..=b'z') => c - b'a' + 36,
                    other => {
                        let what =
                            other.map_or("missing".into(), |c| format!("{:?}", char::from(c)));
                        return Err(format!(
                            "leaf 'a' at path {}: its rank is {what}, not a base-62 digit ≥ 1",
                            path_text(node.path)
                        ));
                    }
                };
                rank
            }
            _ => 0,
        };
        visit(node, rank)
    })?;
    let extra = digits.map_or(0, |d| d.count());
    ensure!(extra == 0, "ranks has {extra} more digits than the tree has 'a' leaves");
    Ok(shape)
}

/// Checks one tile: layout, roots, trees, letters and counts; re-proves every leaf of a
/// certified tile; checks the witnesses and refutation of a failed one, and returns the period
/// of a validated refutation.
fn check_tile(kind: &dyn ClaimKind, t: &Tile, stats: &mut Stats) -> Result<Option<u32>, String> {
    let certified = t.status == Status::Certified;
    let alpha = I::new(t.alpha[0], t.alpha[1]);
    let layout = kind.covers();
    let n = t.covers.len();
    let partial = !certified && kind.partial() && n < layout.len();
    ensure!(n == layout.len() || partial, "{n} covers, the claim needs {}", layout.len());
    let mut failed_leaves = 0u64;
    // The x/r leaves of a failed tile (chart, path, box, letter), which its counterexamples
    // must be.
    let mut unproved: Vec<(&str, Vec<u8>, Bx, u8)> = Vec::new();
    let (mut trees, mut kept) = (Vec::new(), 0usize);
    let mut roots = Vec::new();
    for (k, (cover, &(chart, letters, ranked))) in t.covers.iter().zip(layout).enumerate() {
        let at = format!("cover {k} ({})", chart.name());
        ensure!(cover.chart == chart.name(), "{at}: chart is {:?}", cover.chart);
        ensure!(ranked || cover.ranks.is_none(), "{at}: ranks belong to attraction covers");
        ensure!(
            !(ranked && certified) || cover.ranks.is_some(),
            "{at}: a certified tile's cover needs ranks"
        );
        let root = Bx::from_record(box_numbers(&cover.root));
        ensure!(root.is_valid(), "{at}: root {} is not a box", root.show());
        if let Some(full) = chart.full_box() {
            let (r, f) = (root.show(), full.show());
            ensure!(root == full, "{at}: root {r} is not the full chart {f}");
        }
        let keep = ranked && certified;
        let mut tree = Tree::default();
        let shape = walk(root, cover, |node, rank| {
            if keep {
                kept += 1;
                ensure!(
                    kept <= MAX_KEPT,
                    "the ranked covers have more than {MAX_KEPT} nodes (this checker's limit)"
                );
                tree.push(node.bx, node.c, rank);
            }
            let l = node.c;
            if !node.is_leaf() {
                return Ok(());
            }
            stats.decoded += 1;
            let (p, b) = (path_text(node.path), node.bx.show());
            let here = || format!("leaf '{}' at path {p}, box {b}", char::from(l));
            if l == b'x' || l == b'r' {
                failed_leaves += 1;
                ensure!(!certified, "{}: unproved leaf in a certified tile", here());
                if !t.counterexamples.is_empty() {
                    unproved.push((chart.name(), node.path.to_vec(), node.bx, l));
                }
            } else {
                ensure!(
                    letters.contains(&l),
                    "{}: letter not valid for this claim and chart",
                    here()
                );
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
        if keep {
            tree.link();
            trees.push(tree);
        }
        roots.push((at, root));
    }
    let listed = t.failed_leaves;
    ensure!(
        listed == failed_leaves,
        "failed_leaves is {listed}, the trees have {failed_leaves} x/r leaves"
    );
    let rules = kind.tile(&alpha, t.parameters.as_deref(), certified, trees)?;
    if certified {
        let none = t.tile_failures.is_empty() && t.counterexamples.is_empty();
        ensure!(none, "a certified tile lists failures");
        for (k, (cover, (at, root))) in t.covers.iter().zip(roots).enumerate() {
            rules.root(k, &root).map_err(|e| format!("{at}: root {}: {e}", root.show()))?;
            walk(root, cover, |node, rank| {
                if !node.is_leaf() {
                    return Ok(());
                }
                prove(rules.as_ref(), k, node.c, rank, &node.bx, stats).map_err(|e| {
                    let (l, p) = (char::from(node.c), path_text(node.path));
                    format!("{at}: leaf '{l}' at path {p}, box {}: {e}", node.bx.show())
                })
            })?;
        }
        return Ok(None);
    }
    let n = t.counterexamples.len();
    ensure!(n <= MAX_COUNTEREXAMPLES, "{n} counterexamples (at most {MAX_COUNTEREXAMPLES})");
    for (i, ce) in t.counterexamples.iter().enumerate() {
        let at = format!("counterexample {i} (path {})", ce.path);
        let chart = layout.iter().map(|c| c.0).find(|c| c.name() == ce.chart);
        let chart = chart.ok_or_else(|| format!("{at}: chart {:?} has no cover", ce.chart))?;
        let bx = Bx::from_record(box_numbers(&ce.box_chart));
        let letter = if ce.witness.is_some() { b'r' } else { b'x' };
        let leaf = unproved.iter().any(|(name, path, b, l)| {
            *name == ce.chart && path.as_slice() == ce.path.as_bytes() && *b == bx && *l == letter
        });
        let what = if letter == b'r' { "refuted leaf 'r'" } else { "unproved leaf 'x'" };
        ensure!(
            ce.alpha == t.alpha && leaf,
            "{at}: box {} is not a {what} of this tile's {} cover",
            bx.show(),
            ce.chart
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
    let refuted = rules.refuted();
    stats.orbits += u64::from(refuted.is_some());
    Ok(refuted)
}

/// Proves a leaf by its rule; if the rule fails on the whole box, the box is halved (by the
/// split rule, alternating sides) up to `REFINE_DEPTH` times and every piece must satisfy the
/// same rule. Each rule is a statement about every point of the box it is given, so pieces
/// that cover the leaf prove it.
fn prove(
    rules: &dyn TileRules,
    k: usize,
    letter: u8,
    rank: u8,
    b: &Bx,
    stats: &mut Stats,
) -> Result<(), String> {
    stats.proved += 1;
    let Err(first) = rules.leaf(k, letter, rank, b) else {
        return Ok(());
    };
    let mut pending = vec![(*b, 0u32)];
    while let Some((p, depth)) = pending.pop() {
        if depth > 0 && rules.leaf(k, letter, rank, &p).is_ok() {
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

/// `Err("<what> ≥ 0 fails: …")` unless every member of x is ≥ 0.
pub fn nonneg(x: &I, what: &str) -> Result<(), String> {
    need(x.ge_f(0.0), &format!("{what} ≥ 0"), x, &pt(0.0))
}

/// A point of β1 given in the impact chart (a witness), with the constants of its α and its
/// sampled state (β̄, v).
pub fn beta1_point(chart: Chart, w: &Witness) -> Result<(Consts, I, I), String> {
    let [tau, v] = w.point;
    if !(chart == Chart::Impact && (0.0..2.0).contains(&tau) && v < 1.0) {
        return Err("not a point of β1 in the impact chart".into());
    }
    Ok((Consts::new(&pt(w.alpha)), closed::impact_height(pt(tau), pt(v)), pt(v)))
}

/// A point interval of an f64.
pub fn pt(x: f64) -> I {
    I::new(x, x)
}
