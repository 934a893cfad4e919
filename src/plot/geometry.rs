//! Plane geometry of the phase-plane picture, in sampled coordinates (β̄, β̄̇): the plotted
//! window, chart boxes as polygons, clipping to the window, and the merging of boxes too small
//! to see into grid cells.
//!
//! A box of the `impact` chart (τ, v) is the region {(τ(1 − v), v)}; for fixed v the map is
//! linear in τ and for fixed τ linear in v, so the image of a bounded box is exactly the
//! quadrilateral (a trapezoid with horizontal top and bottom) of its four mapped corners. The
//! `flight` chart (σ, v) ↦ (σ + 2(1 − v), v) is a shear, so its boxes are parallelograms.
//! Unbounded sides are first cut to a finite side whose image still covers the window, then the
//! polygon is clipped to the window (Sutherland–Hodgman). Everything here is for drawing only and
//! uses plain binary64 arithmetic: no proof depends on it.

use crate::boxes::Box2;
use crate::oscillator::charts::Chart;
use std::collections::HashMap;

/// A point (β̄, β̄̇) of the plane.
pub type Pt = [f64; 2];

/// The plotted rectangle x = β̄ ∈ [x0, x1], y = β̄̇ ∈ [y0, y1] (normalized units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// β̄ range.
    pub x: [f64; 2],
    /// β̄̇ range.
    pub y: [f64; 2],
}

impl Window {
    /// The default window for energy cap E_c: β̄ ∈ [−0.04 X, X] with X = 1.2 E_c (a strip of
    /// β̄ < 0 shows the edge of 𝒜), β̄̇ ∈ [−1.2 √(2E_c), 1.5].
    pub fn for_energy_cap(e_cap: f64) -> Window {
        let e = if e_cap.is_finite() && e_cap > 0.0 {
            e_cap
        } else {
            1.0
        };
        let x1 = 1.2 * e;
        Window {
            x: [-0.04 * x1, x1],
            y: [-1.2 * (2.0 * e).sqrt(), 1.5],
        }
    }

    /// Widens the window (with a 5% margin) so that it contains the finite point `p`; points
    /// farther than `limit` times the window's size are ignored.
    pub fn include(&mut self, p: Pt, limit: f64) {
        for (d, r) in [&mut self.x, &mut self.y].into_iter().enumerate() {
            let size = r[1] - r[0];
            let q = p[d];
            if !q.is_finite() || q < r[0] - limit * size || q > r[1] + limit * size {
                continue;
            }
            let margin = 0.05 * size;
            r[0] = r[0].min(q - margin);
            r[1] = r[1].max(q + margin);
        }
    }

    /// Width and height.
    pub fn size(&self) -> [f64; 2] {
        [self.x[1] - self.x[0], self.y[1] - self.y[0]]
    }

    /// Whether `p` lies in the closed window.
    pub fn contains(&self, p: Pt) -> bool {
        self.x[0] <= p[0] && p[0] <= self.x[1] && self.y[0] <= p[1] && p[1] <= self.y[1]
    }
}

/// The chart of a certificate's chart name.
pub fn chart_named(name: &str) -> Option<Chart> {
    match name {
        "impact" => Some(Chart::Impact),
        "flight" => Some(Chart::Flight),
        "rising" => Some(Chart::Rising),
        "sampled" => Some(Chart::Sampled),
        _ => None,
    }
}

/// The sampled state of the chart point (a, v).
pub fn to_sampled(chart: Chart, a: f64, v: f64) -> Pt {
    match chart {
        Chart::Impact => [a * (1.0 - v), v],
        Chart::Flight => [a + 2.0 * (1.0 - v), v],
        Chart::Rising | Chart::Sampled => [a, v],
    }
}

/// Intersects [lo, hi] with [lo2, hi2]; `None` if they do not meet.
fn meet(lo: f64, hi: f64, lo2: f64, hi2: f64) -> Option<[f64; 2]> {
    let (l, h) = (lo.max(lo2), hi.min(hi2));
    (l <= h).then_some([l, h])
}

/// Cuts a chart box to a bounded box whose image contains every point of the box's image that
/// lies in the window. The velocity side is the same coordinate in every chart, so it is cut to
/// the window exactly; the first side is cut to a bound beyond which no image point lies in the
/// window (|β̄| ≤ max |x|, and |σ| ≤ |β̄| + 2|1 − v| in the flight chart). For an impact box of
/// unbounded τ (never in a well-formed certificate) the cut is only approximate.
pub fn cut_chart_box(b: &Box2, w: &Window) -> Option<Box2> {
    let v = meet(b.lo[1], b.hi[1], w.y[0], w.y[1])?;
    let reach = w.x[0].abs().max(w.x[1].abs()) + 2.0 * (1.0 + w.y[0].abs().max(w.y[1].abs())) + 1.0;
    let a = meet(b.lo[0], b.hi[0], -reach, reach)?;
    Some(Box2::new(a[0], a[1], v[0], v[1]))
}

