//! `inspect --plot`: the picture of one α tile of a certificate in the phase plane of sampled
//! states (β̄ horizontal, β̄̇ vertical).
//!
//! It draws the edge of 𝒜 = {β̄ ≥ 0}, the guard ∂β2 (β̄/2 + β̄̇ = 1, β1 below, β2 above), the
//! boundary of R = {E ≤ E_c(α)} with E = β̄ + β̄̇²/2 and E_c = (1 + α)/(1 − α)², the set 𝒦 of the
//! contraction tile's parameters, the fixed point e1 and the subharmonic orbits e_K
//! (2 ≤ K ≤ (1 + α)/(1 − α)), every box of the tile's covers coloured by its leaf letter (boxes of
//! the impact and flight charts mapped to their exact polygons, boxes too small to see merged
//! into grid cells), the failing boxes and listed counterexamples, an orbit held in the tile's
//! `parameters.orbit`, and any orbits and points the caller adds. Regions and points that depend
//! on α are drawn at both ends of the tile (dashed at its lower end).
//!
//! This module decides what is drawn (`Scene`); `render` draws it with `plotters` into an SVG or
//! PNG file; `geometry` holds the plane geometry. Nothing here is part of a proof.

mod geometry;
mod raster_text;
mod render;

pub use geometry::{
    bounds, chart_named, chart_polygon, clip_polygon, clip_polyline, clip_segment, to_sampled,
    Cell, CellGrid, Pt, Window,
};

/// Registers DejaVu Sans with plotters as "sans-serif" (once, from the first of
/// `raster_text::FONT_PATHS` that exists); false if no font was found (pictures then have no
/// text). For other plots of the crate that draw their text with plotters.
pub fn sans_serif_registered() -> bool {
    raster_text::font(render::FAMILY).is_some()
}

/// PNG file bytes of an 8-bit RGB pixel buffer of `size` (width, height).
pub fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, String> {
    render::encode_png(rgb, size)
}

use crate::certificate::{record_box, Certificate, ClaimRecord, Status, TileRecord};
use crate::error::Error;
use crate::oscillator::model;
use crate::subdivision;
use crate::units::Units;
use std::path::Path;

/// Size of the whole picture in pixels.
pub const CANVAS: (u32, u32) = (1500, 950);
/// Approximate size of the plotting area in pixels (the grid that merges small boxes).
const PLOT_PIXELS: [usize; 2] = [920, 790];
/// Boxes smaller than this many pixels in both directions are merged into grid cells.
const CELL_PIXELS: usize = 3;

/// A sequence of sampled states drawn as a polyline with an arrow from each state to the next.
#[derive(Clone, Debug, PartialEq)]
pub struct Orbit {
    /// Legend text.
    pub label: String,
    /// The states, in order.
    pub states: Vec<Pt>,
    /// Whether the last state returns to the first (a periodic orbit).
    pub closed: bool,
    /// How it is drawn.
    pub kind: OrbitKind,
}

/// The two kinds of orbits a picture may show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrbitKind {
    /// The orbit of a counterexample point (from `inspect`).
    Counterexample,
    /// A periodic orbit held in the tile's parameters.
    Periodic,
}

/// A marked point.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledPoint {
    /// Legend text.
    pub label: String,
    /// Short text written beside the marker ("" for none).
    pub tag: String,
    /// The point (β̄, β̄̇), normalized.
    pub at: Pt,
    /// Marker shape and colour.
    pub kind: PointKind,
}

/// Marker kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointKind {
    /// The fixed point e1.
    FixedPoint,
    /// A point of a subharmonic orbit e_K.
    Subharmonic,
    /// The centre of a listed counterexample box (a ring: the box itself is too small to see).
    Counterexample,
    /// A certified counterexample point.
    Witness,
    /// Anything else a caller adds.
    Other,
}

/// One box of a cover as drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxShape {
    /// Its polygon in sampled coordinates, clipped to the window.
    pub polygon: Vec<Pt>,
    /// Its leaf letter.
    pub letter: u8,
    /// Its rank (attraction `a` leaves, from the cover's `ranks`).
    pub rank: Option<u32>,
}

