//! `puck --sweep --map`: the task-plane map, one rectangle per cell in the (x*/h, α) plane (x*
//! when h is a range), a certified cell coloured by its proved ż half-width and labelled with
//! it, an undecided or refuted cell marked as such. The picture is informative; each cell's
//! certificate holds its proof.

use super::save;
use crate::cli::task_map::Cell;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// An error now rather than after the proofs: the extension, a font, and a directory the
/// picture can be written to.
pub fn check_path(path: &Path) -> Result<(), String> {
    super::is_svg(path, "--map")?;
    super::need_font().map_err(|e| format!("--map: {e}"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let probe = dir.join(".impactcert-map.probe");
    std::fs::write(&probe, b"")
        .map_err(|e| format!("--map {}: cannot write there: {e}", path.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

const UNDECIDED: RGBColor = RGBColor(250, 160, 40);
const REFUTED: RGBColor = RGBColor(220, 40, 40);

/// The colour of a fraction t ∈ [0, 1] of the largest figure: pale to dark green.
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(225.0, 20.0), mix(245.0, 110.0), mix(215.0, 60.0))
}

/// A rectangle's lower-left and upper-right corners.
type Corners = ((f64, f64), (f64, f64));

struct Scene<'a> {
    cells: &'a [Cell],
    /// A cell's rectangle in picture coordinates.
    rect: &'a dyn Fn(&Cell) -> Corners,
    window: (f64, f64, f64, f64),
    xlabel: &'a str,
    title: &'a str,
    top: f64,
}

fn render<DB: DrawingBackend>(area: DrawingArea<DB, Shift>, sc: &Scene<'_>) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    area.fill(&WHITE).map_err(|e| err(&e))?;
    let (plot_area, legend_area) = area.split_horizontally(1000);
    let (x0, x1, y0, y1) = sc.window;
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(sc.title, ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(sc.xlabel)
        .y_desc("α")
        .disable_mesh()
        .draw()
        .map_err(|e| err(&e))?;
    for c in sc.cells {
        let (a, b) = (sc.rect)(c);
        let (fill, label) = match (c.status, c.zd_percent) {
            ("certified", Some(p)) => (ramp(p / sc.top), format!("{} %", short(p))),
            ("certified", None) => (ramp(0.0), "certified".to_string()),
            ("refuted", _) => (REFUTED, "refuted".to_string()),
            _ => (UNDECIDED, "undecided".to_string()),
        };
        chart
            .draw_series(std::iter::once(Rectangle::new([a, b], fill.filled())))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [a, b],
                RGBColor(60, 60, 60).stroke_width(1),
            )))
            .map_err(|e| err(&e))?;
        let centre = (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1));
        chart
            .draw_series(std::iter::once(Text::new(
                label,
                centre,
                ("sans-serif", 14).into_font().color(&BLACK).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ),
                ),
            )))
            .map_err(|e| err(&e))?;
    }
    let figures = sc.cells.iter().any(|c| c.zd_percent.is_some());
    let lines: &[&str] = if figures {
        &[
            "informative picture: each figure is",
            "a proved lower bound of the cell's",
            "ellipsoids' zd half-width in % of |zd*|",
            "(its certificate holds the proof)",
        ]
    } else {
        &[
            "informative picture: each cell's",
            "certificate holds its proof",
        ]
    };
    for (k, l) in lines.iter().enumerate() {
        legend_area
            .draw(&Text::new(*l, (10, 40 + 20 * k as i32), ("sans-serif", 14)))
            .map_err(|e| err(&e))?;
    }
    let mut keys = if figures {
        vec![
            (ramp(1.0), format!("certified, {} %", short(sc.top))),
            (ramp(0.0), "certified, near 0 %".to_string()),
        ]
    } else {
        vec![(ramp(0.0), "certified".to_string())]
    };
    keys.push((UNDECIDED, "undecided (a limit or no rule)".to_string()));
    keys.push((REFUTED, "refuted (counterexample)".to_string()));
    for (k, (c, text)) in keys.iter().enumerate() {
        let y = 150 + 30 * k as i32;
        legend_area
            .draw(&Rectangle::new([(10, y), (30, y + 18)], c.filled()))
            .map_err(|e| err(&e))?;
        legend_area
            .draw(&Text::new(text.as_str(), (38, y + 2), ("sans-serif", 14)))
            .map_err(|e| err(&e))?;
    }
    area.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A figure with three significant digits, rounded down (it labels a lower bound).
fn short(p: f64) -> String {
    crate::display::directed(p, 3, crate::display::Dir::Down)
}

/// Draws the map of `cells`, whose α and x* edges are `edges`, with `figure` naming the shown
/// figure (none: the statuses only), into `path`.
pub fn draw(
    cells: &[Cell],
    edges: (&[f64], &[f64]),
    figure: Option<&str>,
    path: &Path,
) -> Result<(), String> {
    let (ea, ex) = edges;
    let h = cells
        .first()
        .map_or((1.0, 1.0), |c| (c.params.lo[2], c.params.hi[2]));
    // With one h (a decimal is read as an interval of a few ulps) the cells are cells of x*/h
    // (a picture coordinate; rounding is immaterial).
    let per_h = h.1 - h.0 <= 1e-12 * h.0.abs();
    let scale = if per_h { 1.0 / h.0 } else { 1.0 };
    let rect = |c: &Cell| {
        (
            (c.params.lo[1] * scale, c.params.lo[0]),
            (c.params.hi[1] * scale, c.params.hi[0]),
        )
    };
    let pad = |lo: f64, hi: f64| {
        let m = 0.02 * (hi - lo).max(1e-9 * (1.0 + lo.abs()));
        (lo - m, hi + m)
    };
    let (x0, x1) = pad(ex[0] * scale, ex[ex.len() - 1] * scale);
    let (y0, y1) = pad(ea[0], ea[ea.len() - 1]);
    let top = cells
        .iter()
        .filter_map(|c| c.zd_percent)
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let xlabel = if per_h {
        format!("x*/h (h = {})", crate::display::range(h.0, h.1))
    } else {
        format!("x* (h ∈ {})", crate::display::range(h.0, h.1))
    };
    let title = format!(
        "puck task plane, one gain per cell — {}",
        figure.unwrap_or("claim status")
    );
    let scene = Scene {
        cells,
        rect: &rect,
        window: (x0, x1, y0, y1),
        xlabel: &xlabel,
        title: &title,
        top,
    };
    save(
        path,
        (1400, 900),
        |a| render(a, &scene),
        |a| render(a, &scene),
    )
}
