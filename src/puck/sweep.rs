//! `impactcert puck --sweep`: a map of the task plane. By the scaling lemma the certified
//! ż half-width (as a percentage of |ż*|) depends only on x*/h, α, the spectrum and the plane
//! in units of h, so a grid of (x*/h, α) covers every task. For each grid point the containment
//! radius is certified for the `--poles` spectrum and for the best spectrum of a small search
//! (`CANDIDATES`), with the default plane [0, 2x*] × [−h/2, 3h/2] and reduced budgets; the
//! table goes to `puck_sweep.csv` and the plot to `puck_sweep.svg` and `puck_sweep.png`.

use super::analysis::{self, Settings};
use super::cli::{default_plane, Request};
use super::poles::{format_pole, Pole};
use super::task::Task;
use crate::cli::Format;
use crate::error::Error;
use crate::prover::Progress;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::json;
use std::fmt::Write;
use std::path::Path;

/// The spectra of the small search (besides `--poles`), as (re, im).
pub const CANDIDATES: [[Pole; 4]; 5] = [
    [[0.05, 0.0], [0.1, 0.0], [0.15, 0.0], [0.2, 0.0]],
    [[0.2, 0.0], [0.3, 0.0], [0.4, 0.0], [0.5, 0.0]],
    [[0.5, 0.0], [0.6, 0.0], [0.7, 0.0], [0.8, 0.0]],
    [[-0.3, 0.0], [-0.1, 0.0], [0.1, 0.0], [0.3, 0.0]],
    [[0.2, 0.2], [0.2, -0.2], [0.1, 0.0], [0.3, 0.0]],
];

/// A spectrum as text.
pub fn format_poles(p: &[Pole; 4]) -> String {
    p.iter()
        .map(|&q| format_pole(q))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Leaf budget of one radius attempt in the sweep.
pub const SWEEP_MAX_LEAVES: u64 = 1 << 13;
/// Bisection steps in the sweep.
pub const SWEEP_BISECTION_STEPS: u32 = 5;

/// One grid point.
#[derive(Clone, Debug)]
pub struct Cell {
    /// x*/h.
    pub ratio: f64,
    /// α.
    pub alpha: f64,
    /// Certified ż half-width (%) for the `--poles` spectrum (0 if none).
    pub default_percent: f64,
    /// The best certified ż half-width (%) over `--poles` and `CANDIDATES`, and its spectrum.
    pub best_percent: f64,
    /// The spectrum that achieved `best_percent`.
    pub best_poles: [Pole; 4],
}

fn certified_percent(t: Task, s: &Settings) -> f64 {
    let a = analysis::analyse(t, s, &Progress::hidden());
    a.containment
        .as_ref()
        .and_then(|c| {
            c.search
                .certified
                .as_ref()
                .map(|p| c.zdot_halfwidth_percent(p.r))
        })
        .unwrap_or(0.0)
}

/// Computes the grid (rows: α, columns: x*/h, in the given order).
pub fn grid(req: &Request, ratios: &[f64], alphas: &[f64], progress: &Progress) -> Vec<Cell> {
    let h = req.task.h;
    let mut cells = Vec::new();
    for &alpha in alphas {
        for &ratio in ratios {
            let t = Task {
                alpha,
                x: ratio * h,
                h,
            };
            let mut s = req.settings.clone();
            s.plane = default_plane(t.x, t.h);
            s.outer = false;
            s.param_box = None;
            s.max_leaves = s.max_leaves.min(SWEEP_MAX_LEAVES);
            s.bisection_steps = s.bisection_steps.min(SWEEP_BISECTION_STEPS);
            let default_percent = certified_percent(t, &s);
            let (mut best_percent, mut best_poles) = (default_percent, s.poles);
            for poles in CANDIDATES.iter().filter(|p| **p != req.settings.poles) {
                let mut sc = s.clone();
                sc.poles = *poles;
                let v = certified_percent(t, &sc);
                if v > best_percent {
                    best_percent = v;
                    best_poles = *poles;
                }
            }
            progress.advance(0.0);
            cells.push(Cell {
                ratio,
                alpha,
                default_percent,
                best_percent,
                best_poles,
            });
        }
    }
    cells
}

/// The CSV table.
pub fn csv(cells: &[Cell]) -> String {
    let mut s = String::from(
        "x_over_h,alpha,default_zdot_halfwidth_percent,best_zdot_halfwidth_percent,best_poles\n",
    );
    for c in cells {
        let _ = writeln!(
            s,
            "{},{},{:.6},{:.6},{}",
            c.ratio,
            c.alpha,
            c.default_percent,
            c.best_percent,
            format_poles(&c.best_poles)
        );
    }
    s
}

const SIZE: (u32, u32) = (1100, 700);

/// The paper's levels drawn as reference lines: (level %, label, dash, gap), each with its own
/// dash pattern, the same in the plot and in the legend.
const REFERENCES: [(f64, &str, u32, u32); 2] = [
    (2.0, "paper: containment ≤ 2 %", 2, 4),
    (
        3.0,
        "paper: attraction diameter ≤ 6 % (half-width 3 %)",
        14,
        6,
    ),
];

/// A linear axis (here of log10(x*/h)) whose ticks are given points (the grid's values).
struct TickAxis {
    range: std::ops::Range<f64>,
    ticks: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for TickAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.range.start) / (self.range.end - self.range.start);
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold points only: no light mesh lines between the grid values.
        if hint.weight().allow_light_points() && hint.bold_points() < hint.max_num_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.clone()
    }
}