/// A curve or closed outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Points (already clipped to the window).
    pub pieces: Vec<Vec<Pt>>,
    /// What it is.
    pub kind: CurveKind,
    /// Dashed (the tile's lower α end).
    pub dashed: bool,
}

/// The curves of a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveKind {
    /// ∂β2: β̄/2 + β̄̇ = 1.
    Guard,
    /// ∂R: E = E_c(α).
    EnergyCap,
    /// The boundary of 𝒦(α).
    KSet,
}

/// Everything a picture shows, in normalized sampled coordinates.
#[derive(Clone, Debug)]
pub struct Scene {
    /// First title line (claim, status, α).
    pub title: String,
    /// Second title line (what failed, or how it was proved).
    pub subtitle: String,
    /// The plotted window.
    pub window: Window,
    /// Display units of the axes.
    pub units: Units,
    /// Box polygons with their leaf letters, drawn in this order.
    pub boxes: Vec<BoxShape>,
    /// The largest rank of an `a` leaf drawn (0 if none has one).
    pub max_rank: u32,
    /// Grid cells standing for boxes too small to see: (lower corner, upper corner, letter).
    pub cells: Vec<Cell>,
    /// Region boundaries.
    pub curves: Vec<Curve>,
    /// Orbits.
    pub orbits: Vec<Orbit>,
    /// Marked points.
    pub points: Vec<LabelledPoint>,
    /// Region names written inside the plot, at a point.
    pub region_labels: Vec<(String, Pt)>,
}

/// What the caller adds to the picture of a tile.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// Orbits (e.g. of a counterexample).
    pub orbits: Vec<Orbit>,
    /// Points.
    pub points: Vec<LabelledPoint>,
}

/// The output formats, chosen by the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// Scalable vector graphics (no font needed).
    Svg,
    /// PNG; text needs DejaVu Sans (`raster_text::FONT_PATHS`), else the picture has no text.
    Png,
}

impl ImageFormat {
    /// The format of `path` by its extension (case-insensitive), or an input error.
    pub fn of(path: &Path) -> Result<ImageFormat, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(ImageFormat::Svg),
            Some("png") => Ok(ImageFormat::Png),
            _ => Err(Error::input(format!(
                "--plot {}: the file name must end in .svg or .png",
                path.display()
            ))),
        }
    }
}

/// Draws `scene` into `path` (SVG or PNG by extension), written atomically.
pub fn write(path: &Path, scene: &Scene) -> Result<(), Error> {
    let format = ImageFormat::of(path)?;
    let bytes = render::render(scene, format)
        .map_err(|e| Error::input(format!("--plot {}: drawing failed: {e}", path.display())))?;
    crate::certificate::write_atomically(path, &bytes)
}

/// The picture of tile `tile` of claim `claim` of `cert`, with the caller's orbits and points.
pub fn scene(
    cert: &Certificate,
    claim: usize,
    tile: usize,
    extras: Extras,
) -> Result<Scene, Error> {
    let c = cert
        .claims
        .get(claim)
        .ok_or_else(|| Error::input(format!("the certificate has no claim number {claim}")))?;
    let t = c
        .tiles
        .get(tile)
        .ok_or_else(|| Error::input(format!("claim {} has no tile number {tile}", c.name)))?;
    let [lo, hi] = t.alpha;
    let mut window = Window::for_energy_cap(model::energy_cap(hi));
    let mut points = fixed_points(lo, hi);
    points.extend(subharmonic_points(lo, hi));
    points.extend(counterexample_points(t));
    points.extend(extras.points);
    let mut orbits: Vec<Orbit> = tile_orbit(t).into_iter().collect();
    orbits.extend(extras.orbits);
    for p in points
        .iter()
        .map(|p| p.at)
        .chain(orbits.iter().flat_map(|o| o.states.iter().copied()))
    {
        window.include(p, 1.0);
    }
    let (boxes, cells) = cover_shapes(c, t, &window)?;
    let max_rank = boxes.iter().filter_map(|b| b.rank).max().unwrap_or(0);
    let mut curves = vec![guard_curve(&window)];
    let units =
        Units::new(cert.display_units.gravity, cert.display_units.table_speed).unwrap_or_default();
    curves.extend(energy_cap_curves(lo, hi, &window, &units));
    curves.extend(k_set_curves(cert, t, &window, &units));
    points.retain(|p| window.contains(p.at));
    Ok(Scene {
        title: title(c, t, tile),
        subtitle: subtitle(t),
        window,
        units,
        boxes,
        max_rank,
        cells,
        curves,
        orbits,
        points,
        region_labels: region_labels(hi, &window),
    })
}

