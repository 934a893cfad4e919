//! Draws a `Scene` with `plotters`: the phase plane with axes on the left, a legend column on
//! the right, the title above. SVG needs no font (the viewer lays out the text); PNG text is
//! rasterized by `raster_text` with DejaVu Sans, and a PNG is drawn without any text when the
//! font is missing.

use super::raster_text::{self, Placement};
use super::{CurveKind, ImageFormat, OrbitKind, PointKind, Pt, Scene, CANVAS};
use ab_glyph::FontRef;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width of the legend column in pixels.
const LEGEND_WIDTH: u32 = 480;
/// Height of the title block in pixels.
const TITLE_HEIGHT: u32 = 78;
/// The font family name used for every text (registered under this name for PNG).
pub(super) const FAMILY: &str = "sans-serif";

/// How text is drawn.
#[derive(Clone, Copy)]
enum TextMode {
    /// Written as SVG text elements.
    Svg,
    /// Rasterized with this font; glyphs it lacks are replaced.
    Png(&'static FontRef<'static>),
    /// No font: no text at all.
    None,
}

impl TextMode {
    /// The text as it should be drawn, or `None` when no text is drawn.
    fn say(self, s: &str) -> Option<String> {
        match self {
            TextMode::Svg => Some(s.to_string()),
            TextMode::Png(_) => Some(s.replace('𝒜', "A").replace('𝒦', "K")),
            TextMode::None => None,
        }
    }
}

/// The picture as file bytes.
pub fn render(scene: &Scene, format: ImageFormat) -> Result<Vec<u8>, String> {
    match format {
        ImageFormat::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, CANVAS).into_drawing_area();
                draw(&root, scene, TextMode::Svg)?;
                root.present().map_err(err)?;
            }
            Ok(svg.into_bytes())
        }
        ImageFormat::Png => {
            let mode = match raster_text::font(FAMILY) {
                Some(font) => TextMode::Png(font),
                None => TextMode::None,
            };
            render_png(scene, mode)
        }
    }
}

/// The picture as PNG bytes, with or without text.
fn render_png(scene: &Scene, mode: TextMode) -> Result<Vec<u8>, String> {
    let (w, h) = CANVAS;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, CANVAS).into_drawing_area();
        draw(&root, scene, mode)?;
        root.present().map_err(err)?;
    }
    encode_png(&rgb, CANVAS)
}

/// PNG file bytes of an 8-bit RGB pixel buffer of `size` (width, height).
pub(super) fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(err)?;
        writer.write_image_data(rgb).map_err(err)?;
    }
    Ok(out)
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Fill colour of a leaf letter.
fn leaf_colour(letter: u8) -> RGBColor {
    match letter {
        b'o' => RGBColor(226, 226, 226),
        b'b' => RGBColor(196, 230, 186),
        b'm' => RGBColor(160, 210, 232),
        b'f' => RGBColor(208, 200, 242),
        b'c' => RGBColor(250, 216, 150),
        b'x' => RGBColor(245, 130, 20),
        b'r' => RGBColor(215, 20, 28),
        b'a' => RGBColor(232, 232, 150),
        b'k' => RGBColor(244, 186, 214),
        other => OTHER_LEAVES[usize::from(other) % OTHER_LEAVES.len()],
    }
}