/// The polygon of a chart box in sampled coordinates, clipped to the window; `None` if no part
/// of it is in the window (or it is degenerate there).
pub fn chart_polygon(chart: Chart, b: &Box2, w: &Window) -> Option<Vec<Pt>> {
    let c = cut_chart_box(b, w)?;
    let corners = [
        (c.lo[0], c.lo[1]),
        (c.hi[0], c.lo[1]),
        (c.hi[0], c.hi[1]),
        (c.lo[0], c.hi[1]),
    ];
    let poly: Vec<Pt> = corners
        .iter()
        .map(|&(a, v)| to_sampled(chart, a, v))
        .collect();
    let clipped = clip_polygon(&poly, w);
    (clipped.len() >= 3).then_some(clipped)
}

/// Sutherland–Hodgman clipping of a convex or simple polygon to the window.
pub fn clip_polygon(poly: &[Pt], w: &Window) -> Vec<Pt> {
    // Each edge of the window as (dimension, bound, keep the side ≥ bound?).
    let edges = [
        (0, w.x[0], true),
        (0, w.x[1], false),
        (1, w.y[0], true),
        (1, w.y[1], false),
    ];
    let mut out: Vec<Pt> = poly.to_vec();
    for (d, bound, above) in edges {
        let inside = |p: &Pt| if above { p[d] >= bound } else { p[d] <= bound };
        let input = std::mem::take(&mut out);
        for (i, cur) in input.iter().enumerate() {
            let prev = input[(i + input.len() - 1) % input.len()];
            match (inside(&prev), inside(cur)) {
                (true, true) => out.push(*cur),
                (true, false) => out.push(crossing(prev, *cur, d, bound)),
                (false, true) => {
                    out.push(crossing(prev, *cur, d, bound));
                    out.push(*cur);
                }
                (false, false) => {}
            }
        }
    }
    out.dedup();
    if out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

/// The point where segment p–q crosses the line {coordinate d = bound}.
fn crossing(p: Pt, q: Pt, d: usize, bound: f64) -> Pt {
    let t = (bound - p[d]) / (q[d] - p[d]);
    let mut r = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
    r[d] = bound;
    r
}

/// Liang–Barsky clipping of the segment p–q to the window.
pub fn clip_segment(p: Pt, q: Pt, w: &Window) -> Option<(Pt, Pt)> {
    if !p.iter().chain(q.iter()).all(|x| x.is_finite()) {
        return None;
    }
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = [q[0] - p[0], q[1] - p[1]];
    for dim in 0..2 {
        let lim = if dim == 0 { w.x } else { w.y };
        for (num, den) in [(p[dim] - lim[0], -d[dim]), (lim[1] - p[dim], d[dim])] {
            if den == 0.0 {
                if num < 0.0 {
                    return None;
                }
                continue;
            }
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    let at = |t: f64| [p[0] + t * d[0], p[1] + t * d[1]];
    (t0 <= t1).then(|| (at(t0), at(t1)))
}

/// Clips a polyline to the window: the visible pieces, each with at least two points.
pub fn clip_polyline(points: &[Pt], w: &Window) -> Vec<Vec<Pt>> {
    let mut pieces: Vec<Vec<Pt>> = Vec::new();
    let mut current: Vec<Pt> = Vec::new();
    for pair in points.windows(2) {
        match clip_segment(pair[0], pair[1], w) {
            Some((a, b)) => {
                if current.last() != Some(&a) {
                    if current.len() >= 2 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current = vec![a];
                }
                current.push(b);
            }
            None => {
                if current.len() >= 2 {
                    pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        pieces.push(current);
    }
    pieces
}

/// The bounding box [[x0, x1], [y0, y1]] of a non-empty point list.
pub fn bounds(points: &[Pt]) -> [[f64; 2]; 2] {
    let mut b = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
    for p in points {
        for d in 0..2 {
            b[d][0] = b[d][0].min(p[d]);
            b[d][1] = b[d][1].max(p[d]);
        }
    }
    b
}

/// A grid cell: lower corner, upper corner, and the leaf letter it shows.
pub type Cell = (Pt, Pt, u8);

/// Boxes too small to see, merged into the cells of a regular grid over the window: each cell
/// keeps the most important leaf letter that fell into it (`priority`).
#[derive(Clone, Debug)]
pub struct CellGrid {
    window: Window,
    cells: [usize; 2],
    marks: HashMap<(usize, usize), u8>,
}

impl CellGrid {
    /// A grid of `nx` × `ny` cells over `window`.
    pub fn new(window: Window, nx: usize, ny: usize) -> CellGrid {
        CellGrid {
            window,
            cells: [nx.max(1), ny.max(1)],
            marks: HashMap::new(),
        }
    }

    /// The size of one cell.
    pub fn cell_size(&self) -> [f64; 2] {
        let s = self.window.size();
        [s[0] / self.cells[0] as f64, s[1] / self.cells[1] as f64]
    }

    /// Whether a polygon (already clipped) is smaller than a cell in both directions.
    pub fn is_small(&self, poly: &[Pt]) -> bool {
        let b = bounds(poly);
        let c = self.cell_size();
        b[0][1] - b[0][0] < c[0] && b[1][1] - b[1][0] < c[1]
    }

    /// Marks the cell containing `p` with `letter`, keeping the more important of two letters.
    pub fn mark(&mut self, p: Pt, letter: u8) {
        if !self.window.contains(p) {
            return;
        }
        let c = self.cell_size();
        let index = |d: usize, lo: f64| {
            (((p[d] - lo) / c[d]).floor().max(0.0) as usize).min(self.cells[d] - 1)
        };
        let key = (index(0, self.window.x[0]), index(1, self.window.y[0]));
        let slot = self.marks.entry(key).or_insert(letter);
        if priority(letter) > priority(*slot) {
            *slot = letter;
        }
    }

    /// The marked cells as (lower corner, upper corner, letter), sorted by priority then
    /// position (so the drawing is the same on every run).
    pub fn cells(&self) -> Vec<Cell> {
        let c = self.cell_size();
        let mut v: Vec<_> = self
            .marks
            .iter()
            .map(|(&(i, j), &letter)| {
                let lo = [
                    self.window.x[0] + i as f64 * c[0],
                    self.window.y[0] + j as f64 * c[1],
                ];
                (
                    (priority(letter), i, j),
                    (lo, [lo[0] + c[0], lo[1] + c[1]], letter),
                )
            })
            .collect();
        v.sort_by_key(|(k, _)| *k);
        v.into_iter().map(|(_, cell)| cell).collect()
    }
}

/// How strongly a leaf letter should show when boxes are merged or overlap: failures first, then
/// the proofs that carry the most information, then `o`.
pub fn priority(letter: u8) -> u8 {
    match letter {
        b'r' => 9,
        b'x' => 8,
        b'k' => 7,
        b'c' => 6,
        b'a' => 5,
        b'm' => 5,
        b'f' => 4,
        b'b' => 3,
        b'o' => 1,
        _ => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: f64 = f64::INFINITY;

    fn window() -> Window {
        Window {
            x: [0.0, 3.0],
            y: [-3.0, 1.5],
        }
    }

    fn close(a: Pt, b: Pt) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn impact_boxes_are_trapezoids_of_their_corners() {
        let b = Box2::new(0.5, 1.0, -1.0, 0.0);
        let p = chart_polygon(Chart::Impact, &b, &window()).unwrap();
        let want = [[1.0, -1.0], [2.0, -1.0], [1.0, 0.0], [0.5, 0.0]];
        assert_eq!(p.len(), 4);
        for (a, b) in p.iter().zip(want) {
            assert!(close(*a, b), "{p:?}");
        }
    }

    #[test]
    fn every_point_of_an_impact_box_maps_into_its_polygon() {
        let b = Box2::new(0.25, 1.5, -1.5, 0.5);
        let p = chart_polygon(Chart::Impact, &b, &window()).unwrap();
        for i in 0..=10 {
            for j in 0..=10 {
                let tau = 0.25 + 1.25 * f64::from(i) / 10.0;
                let v = -1.5 + 2.0 * f64::from(j) / 10.0;
                let q = to_sampled(Chart::Impact, tau, v);
                if window().contains(q) {
                    assert!(inside_convex(&p, q), "{q:?} not in {p:?}");
                }
            }
        }
    }

    /// Whether q lies in the convex polygon p (either orientation), up to rounding.
    fn inside_convex(p: &[Pt], q: Pt) -> bool {
        let cross = |a: Pt, b: Pt| (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
        let signs: Vec<f64> = (0..p.len())
            .map(|i| cross(p[i], p[(i + 1) % p.len()]))
            .collect();
        signs.iter().all(|&s| s >= -1e-12) || signs.iter().all(|&s| s <= 1e-12)
    }

    #[test]
    fn unbounded_impact_box_is_cut_to_the_window() {
        let b = Box2::new(0.0, 2.0, -INF, 1.0);
        let p = chart_polygon(Chart::Impact, &b, &window()).unwrap();
        let bb = bounds(&p);
        assert_eq!(bb, [[0.0, 3.0], [-3.0, 1.0]]);
        assert!(p.iter().all(|q| window().contains(*q)));
    }

    #[test]
    fn flight_boxes_are_sheared() {
        let b = Box2::new(0.0, 0.5, -1.0, 0.0);
        let p = chart_polygon(Chart::Flight, &b, &window()).unwrap();
        // The parallelogram (4, −1), (4.5, −1), (2.5, 0), (2, 0) cut at β̄ = 3.
        let want = [[2.0, 0.0], [2.5, 0.0], [3.0, -0.25], [3.0, -0.5]];
        assert_eq!(p.len(), 4, "{p:?}");
        assert!(
            want.iter().all(|w| p.iter().any(|q| close(*q, *w))),
            "{p:?}"
        );
        let unbounded = Box2::new(0.0, INF, -INF, 1.0);
        let p = chart_polygon(Chart::Flight, &unbounded, &window()).unwrap();
        assert_eq!(bounds(&p), [[0.0, 3.0], [-0.5, 1.0]]);
    }

    #[test]
    fn boxes_outside_the_window_have_no_polygon() {
        let w = window();
        assert!(chart_polygon(Chart::Sampled, &Box2::new(4.0, 5.0, 0.0, 1.0), &w).is_none());
        assert!(chart_polygon(Chart::Rising, &Box2::new(0.0, INF, 2.0, INF), &w).is_none());
        assert!(chart_polygon(Chart::Flight, &Box2::new(3.5, INF, -INF, 1.0), &w).is_none());
        let r = chart_polygon(Chart::Rising, &Box2::new(0.0, INF, 1.0, INF), &w).unwrap();
        assert_eq!(bounds(&r), [[0.0, 3.0], [1.0, 1.5]]);
    }

    #[test]
    fn clipping_keeps_inside_and_cuts_crossings() {
        let w = Window {
            x: [0.0, 1.0],
            y: [0.0, 1.0],
        };
        let tri = [[0.5, 0.5], [2.0, 0.5], [0.5, 2.0]];
        let c = clip_polygon(&tri, &w);
        assert!(c.iter().all(|q| w.contains(*q)));
        let bb = bounds(&c);
        assert_eq!(bb, [[0.5, 1.0], [0.5, 1.0]]);
        assert!(clip_polygon(&[[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]], &w).is_empty());
        let (a, b) = clip_segment([-1.0, 0.5], [2.0, 0.5], &w).unwrap();
        assert!(close(a, [0.0, 0.5]) && close(b, [1.0, 0.5]));
        assert!(clip_segment([-1.0, 2.0], [2.0, 2.0], &w).is_none());
        assert!(clip_segment([f64::NAN, 0.5], [0.5, 0.5], &w).is_none());
    }

    #[test]
    fn polylines_split_where_they_leave_the_window() {
        let w = Window {
            x: [0.0, 1.0],
            y: [0.0, 1.0],
        };
        let pieces = clip_polyline(
            &[[0.2, 0.2], [0.8, 0.2], [2.0, 2.0], [0.8, 0.8], [0.2, 0.8]],
            &w,
        );
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().flatten().all(|q| w.contains(*q)));
        assert!(close(pieces[1][pieces[1].len() - 1], [0.2, 0.8]));
    }

    #[test]
    fn cells_keep_the_most_important_letter() {
        let mut g = CellGrid::new(window(), 30, 45);
        g.mark([0.05, -2.95], b'b');
        g.mark([0.06, -2.96], b'x');
        g.mark([0.07, -2.97], b'o');
        g.mark([10.0, 0.0], b'r');
        let cells = g.cells();
        assert_eq!(cells.len(), 1);
        assert_eq!(cells[0].2, b'x');
        assert!(close(cells[0].0, [0.0, -3.0]));
        assert!(g.is_small(&[[0.0, 0.0], [0.05, 0.05]]));
        assert!(!g.is_small(&[[0.0, 0.0], [0.5, 0.05]]));
    }

    #[test]
    fn window_grows_to_include_points_but_not_outliers() {
        let mut w = Window::for_energy_cap(3.0);
        assert!((w.x[1] - 3.6).abs() < 1e-12);
        assert!((w.y[0] + 1.2 * 6f64.sqrt()).abs() < 1e-12);
        w.include([4.0, -1.0], 2.0);
        assert!(w.x[1] > 4.0);
        let before = w;
        w.include([1e9, 0.0], 2.0);
        w.include([f64::NAN, 0.0], 2.0);
        assert_eq!(w, before);
    }
}