/// α for a picture: its shortest decimal form, or 9 significant digits when that is longer.
fn short(x: f64) -> String {
    let s = x.to_string();
    if s.len() <= 12 {
        return s;
    }
    format!("{x:.8e}")
        .parse::<f64>()
        .map_or(s, |r| r.to_string())
}

/// "energy-loss FAILED, α ∈ [0.25, 0.25] (tile 1 of 1)".
fn title(c: &ClaimRecord, t: &TileRecord, index: usize) -> String {
    let status = match t.status {
        Status::Certified => "certified",
        Status::Failed => "FAILED",
    };
    let alpha = if t.alpha[0] == t.alpha[1] {
        format!("α = {}", short(t.alpha[0]))
    } else {
        format!("α ∈ [{}, {}]", short(t.alpha[0]), short(t.alpha[1]))
    };
    format!(
        "{} {status} on {alpha} (tile {} of {})",
        c.name,
        index + 1,
        c.tiles.len()
    )
}

/// What failed on the tile, or how it was proved.
fn subtitle(t: &TileRecord) -> String {
    let boxes: u64 = t.covers.iter().map(|c| c.leaves).sum();
    let charts: Vec<&str> = t.covers.iter().map(|c| c.chart.as_str()).collect();
    let cover = if charts.is_empty() {
        "no box cover".to_string()
    } else {
        format!(
            "{} (chart {})",
            crate::display::count(boxes, "box", "boxes"),
            charts.join(", ")
        )
    };
    if let Some(cx) = t.counterexamples.first() {
        format!(
            "{}; {} unproved of {cover}",
            cx.violation.describe(9),
            t.failed_leaves
        )
    } else if let Some(o) = tile_orbit(t) {
        format!(
            "refuted by a certified period-{} orbit e_{} in R",
            o.states.len(),
            o.states.len()
        )
    } else if let Some(f) = t.tile_failures.first() {
        format!("tile inequality {}; {cover}", f.describe(9))
    } else if t.status == Status::Failed {
        format!("{} unproved of {cover}", t.failed_leaves)
    } else {
        format!("every box proved: {cover}")
    }
}

/// The value of a base-62 rank digit (`0-9A-Za-z`).
fn rank_digit(d: u8) -> Option<u32> {
    match d {
        b'0'..=b'9' => Some(u32::from(d - b'0')),
        b'A'..=b'Z' => Some(u32::from(d - b'A') + 10),
        b'a'..=b'z' => Some(u32::from(d - b'a') + 36),
        _ => None,
    }
}

/// The covers' boxes as polygons (large ones) and grid cells (those too small to see). The k-th
/// `a` leaf of a cover takes the k-th digit of its `ranks`, when there is one.
fn cover_shapes(
    c: &ClaimRecord,
    t: &TileRecord,
    window: &Window,
) -> Result<(Vec<BoxShape>, Vec<Cell>), Error> {
    let mut grid = CellGrid::new(
        *window,
        PLOT_PIXELS[0] / CELL_PIXELS,
        PLOT_PIXELS[1] / CELL_PIXELS,
    );
    let mut boxes = Vec::new();
    for (i, cover) in t.covers.iter().enumerate() {
        let malformed = |what: &str| {
            Error::input(format!(
                "claim {}, tile α ∈ [{}, {}], cover {i} ({}): {what}",
                c.name, t.alpha[0], t.alpha[1], cover.chart
            ))
        };
        let chart = chart_named(&cover.chart).ok_or_else(|| malformed("unknown chart"))?;
        let leaves = subdivision::leaves(record_box(&cover.root), &cover.tree)
            .ok_or_else(|| malformed("malformed tree code"))?;
        let mut ranks = cover.ranks.as_deref().unwrap_or("").bytes();
        for (b, letter) in leaves {
            let rank = if letter == b'a' {
                ranks.next().and_then(rank_digit)
            } else {
                None
            };
            let Some(polygon) = chart_polygon(chart, &b, window) else {
                continue;
            };
            if grid.is_small(&polygon) {
                grid.mark(centroid(&polygon), letter);
            } else {
                boxes.push(BoxShape {
                    polygon,
                    letter,
                    rank,
                });
            }
        }
    }
    boxes.sort_by_key(|b| geometry::priority(b.letter));
    Ok((boxes, grid.cells()))
}