/// Width in pixels of the legend's line samples (long enough to show a dash pattern).
const LEGEND_SAMPLE: i32 = 40;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    cells: &[Cell],
    ratios: &[f64],
    alphas: &[f64],
    poles: &[Pole; 4],
    text: bool,
) -> Result<(), String> {
    use plotters::element::DashedPathElement;
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let ymax = cells
        .iter()
        .map(|c| c.best_percent.max(c.default_percent))
        .fold(3.5f64, f64::max)
        * 1.35;
    // The x axis is log10(x*/h), with its ticks at the grid's values of x*/h, labelled with
    // them.
    let lg = |q: f64| q.log10();
    let (x0, x1) = (
        lg(ratios.iter().cloned().fold(f64::INFINITY, f64::min)) - 0.1,
        lg(ratios.iter().cloned().fold(0.0, f64::max)) + 0.1,
    );
    let ticks: Vec<f64> = ratios.iter().map(|&q| lg(q)).collect();
    let tick_label = |v: &f64| {
        ratios
            .iter()
            .min_by(|a, b| (lg(**a) - v).abs().total_cmp(&(lg(**b) - v).abs()))
            .map_or(String::new(), |q| format!("{q}"))
    };
    let mut builder = ChartBuilder::on(root);
    builder.margin(20);
    if text {
        builder
            .caption(
                "Certified attraction half-width along ż over the task plane (x*/h, α)",
                ("sans-serif", 20),
            )
            .x_label_area_size(50)
            .y_label_area_size(70);
    }
    let mut chart = builder
        .build_cartesian_2d(
            TickAxis {
                range: x0..x1,
                ticks,
            },
            0.0..ymax,
        )
        .map_err(e)?;
    if text {
        chart
            .configure_mesh()
            .x_desc("x*/h (log scale)")
            .x_label_formatter(&tick_label)
            .y_desc("certified ż half-width, % of |ż*|")
            .y_label_formatter(&|v| format!("{v}"))
            .label_style(("sans-serif", 16))
            .light_line_style(WHITE)
            .draw()
            .map_err(e)?;
    } else {
        chart.configure_mesh().disable_mesh().draw().map_err(e)?;
    }
    let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
    if text {
        // The two marker styles, in black, before the colours of α.
        let w = LEGEND_SAMPLE;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(format!("filled, solid: poles {}", format_poles(poles)))
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (w, 0)], BLACK.stroke_width(2))
                    + Circle::new((w / 2, 0), 4, BLACK.filled())
            });
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label("open, dashed: best of a small search of spectra")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + DashedPathElement::new(vec![(0, 0), (w, 0)], 8, 5, BLACK.stroke_width(2))
                    + Circle::new((w / 2, 0), 4, BLACK.stroke_width(2))
            });
    }
    for (k, &alpha) in alphas.iter().enumerate() {
        let col = colours[k % colours.len()];
        let row: Vec<&Cell> = cells.iter().filter(|c| c.alpha == alpha).collect();
        let series = chart
            .draw_series(std::iter::once(PathElement::new(
                row.iter()
                    .map(|c| (lg(c.ratio), c.default_percent))
                    .collect::<Vec<_>>(),
                col.stroke_width(2),
            )))
            .map_err(e)?;
        if text {
            series.label(format!("α = {alpha}")).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], col.stroke_width(2))
            });
        }
        chart
            .draw_series(
                row.iter()
                    .map(|c| Circle::new((lg(c.ratio), c.default_percent), 4, col.filled())),
            )
            .map_err(e)?;
        chart
            .draw_series(
                row.iter()
                    .map(|c| Circle::new((lg(c.ratio), c.best_percent), 4, col.stroke_width(2))),
            )
            .map_err(e)?;
        for w in row.windows(2) {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![
                        (lg(w[0].ratio), w[0].best_percent),
                        (lg(w[1].ratio), w[1].best_percent),
                    ],
                    8,
                    5,
                    col.stroke_width(2),
                )))
                .map_err(e)?;
        }
    }
    let grey = RGBColor(90, 90, 90);
    for (level, label, dash, gap) in REFERENCES {
        let s = chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(x0, level), (x1, level)],
                dash,
                gap,
                grey.stroke_width(2),
            )))
            .map_err(e)?;
        if text {
            s.label(label).legend(move |(x, y)| {
                DashedPathElement::new(
                    vec![(x, y), (x + LEGEND_SAMPLE, y)],
                    dash,
                    gap,
                    grey.stroke_width(2),
                )
            });
            chart
                .draw_series(std::iter::once(Text::new(
                    label.trim_start_matches("paper: ").to_string(),
                    (x0 + 0.02 * (x1 - x0), level + 0.015 * ymax),
                    ("sans-serif", 14)
                        .into_font()
                        .color(&grey)
                        .pos(Pos::new(HPos::Left, VPos::Bottom)),
                )))
                .map_err(e)?;
        }
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .legend_area_size(LEGEND_SAMPLE + 8)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// SVG bytes of the plot.
pub fn svg(
    cells: &[Cell],
    ratios: &[f64],
    alphas: &[f64],
    poles: &[Pole; 4],
) -> Result<Vec<u8>, String> {
    let text = crate::plot::sans_serif_registered();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        draw(&root, cells, ratios, alphas, poles, text)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(s.into_bytes())
}

