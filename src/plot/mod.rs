//! `inspect --plot`: one tile of a claim, its covers drawn in the plane of two state variables
//! (chart boxes mapped through the chart's state map), each box coloured by how it was decided.
//! Nothing here is part of a proof: the picture is informative.

use crate::cover::{decode, Boxd};
use crate::eval::context::Place;
use crate::eval::context::{compile_function, coordinates};
use crate::model::Model;
use plotters::prelude::*;
use serde_json::{json, Value};
use std::path::Path;

pub mod map;

/// Where DejaVu Sans is looked for (Debian/Ubuntu first, then Arch and Fedora).
pub const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];

/// Registers DejaVu Sans as "sans-serif" for the pictures' text (once); false if no font was found.
fn font() -> bool {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *DONE.get_or_init(|| {
        FONT_PATHS.iter().any(|p| {
            std::fs::read(p).ok().is_some_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    })
}

/// An error naming the font pictures need, if it is missing.
pub fn need_font() -> Result<(), String> {
    if font() {
        Ok(())
    } else {
        Err("pictures need DejaVu Sans (/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf; `.ci/setup` installs it)".into())
    }
}

/// The colour and meaning of a leaf letter.
pub fn legend(letter: u8) -> (RGBColor, &'static str) {
    match letter {
        b'o' => (
            RGBColor(235, 235, 235),
            "o: outside the claim's set (or ellipsoid)",
        ),
        b'b' => (RGBColor(120, 200, 120), "b: proved by interval bounds"),
        b'm' => (RGBColor(60, 170, 160), "m: proved by the peak rule"),
        b'k' => (RGBColor(90, 140, 230), "k: inside the target ellipsoid"),
        b'a' => (RGBColor(150, 190, 240), "a: ranked (enters the target)"),
        b'c' => (
            RGBColor(170, 120, 220),
            "c: proved (contracted, or mapped into the ellipsoid)",
        ),
        b'x' => (RGBColor(250, 160, 40), "x: undecided"),
        b'r' => (
            RGBColor(220, 40, 40),
            "r: refuted (certified counterexample)",
        ),
        _ => (RGBColor(0, 0, 0), "?"),
    }
}

fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        other => other.as_f64().unwrap_or(f64::NAN),
    }
}

fn boxd(v: &Value) -> Boxd {
    let sides: Vec<(f64, f64)> = v
        .as_array()
        .map(|a| a.iter().map(|s| (num(&s[0]), num(&s[1]))).collect())
        .unwrap_or_default();
    Boxd::new(&sides)
}

/// A leaf's outline in the state plane: the box's boundary mapped through the place's state
/// map (points with infinite coordinates clamped to ±`far`).
fn outline(state_map: &dyn Fn(&[f64]) -> Option<[f64; 2]>, b: &Boxd, far: f64) -> Vec<(f64, f64)> {
    let clamp = |x: f64| x.clamp(-far, far);
    let (lo, hi): (Vec<f64>, Vec<f64>) = (
        b.lo.iter().map(|&x| clamp(x)).collect(),
        b.hi.iter().map(|&x| clamp(x)).collect(),
    );
    let mut pts = Vec::new();
    if b.dims() == 2 {
        let n = 12;
        let corners = [
            (lo[0], lo[1]),
            (hi[0], lo[1]),
            (hi[0], hi[1]),
            (lo[0], hi[1]),
        ];
        for k in 0..4 {
            let (p, q) = (corners[k], corners[(k + 1) % 4]);
            for i in 0..n {
                let t = i as f64 / n as f64;
                if let Some(s) = state_map(&[p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)]) {
                    pts.push((s[0], s[1]));
                }
            }
        }
    } else if let Some(c) = state_map(&lo).zip(state_map(&hi)) {
        let ((x0, y0), (x1, y1)) = ((c.0[0], c.0[1]), (c.1[0], c.1[1]));
        pts = vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    }
    pts
}