/// The fill of an `a` leaf of `rank` (1 … `max`): from pale (rank 1, one return to 𝒦) to deep
/// (the most returns).
fn rank_colour(rank: u32, max: u32) -> RGBColor {
    let t = if max > 1 {
        f64::from(rank.saturating_sub(1)) / f64::from(max - 1)
    } else {
        0.0
    };
    let (pale, deep) = ([240.0, 240.0, 175.0], [150.0, 150.0, 30.0]);
    let mix = |i: usize| (pale[i] + t.clamp(0.0, 1.0) * (deep[i] - pale[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// Fills for leaf letters this program does not know, chosen by the letter.
const OTHER_LEAVES: [RGBColor; 4] = [
    RGBColor(190, 226, 220),
    RGBColor(226, 200, 170),
    RGBColor(200, 214, 170),
    RGBColor(214, 190, 214),
];

/// The legend text of a leaf letter.
fn leaf_meaning(letter: u8) -> String {
    match letter {
        b'o' => "o: outside the claim's domain".into(),
        b'b' => "b: proved by one interval bound".into(),
        b'm' => "m: proved by monotonicity at the maximiser".into(),
        b'f' => "f: flight branch, conserves E, lands in 𝒜".into(),
        b'c' => "c: in β1 ∩ R and maps into 𝒦".into(),
        b'x' => "x: NOT PROVED (undecided at the depth limit)".into(),
        b'r' => "r: REFUTED: the claim provably fails at a point of the box".into(),
        b'a' => "a: orbits enter 𝒦 within its rank of returns".into(),
        b'k' => "k: inside 𝒦 for every α of the tile".into(),
        other => format!("{}: leaf kind '{}'", other as char, other as char),
    }
}

/// The canonical legend order of leaf letters: failures first.
const LEAF_ORDER: [u8; 9] = [b'r', b'x', b'k', b'c', b'a', b'm', b'f', b'b', b'o'];

/// A darker shade for box edges.
fn darker(c: RGBColor, f: f64) -> RGBColor {
    let s = |x: u8| (f64::from(x) * f) as u8;
    RGBColor(s(c.0), s(c.1), s(c.2))
}

/// Stroke colour and width of a curve kind.
fn curve_style(kind: CurveKind) -> (RGBColor, u32) {
    match kind {
        CurveKind::Guard => (RGBColor(20, 20, 20), 2),
        CurveKind::EnergyCap => (RGBColor(25, 70, 210), 3),
        CurveKind::KSet => (RGBColor(200, 0, 150), 3),
    }
}

/// Colour of an orbit kind.
fn orbit_colour(kind: OrbitKind) -> RGBColor {
    match kind {
        OrbitKind::Counterexample => RGBColor(10, 30, 110),
        OrbitKind::Periodic => RGBColor(150, 75, 0),
    }
}

/// The fill of the strip β̄ < 0 (outside 𝒜).
const OUTSIDE_A: RGBColor = RGBColor(205, 205, 205);

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws the whole picture on `root`.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene,
    mode: TextMode,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let (main, legend) = root.split_horizontally(CANVAS.0 - LEGEND_WIDTH);
    let (head, body) = main.split_vertically(TITLE_HEIGHT);
    draw_title(&head, scene, mode)?;
    let scale = [scene.units.length(), scene.units.velocity()];
    let w = scene.window;
    let mut chart = ChartBuilder::on(&body)
        .margin(14)
        .margin_right(28)
        .x_label_area_size(58)
        .y_label_area_size(78)
        .build_cartesian_2d(
            w.x[0] * scale[0]..w.x[1] * scale[0],
            w.y[0] * scale[1]..w.y[1] * scale[1],
        )
        .map_err(err)?;
    draw_mesh(root, &mut chart, scene, mode)?;
    let to = move |p: &Pt| (p[0] * scale[0], p[1] * scale[1]);
    draw_outside_a(&chart, scene, &to)?;
    draw_boxes(&chart, scene, &to)?;
    draw_curves(&chart, scene, &to)?;
    draw_orbits(root, &chart, scene, &to, mode)?;
    draw_points(root, &chart, scene, &to, mode)?;
    draw_region_labels(root, &chart, scene, &to, mode)?;
    draw_legend(&legend, scene, mode)
}

/// How a text looks and where it is anchored: size in pixels, colour, horizontal alignment
/// (the anchor's height is the text's middle), and whether it reads upward.
#[derive(Clone, Copy)]
struct Ink {
    size: u32,
    colour: RGBColor,
    align: HPos,
    upward: bool,
}

/// Text left-aligned at its anchor.
fn left(size: u32, colour: RGBColor) -> Ink {
    Ink {
        size,
        colour,
        align: HPos::Left,
        upward: false,
    }
}

/// Text centred on its anchor.
fn centred(size: u32, colour: RGBColor) -> Ink {
    Ink {
        align: HPos::Center,
        ..left(size, colour)
    }
}

/// Draws `text` at pixel `at` of `area` (SVG text element, rasterized PNG text, or nothing).
fn label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    mode: TextMode,
    text: &str,
    at: (i32, i32),
    ink: Ink,
) -> Result<(), String> {
    let Some(text) = mode.say(text) else {
        return Ok(());
    };
    match mode {
        TextMode::Png(font) => {
            let place = Placement {
                at,
                align: ink.align,
                upward: ink.upward,
            };
            let size = ink.size as f32 * 0.95;
            raster_text::draw(area, font, &text, size, ink.colour, place)
        }
        _ => {
            let font: FontDesc<'static> = (FAMILY, ink.size).into_font();
            let mut style = font
                .color(&ink.colour)
                .pos(Pos::new(ink.align, VPos::Center));
            if ink.upward {
                style = style.transform(FontTransform::Rotate270);
            }
            area.draw_text(&text, &style, at).map_err(err)
        }
    }
}

/// Breaks `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

fn draw_title<DB: DrawingBackend>(
    head: &DrawingArea<DB, Shift>,
    scene: &Scene,
    mode: TextMode,
) -> Result<(), String> {
    label(head, mode, &scene.title, (24, 22), left(24, BLACK_INK))?;
    for (i, line) in wrap(&scene.subtitle, 118).iter().take(2).enumerate() {
        let y = 48 + 20 * i as i32;
        label(head, mode, line, (24, y), left(16, RGBColor(60, 60, 60)))?;
    }
    Ok(())
}

/// Black text.
const BLACK_INK: RGBColor = RGBColor(0, 0, 0);

/// Axis descriptions: normalized units, or the display units' scales.
fn axis_descriptions(scene: &Scene) -> (String, String) {
    let u = &scene.units;
    if u.is_normalized() {
        (
            "β̄: ball height above the table at table launch (normalized: ρ̇0²/γ = 1)".into(),
            "β̄̇: ball velocity at table launch (normalized: ρ̇0 = 1)".into(),
        )
    } else {
        (
            format!(
                "β̄: ball height at table launch (length, γ = {}, ρ̇0 = {})",
                u.gravity, u.table_speed
            ),
            format!("β̄̇: ball velocity at table launch (ρ̇0 = {})", u.table_speed),
        )
    }
}

/// A tick label for `x` on an axis spanning `range`: as many decimals as the tick spacing
/// needs, and "0" rather than "-0.0".
fn tick(x: f64, range: f64) -> String {
    // plotters puts at most 12 labels at a spacing of 1, 2 or 5 times a power of ten.
    let raw = (range / 12.0).max(1e-300);
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * power);
    let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

fn draw_mesh<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut Chart<DB>,
    scene: &Scene,
    mode: TextMode,
) -> Result<(), String> {
    let ink = match mode {
        TextMode::None => TRANSPARENT,
        _ => BLACK.into(),
    };
    let numbers = TextStyle::from((FAMILY, 16).into_font()).color(&ink);
    let scale = [scene.units.length(), scene.units.velocity()];
    let size = scene.window.size();
    let x_tick = |x: &f64| tick(*x, size[0] * scale[0]);
    let y_tick = |y: &f64| tick(*y, size[1] * scale[1]);
    chart
        .configure_mesh()
        .label_style(numbers)
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    let (xd, yd) = axis_descriptions(scene);
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let below = ((xs.start + xs.end) / 2, ys.end + 44);
    label(root, mode, &xd, below, centred(18, BLACK_INK))?;
    let beside = (xs.start - 66, (ys.start + ys.end) / 2);
    let upward = Ink {
        upward: true,
        ..centred(18, BLACK_INK)
    };
    label(root, mode, &yd, beside, upward)
}

fn draw_outside_a<DB: DrawingBackend>(
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
) -> Result<(), String> {
    let w = scene.window;
    if w.x[0] >= 0.0 {
        return Ok(());
    }
    let strip = [to(&[w.x[0], w.y[0]]), to(&[0.0, w.y[1]])];
    chart
        .plotting_area()
        .draw(&Rectangle::new(strip, OUTSIDE_A.filled()))
        .map_err(err)?;
    let edge = [to(&[0.0, w.y[0]]), to(&[0.0, w.y[1]])];
    chart
        .plotting_area()
        .draw(&PathElement::new(
            edge.to_vec(),
            RGBColor(90, 90, 90).stroke_width(2),
        ))
        .map_err(err)?;
    Ok(())
}

/// Boxes narrower than this many pixels get no outline (their edges would hide their fill).
const OUTLINED_PIXELS: i32 = 7;

/// The outline of a box polygon: darker than its fill (dark red for failures), none when the box
/// is too small on screen for an outline to help.
fn box_edge<DB: DrawingBackend>(
    chart: &Chart<DB>,
    pts: &[(f64, f64)],
    letter: u8,
) -> Option<ShapeStyle> {
    let px: Vec<(i32, i32)> = pts.iter().map(|p| chart.backend_coord(p)).collect();
    let extent = |f: fn(&(i32, i32)) -> i32| {
        px.iter().map(f).max().unwrap_or(0) - px.iter().map(f).min().unwrap_or(0)
    };
    if extent(|p| p.0) < OUTLINED_PIXELS || extent(|p| p.1) < OUTLINED_PIXELS {
        return None;
    }
    Some(if matches!(letter, b'x' | b'r') {
        RGBColor(110, 0, 0).stroke_width(2)
    } else {
        darker(leaf_colour(letter), 0.72).stroke_width(1)
    })
}

fn draw_boxes<DB: DrawingBackend>(
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
) -> Result<(), String> {
    for b in &scene.boxes {
        let pts: Vec<(f64, f64)> = b.polygon.iter().map(to).collect();
        let fill = match b.rank {
            Some(rank) => rank_colour(rank, scene.max_rank),
            None => leaf_colour(b.letter),
        };
        chart
            .plotting_area()
            .draw(&Polygon::new(pts.clone(), fill.filled()))
            .map_err(err)?;
        if let Some(edge) = box_edge(chart, &pts, b.letter) {
            let mut outline = pts.clone();
            outline.push(pts[0]);
            chart
                .plotting_area()
                .draw(&PathElement::new(outline, edge))
                .map_err(err)?;
        }
    }
    for (lo, hi, letter) in &scene.cells {
        let cell = Rectangle::new([to(lo), to(hi)], leaf_colour(*letter).filled());
        chart.plotting_area().draw(&cell).map_err(err)?;
    }
    Ok(())
}

fn draw_curves<DB: DrawingBackend>(
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
) -> Result<(), String> {
    for c in &scene.curves {
        let (colour, width) = curve_style(c.kind);
        for piece in &c.pieces {
            let pts: Vec<(f64, f64)> = piece.iter().map(to).collect();
            if c.dashed {
                chart
                    .plotting_area()
                    .draw(&DashedPathElement::new(
                        pts,
                        10,
                        7,
                        colour.stroke_width(width),
                    ))
                    .map_err(err)?;
            } else {
                chart
                    .plotting_area()
                    .draw(&PathElement::new(pts, colour.stroke_width(width)))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// An arrowhead in pixels with its tip `back` pixels before `b`, pointing from `a` to `b`.
fn arrowhead(a: (i32, i32), b: (i32, i32), back: f64) -> Option<Vec<(i32, i32)>> {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = (dx * dx + dy * dy).sqrt();
    if len < back + 14.0 {
        return None;
    }
    let (ux, uy) = (dx / len, dy / len);
    let tip = (f64::from(b.0) - ux * back, f64::from(b.1) - uy * back);
    let base = (tip.0 - ux * 13.0, tip.1 - uy * 13.0);
    let (nx, ny) = (-uy * 5.5, ux * 5.5);
    let p = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
    Some(vec![
        p(tip.0, tip.1),
        p(base.0 + nx, base.1 + ny),
        p(base.0 - nx, base.1 - ny),
    ])
}

/// Arrow tips stop this many pixels before the state they point to, clear of its marker.
const ARROW_BACK: f64 = 9.0;

/// The most orbit states that get a step number written beside them.
const NUMBERED_STATES: usize = 4;

fn draw_orbits<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
    mode: TextMode,
) -> Result<(), String> {
    let w = scene.window;
    for orbit in &scene.orbits {
        let colour = orbit_colour(orbit.kind);
        let mut states = orbit.states.clone();
        if orbit.closed && states.len() > 1 {
            states.push(states[0]);
        }
        for pair in states.windows(2) {
            let Some((a, b)) = super::clip_segment(pair[0], pair[1], &w) else {
                continue;
            };
            chart
                .plotting_area()
                .draw(&PathElement::new(
                    vec![to(&a), to(&b)],
                    colour.stroke_width(2),
                ))
                .map_err(err)?;
            if b == pair[1] {
                let (pa, pb) = (chart.backend_coord(&to(&a)), chart.backend_coord(&to(&b)));
                if let Some(head) = arrowhead(pa, pb, ARROW_BACK) {
                    root.draw(&Polygon::new(head, colour.filled()))
                        .map_err(err)?;
                }
            }
        }
        for (k, s) in orbit.states.iter().enumerate() {
            if !w.contains(*s) {
                continue;
            }
            let p = chart.backend_coord(&to(s));
            root.draw(&Circle::new(p, 4, colour.filled()))
                .map_err(err)?;
            if k < NUMBERED_STATES && orbit.kind == OrbitKind::Counterexample {
                let at = (p.0 + 8, p.1 - 10);
                label(root, mode, &k.to_string(), at, left(15, colour))?;
            }
        }
    }
    Ok(())
}

/// Draws one marker of `kind` centred at pixel `p`.
fn marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    kind: PointKind,
    p: (i32, i32),
) -> Result<(), String> {
    let red = RGBColor(205, 0, 0);
    match kind {
        PointKind::FixedPoint => {
            root.draw(&Circle::new(p, 7, WHITE.filled())).map_err(err)?;
            root.draw(&Circle::new(p, 5, BLACK.filled())).map_err(err)
        }
        PointKind::Subharmonic => {
            let d = 7;
            let pts = vec![
                (p.0, p.1 - d),
                (p.0 + d, p.1),
                (p.0, p.1 + d),
                (p.0 - d, p.1),
            ];
            root.draw(&Polygon::new(pts, RGBColor(120, 0, 170).filled()))
                .map_err(err)
        }
        PointKind::Counterexample => root
            .draw(&Circle::new(p, 11, red.stroke_width(3)))
            .map_err(err),
        PointKind::Witness => root
            .draw(&Cross::new(p, 5, red.stroke_width(2)))
            .map_err(err),
        PointKind::Other => root
            .draw(&TriangleMarker::new(p, 7, BLACK.filled()))
            .map_err(err),
    }
}

fn draw_points<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
    mode: TextMode,
) -> Result<(), String> {
    for pt in &scene.points {
        let p = chart.backend_coord(&to(&pt.at));
        marker(root, pt.kind, p)?;
        if !pt.tag.is_empty() {
            let at = (p.0 + 10, p.1 + 12);
            label(root, mode, &pt.tag, at, left(17, BLACK_INK))?;
        }
    }
    Ok(())
}

fn draw_region_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<DB>,
    scene: &Scene,
    to: &dyn Fn(&Pt) -> (f64, f64),
    mode: TextMode,
) -> Result<(), String> {
    let ink = RGBColor(70, 70, 70);
    for (name, at) in &scene.region_labels {
        let p = chart.backend_coord(&to(at));
        let mut look = centred(26, ink);
        if name.chars().count() > 3 {
            look = Ink {
                upward: true,
                ..centred(15, ink)
            };
        }
        label(root, mode, name, p, look)?;
    }
    Ok(())
}

/// What a legend row shows before its text.
enum Sample {
    Swatch(RGBColor, bool),
    Ramp(RGBColor, RGBColor),
    Line(RGBColor, u32, bool),
    Marker(PointKind),
    Arrow(RGBColor),
    None,
}

/// The legend rows of a scene: (sample, text).
fn legend_rows(scene: &Scene) -> Vec<(Sample, String)> {
    let mut rows = Vec::new();
    if !scene.boxes.is_empty() || !scene.cells.is_empty() {
        rows.push((Sample::None, "Boxes, by how each was proved".to_string()));
    }
    let present =
        |l: u8| scene.boxes.iter().any(|b| b.letter == l) || scene.cells.iter().any(|c| c.2 == l);
    let mut letters: Vec<u8> = LEAF_ORDER.into_iter().filter(|&l| present(l)).collect();
    let mut others: Vec<u8> = scene
        .boxes
        .iter()
        .map(|b| b.letter)
        .chain(scene.cells.iter().map(|c| c.2))
        .filter(|l| !LEAF_ORDER.contains(l))
        .collect();
    others.sort_unstable();
    others.dedup();
    letters.extend(others);
    for l in letters {
        let failed = matches!(l, b'x' | b'r');
        rows.push((Sample::Swatch(leaf_colour(l), failed), leaf_meaning(l)));
        if l == b'a' && scene.max_rank > 1 {
            let shades = [1, scene.max_rank].map(|r| rank_colour(r, scene.max_rank));
            rows.push((
                Sample::Ramp(shades[0], shades[1]),
                format!("  shade: rank 1 (pale) … {} (deep)", scene.max_rank),
            ));
        }
    }
    if !scene.cells.is_empty() {
        rows.push((
            Sample::None,
            "  (boxes under 3 px drawn as 3 px cells)".to_string(),
        ));
    }
    if !rows.is_empty() {
        rows.push((Sample::None, String::new()));
    }
    rows.push((Sample::None, "Regions".to_string()));
    if scene.window.x[0] < 0.0 {
        rows.push((
            Sample::Swatch(OUTSIDE_A, false),
            "β̄ < 0: outside 𝒜 (ball below the table)".to_string(),
        ));
    }
    for c in &scene.curves {
        let (colour, width) = curve_style(c.kind);
        rows.push((Sample::Line(colour, width, c.dashed), c.label.clone()));
    }
    let mut seen: Vec<&str> = Vec::new();
    let mut marks = Vec::new();
    for p in &scene.points {
        if !seen.contains(&p.label.as_str()) {
            seen.push(&p.label);
            marks.push((Sample::Marker(p.kind), p.label.clone()));
        }
    }
    for o in &scene.orbits {
        marks.push((Sample::Arrow(orbit_colour(o.kind)), o.label.clone()));
    }
    if !marks.is_empty() {
        rows.push((Sample::None, String::new()));
        rows.push((Sample::None, "Points and orbits".to_string()));
        rows.extend(marks);
    }
    rows
}

/// Characters per legend line.
const LEGEND_CHARS: usize = 44;

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    mode: TextMode,
) -> Result<(), String> {
    let mut y = TITLE_HEIGHT as i32 + 20;
    let x_text = 52;
    for (sample, text) in legend_rows(scene) {
        let header = matches!(sample, Sample::None) && !text.starts_with(' ');
        let lines = wrap(&text, LEGEND_CHARS);
        draw_sample(area, &sample, (12, y))?;
        for (i, line) in lines.iter().enumerate() {
            let (size, colour) = if header {
                (18, BLACK_INK)
            } else {
                (15, RGBColor(30, 30, 30))
            };
            let x = if header { 12 } else { x_text };
            let at = (x, y + 19 * i as i32);
            label(area, mode, line, at, left(size, colour))?;
        }
        y += 19 * lines.len().max(1) as i32 + 6;
    }
    Ok(())
}