/// The mean of a polygon's vertices.
fn centroid(poly: &[Pt]) -> Pt {
    let n = poly.len().max(1) as f64;
    let s = poly
        .iter()
        .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
    [s[0] / n, s[1] / n]
}

/// ∂β2: the line β̄/2 + β̄̇ = 1 across the window.
fn guard_curve(w: &Window) -> Curve {
    let line = [[w.x[0], 1.0 - w.x[0] / 2.0], [w.x[1], 1.0 - w.x[1] / 2.0]];
    Curve {
        label: "∂β2: β̄/2 + β̄̇ = 1 (β1 below, β2 above)".into(),
        pieces: clip_polyline(&line, w),
        kind: CurveKind::Guard,
        dashed: false,
    }
}

/// The parabola E = E_c(α), β̄ ≥ 0, as a polyline.
fn energy_cap_parabola(alpha: f64) -> Vec<Pt> {
    let e = model::energy_cap(alpha);
    let vmax = (2.0 * e).sqrt();
    (0..=240)
        .map(|i| {
            let v = -vmax + 2.0 * vmax * f64::from(i) / 240.0;
            [(e - v * v / 2.0).max(0.0), v]
        })
        .collect()
}

/// ∂R at both ends of the tile.
fn energy_cap_curves(lo: f64, hi: f64, w: &Window, units: &Units) -> Vec<Curve> {
    let unit = if units.is_normalized() {
        ""
    } else {
        " (normalized)"
    };
    let mut out = vec![Curve {
        label: format!(
            "∂R: E = β̄ + β̄̇²/2 = E_c(α), E_c = {:.4} at α = {}{unit}",
            model::energy_cap(hi),
            short(hi)
        ),
        pieces: clip_polyline(&energy_cap_parabola(hi), w),
        kind: CurveKind::EnergyCap,
        dashed: false,
    }];
    if lo < hi {
        out.push(Curve {
            label: format!(
                "∂R at α = {}: E_c = {:.4}{unit}",
                short(lo),
                model::energy_cap(lo)
            ),
            pieces: clip_polyline(&energy_cap_parabola(lo), w),
            kind: CurveKind::EnergyCap,
            dashed: true,
        });
    }
    out
}

/// 𝒦's weight c and radius ρ from a tile's parameters, if it has them.
fn k_parameters(t: &TileRecord) -> Option<(f64, f64)> {
    let p = t.parameters.as_ref()?;
    let c = p.get("weight")?.as_f64()?;
    let r = p.get("radius")?.as_f64()?;
    (c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()).then_some((c, r))
}

/// 𝒦(α) = {β̄ ≥ 0, |β̄ − e1₁| ≤ ρ, c|β̄̇ − e1₂| ≤ ρ} as a closed outline.
fn k_outline(alpha: f64, c: f64, r: f64) -> Vec<Pt> {
    let (h, v) = model::fixed_point(alpha);
    let (x0, x1) = ((h - r).max(0.0), h + r);
    let (y0, y1) = (v - r / c, v + r / c);
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
}

/// 𝒦 at the selected tile's α ends (where ∂R and e1 are drawn: solid at the upper end, dashed
/// at the lower): from the selected tile if it is a contraction tile, else from the
/// certificate's contraction tile that contains that α. Nothing where no tile has 𝒦.
fn k_set_curves(cert: &Certificate, t: &TileRecord, w: &Window, units: &Units) -> Vec<Curve> {
    let source = |alpha: f64| {
        let inside = |k: &&TileRecord| k.alpha[0] <= alpha && alpha <= k.alpha[1];
        std::iter::once(t)
            .chain(
                cert.claims
                    .iter()
                    .filter(|other| other.name == "contraction")
                    .flat_map(|other| &other.tiles),
            )
            .filter(inside)
            .find_map(k_parameters)
    };
    let (lo, hi) = (t.alpha[0], t.alpha[1]);
    let mut out = Vec::new();
    if let Some((weight, radius)) = source(hi) {
        out.push(Curve {
            label: format!(
                "𝒦(α), α = {}: c = {weight:.4}, ρ = {radius:.4}{}",
                short(hi),
                if units.is_normalized() {
                    ""
                } else {
                    " (normalized)"
                }
            ),
            pieces: clip_polyline(&k_outline(hi, weight, radius), w),
            kind: CurveKind::KSet,
            dashed: false,
        });
    }
    if let (true, Some((weight, radius))) = (lo < hi, source(lo)) {
        out.push(Curve {
            label: format!("𝒦(α) at α = {}", short(lo)),
            pieces: clip_polyline(&k_outline(lo, weight, radius), w),
            kind: CurveKind::KSet,
            dashed: true,
        });
    }
    out
}