/// The map y ↦ c + L⁻ᵀy from an ellipsoid cover's coordinates to states, with the claim's centre
/// at the parameters `p` and the tile's L.
fn ellipsoid_states(
    model: &Model,
    claim: &Value,
    record: &Value,
    p: &[f64],
) -> Result<impl Fn(&[f64]) -> Vec<f64>, String> {
    // The centre: its expressions at p, or the midpoint of the tile's Krawczyk box.
    let c: Vec<f64> = match record["data"]["fixed_point"]["mid"].as_array() {
        Some(mid) if claim["spec"]["center"].is_null() => mid.iter().map(num).collect(),
        _ => {
            let centre: Vec<crate::model::expr::Expr> = claim["spec"]["center"]
                .as_array()
                .map(|a| a.iter().map(crate::model::canonical::read_expr).collect())
                .unwrap_or_else(|| {
                    Err("an ellipsoid cover without a centre in its claim's spec".into())
                })?;
            let (prog, slots) =
                compile_function(model, &model.parameter_names(), &[], &centre).map_err(|e| e.0)?;
            let vals = prog.eval(p, &[]);
            slots.iter().map(|s| vals[*s as usize]).collect()
        }
    };
    if c.len() != model.state.len() || c.iter().any(|x| !x.is_finite()) {
        return Err("the ellipsoid's centre is not a point of the state space".into());
    }
    let l: Vec<Vec<f64>> = record["data"]["L"]
        .as_array()
        .map(|rows| {
            rows.iter()
                .map(|r| {
                    r.as_array()
                        .map_or(Vec::new(), |r| r.iter().map(num).collect())
                })
                .collect()
        })
        .unwrap_or_default();
    let lt: Vec<Vec<f64>> = (0..l.len())
        .map(|i| l.iter().map(|r| r[i]).collect())
        .collect();
    let t = crate::linalg::inverse(&lt).ok_or("the tile's L is singular")?;
    Ok(move |y: &[f64]| {
        (0..c.len())
            .map(|i| c[i] + t[i].iter().zip(y).map(|(a, b)| a * b).sum::<f64>())
            .collect()
    })
}

/// What a picture shows.
struct Scene<'a> {
    shapes: &'a [(Vec<(f64, f64)>, u8)],
    title: &'a str,
    window: (f64, f64, f64, f64),
    axes: (&'a str, &'a str),
}

fn render<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    sc: &Scene<'_>,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let (x0, x1, y0, y1) = sc.window;
    area.fill(&WHITE).map_err(|e| err(&e))?;
    let (plot_area, legend_area) = area.split_horizontally(1000);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(sc.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(sc.axes.0)
        .y_desc(sc.axes.1)
        .draw()
        .map_err(|e| err(&e))?;
    // Leaves outside the set first: in a projection they overlap the proved ones.
    let (outside, inside): (Vec<_>, Vec<_>) = sc.shapes.iter().partition(|(_, l)| *l == b'o');
    for (poly, letter) in outside.into_iter().chain(inside) {
        let (c, _) = legend(*letter);
        let pts: Vec<(f64, f64)> = poly
            .iter()
            .map(|p| (p.0.clamp(x0, x1), p.1.clamp(y0, y1)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                pts.clone(),
                c.mix(0.85).filled(),
            )))
            .map_err(|e| err(&e))?;
        let mut closed = pts.clone();
        closed.push(pts[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed,
                RGBColor(90, 90, 90).stroke_width(1),
            )))
            .map_err(|e| err(&e))?;
    }
    let mut used: Vec<u8> = sc.shapes.iter().map(|(_, l)| *l).collect();
    used.sort();
    used.dedup();
    for (k, l) in used.iter().enumerate() {
        let (c, text) = legend(*l);
        let y = 80 + 30 * k as i32;
        legend_area
            .draw(&Rectangle::new([(10, y), (30, y + 18)], c.filled()))
            .map_err(|e| err(&e))?;
        legend_area
            .draw(&Text::new(text, (38, y + 2), ("sans-serif", 15)))
            .map_err(|e| err(&e))?;
    }
    legend_area
        .draw(&Text::new(
            "informative: not a proof",
            (10, 40),
            ("sans-serif", 15),
        ))
        .map_err(|e| err(&e))?;
    area.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Whether `path` (given with `flag`) names an SVG picture, else a PNG one; an error for any
/// other extension.
pub fn is_svg(path: &Path, flag: &str) -> Result<bool, String> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => Ok(true),
        Some("png") => Ok(false),
        _ => Err(format!(
            "{flag} {}: the file name must end in .svg or .png",
            path.display()
        )),
    }
}

