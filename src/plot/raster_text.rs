//! Text for PNG pictures: DejaVu Sans, loaded at run time from the first of `FONT_PATHS` that
//! exists, laid out and rasterized with `ab_glyph`.
//!
//! plotters' own bitmap text drops each glyph's left side bearing, which puts combining marks
//! (the macron and dot of β̄̇) beside their letter instead of over it; here every glyph is drawn
//! at its own pixel bounds, so they sit where the font puts them. The same font is registered
//! with plotters for the axis numbers.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;
use std::sync::OnceLock;

/// Where DejaVu Sans is looked for (Debian/Ubuntu first, then Arch and Fedora).
pub const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];

/// The font, loaded once (and registered with plotters under `family`); `None` when no font
/// file exists or none parses.
pub fn font(family: &str) -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| {
        FONT_PATHS.iter().find_map(|path| {
            let bytes = std::fs::read(path).ok()?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            let font = FontRef::try_from_slice(bytes).ok()?;
            plotters::style::register_font(family, FontStyle::Normal, bytes).ok()?;
            Some(font)
        })
    })
    .as_ref()
}

/// How a text is placed: its anchor point is its left end, centre or right end horizontally and
/// its vertical middle; `upward` turns it a quarter turn counter-clockwise (read bottom to top).
#[derive(Clone, Copy)]
pub struct Placement {
    /// The anchor, in pixels of the area.
    pub at: (i32, i32),
    /// Horizontal alignment along the reading direction.
    pub align: HPos,
    /// Rotated to read upward.
    pub upward: bool,
}

/// Whether `c` is a combining diacritical mark (U+0300–U+036F), drawn over the letter before it.
fn combining(c: char) -> bool {
    ('\u{300}'..='\u{36f}').contains(&c)
}

/// Where marks are stacked over the current letter: its horizontal centre and the top of the
/// letter and the marks already on it (pixels, y down).
#[derive(Clone, Copy)]
struct Stack {
    centre: f32,
    top: f32,
}

/// The glyph coverage of `text` at `size` pixels, as (x, y, coverage) in text space: x along
/// the line from its left end, y down from the line's vertical middle; and the line's width.
///
/// The font has no mark positioning table that ab_glyph reads, so a combining mark is centred
/// over its letter and raised above the letter (and the marks before it) when they overlap:
/// the macron of β̄ would otherwise cut through the β's ascender.
fn rasterize(font: &FontRef<'static>, text: &str, size: f32) -> (Vec<(f32, f32, f32)>, f32) {
    let scale = PxScale::from(size);
    let scaled = font.as_scaled(scale);
    let middle = (scaled.ascent() + scaled.descent()) / 2.0;
    let gap = (size / 16.0).max(1.0);
    let mut caret = 0.0f32;
    let mut prev = None;
    let mut stack: Option<Stack> = None;
    let mut pixels = Vec::new();
    for ch in text.chars() {
        let id = scaled.glyph_id(ch);
        if let Some(p) = prev {
            caret += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(scale, ab_glyph::point(caret, 0.0));
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (mut dx, mut dy) = (0.0, 0.0);
            match stack.as_mut().filter(|_| combining(ch)) {
                Some(st) => {
                    dx = st.centre - (b.min.x + b.max.x) / 2.0;
                    dy = (st.top - gap - b.max.y).min(0.0);
                    st.top = st.top.min(b.min.y + dy);
                }
                None => {
                    stack = Some(Stack {
                        centre: (b.min.x + b.max.x) / 2.0,
                        top: b.min.y,
                    });
                }
            }
            outline.draw(|x, y, c| {
                pixels.push((b.min.x + x as f32 + dx, b.min.y + y as f32 + dy + middle, c));
            });
        }
        caret += scaled.h_advance(id);
        prev = Some(id);
    }
    (pixels, caret)
}

/// Draws `text` in `colour` at `size` pixels.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    font: &FontRef<'static>,
    text: &str,
    size: f32,
    colour: RGBColor,
    place: Placement,
) -> Result<(), String> {
    let (pixels, width) = rasterize(font, text, size);
    let shift = match place.align {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    let (ax, ay) = (place.at.0 as f32, place.at.1 as f32);
    for (x, y, c) in pixels {
        if c <= 0.0 {
            continue;
        }
        let along = x + shift;
        let (px, py) = if place.upward {
            (ax + y, ay - along)
        } else {
            (ax + along, ay + y)
        };
        let p = (px.round() as i32, py.round() as i32);
        area.draw_pixel(p, &colour.mix(f64::from(c.min(1.0))))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combining_marks_sit_over_their_letter() {
        let Some(f) = font("sans-serif") else {
            return;
        };
        let (plain, w) = rasterize(f, "β", 40.0);
        let (marked, w2) = rasterize(f, "β̄", 40.0);
        assert!((w - w2).abs() < 0.5, "a combining mark has no advance");
        let right = |px: &[(f32, f32, f32)]| px.iter().map(|p| p.0).fold(f32::MIN, f32::max);
        assert!(
            right(&marked) <= right(&plain) + 4.0,
            "the macron stays over the β"
        );
        assert!(marked.len() > plain.len());
        let top = |px: &[(f32, f32, f32)]| px.iter().map(|p| p.1).fold(f32::MAX, f32::min);
        assert!(
            top(&marked) < top(&plain) - 2.0,
            "the macron is above the ascender"
        );
    }
}