/// The α ends of a tile, named for a legend: "α = a" or "α = lo and hi".
fn alpha_ends(lo: f64, hi: f64) -> (Vec<f64>, String) {
    if lo < hi {
        (vec![hi, lo], format!("α = {} and {}", short(lo), short(hi)))
    } else {
        (vec![hi], format!("α = {}", short(hi)))
    }
}

/// e1 at both ends of the tile.
fn fixed_points(lo: f64, hi: f64) -> Vec<LabelledPoint> {
    let (alphas, named) = alpha_ends(lo, hi);
    alphas
        .into_iter()
        .enumerate()
        .map(|(i, a)| {
            let (h, v) = model::fixed_point(a);
            LabelledPoint {
                label: format!("e1(α) = (4α/(1+α)², −(1−α)/(1+α)), fixed point at {named}"),
                tag: if i == 0 { "e1".into() } else { String::new() },
                at: [h, v],
                kind: PointKind::FixedPoint,
            }
        })
        .collect()
}

/// The largest K drawn for subharmonic orbits.
const MAX_SUBHARMONIC: u32 = 12;

/// The states of e_K (the impact state and its K − 1 flight images) for each α end of the tile
/// and 2 ≤ K ≤ (1 + α)/(1 − α).
fn subharmonic_points(lo: f64, hi: f64) -> Vec<LabelledPoint> {
    let mut out = Vec::new();
    let (alphas, named) = alpha_ends(lo, hi);
    for a in alphas {
        let kmax = ((1.0 + a) / (1.0 - a))
            .floor()
            .min(f64::from(MAX_SUBHARMONIC));
        for k in 2..=kmax as u32 {
            let (h, v) = model::subharmonic_impact_state(k, a);
            let mut state = [h, v];
            for step in 0..k {
                out.push(LabelledPoint {
                    label: format!("e_K: subharmonic orbits of period K at {named}"),
                    tag: if step == 0 {
                        format!("e{k}")
                    } else {
                        String::new()
                    },
                    at: state,
                    kind: PointKind::Subharmonic,
                });
                let (h1, v1) = if step == 0 {
                    model::impact_map(state[0], state[1], a)
                } else {
                    model::flight_map(state[0], state[1])
                };
                state = [h1, v1];
            }
        }
    }
    out
}

/// The listed counterexample boxes (a ring at each centre) and their witness points.
fn counterexample_points(t: &TileRecord) -> Vec<LabelledPoint> {
    let mut out = Vec::new();
    for cx in &t.counterexamples {
        let b = &cx.box_sampled;
        let c = [0.5 * (b[0][0].0 + b[0][1].0), 0.5 * (b[1][0].0 + b[1][1].0)];
        if c[0].is_finite() && c[1].is_finite() {
            out.push(LabelledPoint {
                label: "listed counterexample box (ringed: too small to see)".into(),
                tag: String::new(),
                at: c,
                kind: PointKind::Counterexample,
            });
        }
        if let Some(w) = &cx.witness {
            let s = &w.sampled;
            let p = [0.5 * (s[0][0].0 + s[0][1].0), 0.5 * (s[1][0].0 + s[1][1].0)];
            if p[0].is_finite() && p[1].is_finite() {
                out.push(LabelledPoint {
                    label: "witness: the inequality provably fails here".into(),
                    tag: String::new(),
                    at: p,
                    kind: PointKind::Witness,
                });
            }
        }
    }
    out
}