/// PNG bytes of the plot; its text uses DejaVu Sans loaded at run time (no text if missing).
pub fn png(
    cells: &[Cell],
    ratios: &[f64],
    alphas: &[f64],
    poles: &[Pole; 4],
) -> Result<Vec<u8>, String> {
    let text = crate::plot::sans_serif_registered();
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, cells, ratios, alphas, poles, text)?;
        root.present().map_err(|e| e.to_string())?;
    }
    crate::plot::encode_png(&rgb, SIZE)
}

/// Runs the sweep; exit code 0 (the sweep reports, it certifies nothing as a whole).
pub fn run(
    req: &Request,
    ratios: &[f64],
    alphas: &[f64],
    out: &Path,
    format: Format,
) -> Result<i32, Error> {
    let progress = Progress::new(0.0, ratios.len() * alphas.len(), "impactcert puck --sweep");
    let cells = grid(req, ratios, alphas, &progress);
    progress.finish();
    let poles = req.settings.poles;
    let table = csv(&cells);
    let paths = [
        out.join("puck_sweep.csv"),
        out.join("puck_sweep.svg"),
        out.join("puck_sweep.png"),
    ];
    crate::certificate::write_creating_dir(&paths[0], table.as_bytes())?;
    let plot_error = |m: String| {
        Error::input(format!(
            "plot: {m} (the table {} was written)",
            paths[0].display()
        ))
    };
    let svg = svg(&cells, ratios, alphas, &poles).map_err(plot_error)?;
    let png = png(&cells, ratios, alphas, &poles).map_err(plot_error)?;
    crate::certificate::write_creating_dir(&paths[1], &svg)?;
    crate::certificate::write_creating_dir(&paths[2], &png)?;
    match format {
        Format::Text => {
            let mut text = table;
            for p in &paths {
                text.push_str(&format!("wrote {}\n", p.display()));
            }
            crate::cli::emit(&text);
        }
        Format::Json => {
            let doc = json!({
                "cells": cells.iter().map(|c| json!({
                    "x_over_h": c.ratio, "alpha": c.alpha,
                    "default_zdot_halfwidth_percent": c.default_percent,
                    "best_zdot_halfwidth_percent": c.best_percent, "best_poles": format_poles(&c.best_poles),
                })).collect::<Vec<_>>(),
                "files": paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            });
            crate::cli::emit(&(serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"));
        }
    }
    Ok(0)
}