/// Draws a legend sample whose left end is at `(x, y)` (vertical centre).
fn draw_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    sample: &Sample,
    (x, y): (i32, i32),
) -> Result<(), String> {
    match *sample {
        Sample::Swatch(c, failed) => {
            let r = [(x, y - 8), (x + 30, y + 8)];
            area.draw(&Rectangle::new(r, c.filled())).map_err(err)?;
            let edge = if failed {
                RGBColor(120, 0, 0).stroke_width(2)
            } else {
                darker(c, 0.72).stroke_width(1)
            };
            area.draw(&Rectangle::new(r, edge)).map_err(err)
        }
        Sample::Ramp(from, to) => {
            for i in 0..6 {
                let t = f64::from(i) / 5.0;
                let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))) as u8;
                let c = RGBColor(mix(from.0, to.0), mix(from.1, to.1), mix(from.2, to.2));
                let r = [(x + 5 * i, y - 8), (x + 5 * i + 5, y + 8)];
                area.draw(&Rectangle::new(r, c.filled())).map_err(err)?;
            }
            Ok(())
        }
        Sample::Line(c, width, dashed) => {
            let pts = vec![(x, y), (x + 30, y)];
            if dashed {
                area.draw(&DashedPathElement::new(pts, 7, 5, c.stroke_width(width)))
                    .map_err(err)
            } else {
                area.draw(&PathElement::new(pts, c.stroke_width(width)))
                    .map_err(err)
            }
        }
        Sample::Marker(kind) => marker(area, kind, (x + 15, y)),
        Sample::Arrow(c) => {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 30, y)],
                c.stroke_width(2),
            ))
            .map_err(err)?;
            let head = arrowhead((x, y), (x + 30, y), 0.0).unwrap_or_default();
            area.draw(&Polygon::new(head, c.filled())).map_err(err)
        }
        Sample::None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_wrapped_at_spaces() {
        assert_eq!(wrap("a bb ccc dddd", 6), vec!["a bb", "ccc", "dddd"]);
        assert_eq!(wrap("", 6), Vec::<String>::new());
        assert_eq!(wrap("toolongword x", 4), vec!["toolongword", "x"]);
    }

    #[test]
    fn png_glyphs_the_font_lacks_are_replaced() {
        if let Some(font) = raster_text::font(FAMILY) {
            assert_eq!(TextMode::Png(font).say("𝒦 ⊆ 𝒜").unwrap(), "K ⊆ A");
        }
        assert_eq!(TextMode::Svg.say("𝒦").unwrap(), "𝒦");
        assert!(TextMode::None.say("x").is_none());
    }

    fn small_scene() -> Scene {
        use super::super::{Curve, LabelledPoint, Orbit, Window};
        let window = Window::for_energy_cap(2.0);
        Scene {
            title: "t".into(),
            subtitle: "s".into(),
            window,
            units: crate::units::Units::default(),
            boxes: vec![super::super::BoxShape {
                polygon: vec![[0.0, -1.0], [1.0, -1.0], [1.0, 0.0]],
                letter: b'a',
                rank: Some(2),
            }],
            max_rank: 3,
            cells: vec![([0.5, -2.0], [0.51, -1.99], b'x')],
            curves: vec![Curve {
                label: "∂β2".into(),
                pieces: vec![vec![[0.0, 1.0], [2.0, 0.0]]],
                kind: CurveKind::Guard,
                dashed: true,
            }],
            orbits: vec![Orbit {
                label: "o".into(),
                states: vec![[0.2, -1.5], [1.0, -0.5], [0.5, -0.6]],
                closed: true,
                kind: OrbitKind::Periodic,
            }],
            points: vec![LabelledPoint {
                label: "e1".into(),
                tag: "e1".into(),
                at: [0.5, -0.6],
                kind: PointKind::FixedPoint,
            }],
            region_labels: vec![("β1".into(), [1.0, -1.0])],
        }
    }

    #[test]
    fn a_png_without_a_font_is_drawn_without_text() {
        let png = render_png(&small_scene(), TextMode::None).unwrap();
        assert_eq!(&png[..4], b"\x89PNG");
        let svg = String::from_utf8(render(&small_scene(), ImageFormat::Svg).unwrap()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("\n∂β2\n") && svg.contains("\nt\n"));
    }

    #[test]
    fn tick_labels_have_the_decimals_their_spacing_needs() {
        assert_eq!(tick(-0.0001, 5.0), "0");
        assert_eq!(tick(-1.5, 5.0), "-1.5");
        assert_eq!(tick(0.01, 0.085), "0.01");
        assert_eq!(tick(0.2, 1.6), "0.2");
        assert_eq!(tick(20.0, 100.0), "20");
    }

    #[test]
    fn arrowheads_point_along_the_segment() {
        let h = arrowhead((0, 0), (100, 0), 5.0).unwrap();
        assert_eq!(h[0], (95, 0));
        assert!(h[1].0 < 95 && h[2].0 < 95 && h[1].1 == -h[2].1);
        assert!(arrowhead((0, 0), (10, 0), 5.0).is_none());
    }
}