/// The periodic orbit held in a tile's `parameters.orbit` as [[β̄, β̄̇], …], if it has one made
/// only of finite number pairs; anything else draws nothing.
pub fn tile_orbit(t: &TileRecord) -> Option<Orbit> {
    let list = t.parameters.as_ref()?.get("orbit")?.as_array()?;
    let states = list
        .iter()
        .map(|s| {
            let pair = s.as_array().filter(|p| p.len() == 2)?;
            let x = pair[0].as_f64()?;
            let y = pair[1].as_f64()?;
            (x.is_finite() && y.is_finite()).then_some([x, y])
        })
        .collect::<Option<Vec<Pt>>>()?;
    (!states.is_empty()).then(|| Orbit {
        label: format!("certified periodic orbit ({} states)", states.len()),
        states,
        closed: true,
        kind: OrbitKind::Periodic,
    })
}

/// Names of the regions, placed inside them.
fn region_labels(alpha: f64, w: &Window) -> Vec<(String, Pt)> {
    let e = model::energy_cap(alpha);
    let x = 0.9 * w.x[1];
    let mut out = vec![
        ("β2".to_string(), [x, 1.0 - x / 2.0 + 0.5]),
        ("β1".to_string(), [x, 1.0 - x / 2.0 - 0.45]),
        ("R".to_string(), [0.35 * e, 0.2]),
    ];
    out.push((
        "outside 𝒜".to_string(),
        [w.x[0] / 2.0, w.y[0] + 0.5 * w.size()[1]],
    ));
    out.retain(|(_, p)| w.contains(*p));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::certificate::{CoverRecord, DisplayUnits, ModelRecord};
    use serde_json::json;

    fn tile(parameters: Option<serde_json::Value>, tree: &str, leaves: u64) -> TileRecord {
        TileRecord {
            alpha: [0.25, 0.25],
            status: Status::Certified,
            parameters,
            covers: vec![serde_json::from_value::<CoverRecord>(json!({
                "chart": "impact", "root": [[0.0, 2.0], ["-inf", 1.0]],
                "leaves": leaves, "max_depth": 1, "tree": tree
            }))
            .unwrap()],
            tile_failures: vec![],
            failed_leaves: 0,
            counterexamples: vec![],
        }
    }

    fn certificate(tiles: Vec<TileRecord>, name: &str) -> Certificate {
        Certificate {
            format_version: 1,
            generator: "test".into(),
            model: ModelRecord {
                name: "relaxation-oscillator".into(),
                units: "normalized".into(),
                gravity: 1.0,
                table_speed: 1.0,
                period: 2.0,
            },
            display_units: DisplayUnits {
                gravity: 1.0,
                table_speed: 1.0,
            },
            alpha_range: [0.25, 0.25],
            claims: vec![ClaimRecord {
                name: name.into(),
                statement: String::new(),
                settings: json!({}),
                status: Status::Certified,
                alpha_certified: vec![[0.25, 0.25]],
                tiles,
                consequences: None,
            }],
        }
    }

    #[test]
    fn orbits_in_parameters_are_read_and_anything_else_is_ignored() {
        let t = tile(Some(json!({"orbit": [[0.5, -0.5], [1.0, 0.25]]})), "b", 1);
        let o = tile_orbit(&t).unwrap();
        assert_eq!(o.states, vec![[0.5, -0.5], [1.0, 0.25]]);
        assert!(o.closed);
        for bad in [
            json!({"orbit": [[0.5]]}),
            json!({"orbit": "none"}),
            json!({"orbit": []}),
            json!({"orbit": [[0.5, "inf"]]}),
            json!({"weight": 2.0}),
        ] {
            assert!(tile_orbit(&tile(Some(bad), "b", 1)).is_none());
        }
        assert!(tile_orbit(&tile(None, "b", 1)).is_none());
    }

    #[test]
    fn scene_of_a_tile_has_its_boxes_regions_and_points() {
        let cert = certificate(vec![tile(None, "0bb", 2)], "energy-loss");
        let s = scene(&cert, 0, 0, Extras::default()).unwrap();
        assert_eq!(s.boxes.len(), 2);
        assert!(s
            .boxes
            .iter()
            .all(|b| b.letter == b'b' && b.polygon.len() >= 3 && b.rank.is_none()));
        assert!(s.curves.iter().any(|c| c.kind == CurveKind::Guard));
        assert!(s.curves.iter().any(|c| c.kind == CurveKind::EnergyCap));
        assert!(!s.curves.iter().any(|c| c.kind == CurveKind::KSet));
        let e1 = s
            .points
            .iter()
            .find(|p| p.kind == PointKind::FixedPoint)
            .unwrap();
        assert!((e1.at[0] - 0.64).abs() < 1e-12 && (e1.at[1] + 0.6).abs() < 1e-12);
        assert!(s.title.contains("energy-loss") && s.title.contains("α = 0.25"));
    }

    #[test]
    fn contraction_tiles_draw_k_and_their_orbit() {
        let params = json!({"weight": 2.0, "radius": 0.1, "lambda": 0.5,
                            "orbit": [[0.5, -0.5], [1.0, 0.25]]});
        let cert = certificate(vec![tile(Some(params), "b", 1)], "contraction");
        let s = scene(&cert, 0, 0, Extras::default()).unwrap();
        let k = s.curves.iter().find(|c| c.kind == CurveKind::KSet).unwrap();
        let b = bounds(&k.pieces.concat());
        assert!((b[0][0] - 0.54).abs() < 1e-12 && (b[1][1] + 0.55).abs() < 1e-12);
        assert_eq!(s.orbits.len(), 1);
    }

    #[test]
    fn attraction_leaves_take_their_ranks_in_order() {
        let mut t = tile(None, "0a1ka", 3);
        t.covers[0].ranks = Some("2Z".into());
        let cert = certificate(vec![t], "attraction");
        let s = scene(&cert, 0, 0, Extras::default()).unwrap();
        let ranks: Vec<Option<u32>> = s.boxes.iter().map(|b| b.rank).collect();
        assert!(
            ranks.contains(&Some(2)) && ranks.contains(&Some(35)),
            "{ranks:?}"
        );
        assert_eq!(s.max_rank, 35);
        assert_eq!(rank_digit(b'z'), Some(61));
        assert_eq!(rank_digit(b'-'), None);
    }

    #[test]
    fn odd_numbers_in_a_certificate_draw_without_panicking() {
        let mut t = tile(None, "b", 1);
        t.alpha = [f64::NAN, 1.0];
        let mut cert = certificate(vec![t], "energy-loss");
        cert.display_units.gravity = -1.0;
        let s = scene(&cert, 0, 0, Extras::default()).unwrap();
        assert!(s.units.is_normalized());
        assert!(render::render(&s, ImageFormat::Svg).is_ok());
        assert!(render::render(&s, ImageFormat::Png).is_ok());
        assert!(scene(&cert, 0, 1, Extras::default()).is_err());
        assert!(scene(&cert, 1, 0, Extras::default()).is_err());
    }

    #[test]
    fn malformed_trees_are_input_errors() {
        let cert = certificate(vec![tile(None, "0b", 2)], "energy-loss");
        let e = scene(&cert, 0, 0, Extras::default()).unwrap_err();
        assert!(e.to_string().contains("malformed tree"), "{e}");
    }

    #[test]
    fn subharmonic_orbits_close() {
        let pts = subharmonic_points(0.5, 0.5);
        // (1 + α)/(1 − α) = 3: e2 (2 states) and e3 (3 states).
        assert_eq!(pts.len(), 5);
        assert_eq!(pts.iter().filter(|p| !p.tag.is_empty()).count(), 2);
        assert!(subharmonic_points(0.25, 0.3333).is_empty());
    }

    #[test]
    fn long_alphas_are_shortened_for_the_picture() {
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(0.31246874999999996), "0.31246875");
        assert_eq!(short(0.2916375), "0.2916375");
    }

    #[test]
    fn image_format_is_chosen_by_extension() {
        assert_eq!(
            ImageFormat::of(Path::new("a.SVG")).unwrap(),
            ImageFormat::Svg
        );
        assert_eq!(
            ImageFormat::of(Path::new("a/b.png")).unwrap(),
            ImageFormat::Png
        );
        assert!(ImageFormat::of(Path::new("a.pdf")).is_err());
        assert!(ImageFormat::of(Path::new("png")).is_err());
    }
}