/// Writes a picture of `size` pixels to `path` (SVG or PNG by its extension, atomically), drawn
/// by `svg` or `png` — the same drawing on either backend.
pub fn save(
    path: &Path,
    size: (u32, u32),
    svg: impl for<'a> FnOnce(DrawingArea<SVGBackend<'a>, plotters::coord::Shift>) -> Result<(), String>,
    png: impl for<'a> FnOnce(
        DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>,
    ) -> Result<(), String>,
) -> Result<(), String> {
    // Text is laid out with the font's metrics in both formats.
    need_font()?;
    if is_svg(path, "")? {
        let mut s = String::new();
        svg(SVGBackend::with_string(&mut s, size).into_drawing_area())?;
        crate::cert::write_atomic(path, &s).map_err(|e| format!("{}: {e}", path.display()))?;
    } else {
        let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
        png(BitMapBackend::with_buffer(&mut buf, size).into_drawing_area())?;
        let mut png_bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png_bytes, size.0, size.1);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(|e| e.to_string())?;
            w.write_image_data(&buf).map_err(|e| e.to_string())?;
        }
        let tmp = path.with_extension("png.tmp");
        std::fs::write(&tmp, &png_bytes)
            .and_then(|_| std::fs::rename(&tmp, path))
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

/// Draws the chosen tile of `claim` into `path`; returns a description of what was drawn.
pub fn draw(
    model: &Model,
    claim: &Value,
    notes: &Value,
    at: Option<&[f64]>,
    axes: (usize, usize),
    window: Option<[f64; 4]>,
    path: &Path,
) -> Result<String, String> {
    is_svg(path, "--plot")?;
    let root = boxd(&claim["tiles"]["root"]);
    let code = claim["tiles"]["tree"].as_str().ok_or("no tile tree")?;
    let tiles: Vec<(Boxd, u8)> = decode(&root, code)
        .ok_or("the tile tree does not parse")?
        .into_iter()
        .filter(|(_, l)| *l != b's')
        .collect();
    let records = claim["tiles"]["records"]
        .as_array()
        .ok_or("no tile records")?;
    let chosen = match at {
        Some(p) => tiles
            .iter()
            .position(|(b, _)| {
                p.len() == b.dims() && (0..b.dims()).all(|d| b.lo[d] <= p[d] && p[d] <= b.hi[d])
            })
            .ok_or("--at lies in no tile of the claim")?,
        None => tiles.iter().position(|(_, l)| *l != b'c').unwrap_or(0),
    };
    let (tile, _) = &tiles[chosen];
    let status = records[chosen]["status"].as_str().unwrap_or("");
    // A certified tile's covers are in its record; those of a tile that is not are informative
    // (kept while small), with its data: a refuted tile's in its record, an undecided one's
    // (what it tried) in the informative entry.
    let note = &notes["tiles"][chosen];
    let record = &match status {
        "certified" => records[chosen].clone(),
        _ => {
            let data = match &records[chosen]["data"] {
                Value::Null => note["data"].clone(),
                d => d.clone(),
            };
            json!({"data": data, "covers": note["covers"].as_array().cloned().unwrap_or_default()})
        }
    };
    let mid: Vec<f64> = (0..tile.dims())
        .map(|d| 0.5 * (tile.lo[d] + tile.hi[d]))
        .collect();
    let params = model.parameter_names();
    // Every leaf of every cover, as a polygon in the (axes.0, axes.1) plane.
    let far = 1e6;
    let mut shapes: Vec<(Vec<(f64, f64)>, u8)> = Vec::new();
    for cover in record["covers"].as_array().ok_or("no covers")? {
        let place_name = cover["place"].as_str().unwrap_or("state");
        let croot = boxd(&cover["root"]);
        if place_name == "ellipsoid" {
            // The ellipsoid's coordinates y = Lᵀ(x − c): drawn as the states c + L⁻ᵀy at the
            // tile's middle (floating point; the picture is informative). An attraction
            // claim's target ellipsoid (its centre is the `into` claim's) is not drawn.
            if claim["spec"]["center"].is_null() && claim["spec"]["fixed-point"].is_null() {
                continue;
            }
            let to_state = ellipsoid_states(model, claim, record, &mid)?;
            let map = |y: &[f64]| {
                let x = to_state(y);
                Some([x[axes.0], x[axes.1]])
            };
            for (b, letter) in decode(&croot, cover["tree"].as_str().unwrap_or(""))
                .ok_or("a cover's tree does not parse")?
            {
                let poly = outline(&map, &b, far);
                if poly.len() >= 3 {
                    shapes.push((poly, letter));
                }
            }
            continue;
        }
        let place = match model.charts.iter().position(|c| c.name == place_name) {
            Some(k) => Place::Chart(k),
            None => Place::State,
        };
        let mut inputs = coordinates(model, place);
        inputs.extend(params.clone());
        let exprs: Vec<crate::model::expr::Expr> = match place {
            Place::Chart(k) => vec![
                model.charts[k].state[axes.0].clone(),
                model.charts[k].state[axes.1].clone(),
            ],
            Place::State => vec![
                crate::model::expr::Expr::var(&model.state[axes.0].name),
                crate::model::expr::Expr::var(&model.state[axes.1].name),
            ],
        };
        let (prog, slots) = compile_function(model, &inputs, &[], &exprs).map_err(|e| e.0)?;
        let map = |y: &[f64]| -> Option<[f64; 2]> {
            let mut v: Vec<f64> = y.to_vec();
            v.extend(mid.iter().copied());
            let vals = prog.eval(&v, &[]);
            let (a, b) = (vals[slots[0] as usize], vals[slots[1] as usize]);
            (a.is_finite() && b.is_finite()).then_some([a, b])
        };
        let map_full = |y: &[f64]| -> Option<[f64; 2]> {
            match place {
                Place::State => Some([y[axes.0], y[axes.1]]),
                Place::Chart(_) => map(y),
            }
        };
        for (b, letter) in decode(&croot, cover["tree"].as_str().unwrap_or(""))
            .ok_or("a cover's tree does not parse")?
        {
            let poly = outline(&map_full, &b, far);
            if poly.len() >= 3 {
                shapes.push((poly, letter));
            }
        }
    }
    if shapes.is_empty() {
        let why = if status == "certified" {
            ""
        } else {
            " (a tile that is not certified keeps its partial cover only while it is small; `impactcert inspect` lists its undecided boxes)"
        };
        return Err(format!(
            "claim {}: tile {} ({status}) has no cover to draw in the state plane{why}",
            claim["name"].as_str().unwrap_or(""),
            chosen + 1
        ));
    }
    // The window: the undecided and refuted leaves if there are any (with a wide margin), else
    // the leaves that are not `o`, with a margin; or the one asked for.
    let finite = |p: &(f64, f64)| p.0.abs() < far && p.1.abs() < far;
    let open: Vec<(f64, f64)> = shapes
        .iter()
        .filter(|(_, l)| *l == b'x' || *l == b'r')
        .flat_map(|(p, _)| p.iter().copied())
        .filter(finite)
        .collect();
    let interesting: Vec<(f64, f64)> = if open.is_empty() {
        shapes
            .iter()
            .filter(|(_, l)| *l != b'o')
            .flat_map(|(p, _)| p.iter().copied())
            .filter(finite)
            .collect()
    } else {
        open
    };
    let pick = if interesting.is_empty() {
        shapes.iter().flat_map(|(p, _)| p.iter().copied()).collect()
    } else {
        interesting
    };
    let (mut x0, mut x1, mut y0, mut y1) = pick.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |a, p| (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1)),
    );
    if !(x0 < x1) {
        (x0, x1) = (x0 - 1.0, x0 + 1.0);
    }
    if !(y0 < y1) {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    let (mx, my) = (0.05 * (x1 - x0), 0.05 * (y1 - y0));
    let (x0, x1, y0, y1) = match window {
        Some([a, b, c, d]) => (a, b, c, d),
        None => (x0 - mx, x1 + mx, y0 - my, y1 + my),
    };
    let tile_text = (0..tile.dims())
        .map(|d| {
            let r = crate::display::range(tile.lo[d], tile.hi[d]);
            let sep = if r.starts_with('[') { "∈" } else { "=" };
            format!("{} {sep} {r}", params[d])
        })
        .collect::<Vec<_>>()
        .join(", ");
    let title = format!(
        "{} ({}): {status}, tile {tile_text}",
        claim["name"].as_str().unwrap_or(""),
        claim["kind"].as_str().unwrap_or("")
    );
    let scene = Scene {
        shapes: &shapes,
        title: &title,
        window: (x0, x1, y0, y1),
        axes: (
            model.state[axes.0].name.as_str(),
            model.state[axes.1].name.as_str(),
        ),
    };
    save(
        path,
        (1400, 900),
        |a| render(a, &scene),
        |a| render(a, &scene),
    )?;
    Ok(format!(
        "tile {} of {}, {} boxes",
        chosen + 1,
        tiles.len(),
        shapes.len()
    ))
}
