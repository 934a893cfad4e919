//! `impactcert inspect CERTIFICATE`: what a certificate claims, which claims failed, and where.
//!
//! For each failed tile it reports the counterexample boxes in sampled coordinates (β̄, β̄̇) and in
//! impact coordinates (time to collision τc, table velocity ρ̇ = 1 − τc and ball velocity
//! β̄̇ − τc at the impact, whose difference β̄̇ − 1 is the approach velocity), the violated
//! inequality with its interval values, and, for the selected tile, the certified orbit of its
//! first counterexample: the states f̄ᵏ(b̄0) enclosed by interval arithmetic, each step taking the
//! branch its guard decides. Text for people, `--format json` for programs; `--plot` hands the
//! selected tile and the orbit to `crate::plot`.

use crate::certificate::{Certificate, ClaimRecord, Counterexample, ExtF64, Status, TileRecord};
use crate::cli::{Format, InspectArgs};
use crate::display::{fmt_alpha, fmt_iv, fmt_ranges};
use crate::error::Error;
use crate::interval::{iv, pt, I, ONE};
use crate::oscillator::model;
use crate::plot::{self, Extras, ImageFormat, LabelledPoint, Orbit, OrbitKind, PointKind};
use crate::units::Units;
use serde::Serialize;
use serde_json::{json, Value};
use std::fmt::Write;

/// The tile shown in detail and drawn: indices into the certificate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Selection {
    /// Index of the claim.
    pub claim: usize,
    /// Index of the tile within the claim.
    pub tile: usize,
}

/// Chooses the claim (`name`, else the first failed claim, else the first) and its tile (the
/// one containing `alpha`, else the first failed tile, else the first).
pub fn select(
    cert: &Certificate,
    name: Option<&str>,
    alpha: Option<f64>,
) -> Result<Selection, Error> {
    let names = || {
        cert.claims
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let claim = match name {
        Some(n) => cert
            .claims
            .iter()
            .position(|c| c.name == n)
            .ok_or_else(|| {
                Error::input(format!(
                    "--claim {n}: the certificate has no such claim (it has: {})",
                    names()
                ))
            })?,
        None => cert
            .claims
            .iter()
            .position(|c| c.status == Status::Failed)
            .unwrap_or(0),
    };
    let c = cert
        .claims
        .get(claim)
        .filter(|c| !c.tiles.is_empty())
        .ok_or_else(|| Error::input("the certificate has no claim with a tile to inspect"))?;
    let tile = match alpha {
        Some(a) => c
            .tiles
            .iter()
            .position(|t| t.alpha[0] <= a && a <= t.alpha[1])
            .ok_or_else(|| {
                Error::input(format!(
                    "--alpha {a}: no tile of claim {} contains it (its tiles cover [{}, {}])",
                    c.name,
                    c.tiles[0].alpha[0],
                    c.tiles[c.tiles.len() - 1].alpha[1]
                ))
            })?,
        None => c
            .tiles
            .iter()
            .position(|t| t.status == Status::Failed)
            .unwrap_or(0),
    };
    Ok(Selection { claim, tile })
}

/// Where and how a ball of a box meets the table: enclosures of τc, ρ̇(τc) = 1 − τc, the ball's
/// velocity β̄̇ − τc and the approach velocity β̄̇ − 1 (normalized units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ImpactCoordinates {
    /// Time from the table's launch to the collision.
    pub time_to_collision: [f64; 2],
    /// Table velocity at the impact.
    pub table_velocity: [f64; 2],
    /// Ball velocity just before the impact.
    pub ball_velocity: [f64; 2],
    /// Ball minus table velocity just before the impact.
    pub relative_velocity: [f64; 2],
}

fn bounds(x: I) -> [f64; 2] {
    if x.is_empty() {
        [f64::NAN, f64::NAN]
    } else {
        // + 0.0 turns the −0 that an interval reports for a zero lower bound into 0.
        [x.inf() + 0.0, x.sup() + 0.0]
    }
}

/// The impact coordinates of collision time τ and sampled velocity v.
fn from_collision_time(tau: I, v: I) -> ImpactCoordinates {
    ImpactCoordinates {
        time_to_collision: bounds(tau),
        table_velocity: bounds(ONE - tau),
        ball_velocity: bounds(v - tau),
        relative_velocity: bounds(v - ONE),
    }
}

/// The impact coordinates of the sampled states (h, v) if every one of them is certainly hit
/// within the period (β̄̇ < 1 and τc = β̄/(1 − β̄̇) < 2).
fn from_sampled(h: I, v: I) -> Option<ImpactCoordinates> {
    if !(v.sup() < 1.0 && h.inf() >= 0.0) {
        return None;
    }
    let tau = h / (ONE - v);
    (tau.sup() < 2.0).then(|| from_collision_time(tau, v))
}

fn interval(p: &[ExtF64; 2]) -> I {
    iv(p[0].0, p[1].0)
}

/// Impact coordinates of a counterexample box: read off the chart box in the `impact` chart
/// (τ is its first coordinate), computed from the sampled box in the `sampled` chart when the
/// guard decides it, and `None` in the flight and rising charts (no impact in the period).
pub fn counterexample_impact(cx: &Counterexample) -> Option<ImpactCoordinates> {
    match cx.chart.as_str() {
        "impact" => Some(from_collision_time(
            interval(&cx.box_chart[0]),
            interval(&cx.box_chart[1]),
        )),
        "sampled" => from_sampled(interval(&cx.box_sampled[0]), interval(&cx.box_sampled[1])),
        _ => None,
    }
}

/// Impact coordinates of a counterexample's witness point, as for its box.
pub fn witness_impact(cx: &Counterexample) -> Option<ImpactCoordinates> {
    let w = cx.witness.as_ref()?;
    match cx.chart.as_str() {
        "impact" => Some(from_collision_time(pt(w.point[0]), pt(w.point[1]))),
        "sampled" => from_sampled(interval(&w.sampled[0]), interval(&w.sampled[1])),
        _ => None,
    }
}

/// The branch an orbit step took.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    /// β1: the ball is hit (f̄1).
    Impact,
    /// β2: the ball flies through the period (f̄2 = F^T).
    Flight,
    /// The enclosure meets ∂β2 or leaves 𝒜: the orbit stops.
    Undecided,
}

/// One state of a certified orbit and what happens to it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrbitStep {
    /// Enclosure of the state (β̄, β̄̇).
    pub state: [[f64; 2]; 2],
    /// Enclosure of its energy E = β̄ + β̄̇²/2.
    pub energy: [f64; 2],
    /// Whether the state certainly lies in R (E ≤ E_c(α)).
    pub in_r: bool,
    /// The branch its guard decides (absent for the last state).
    pub next: Option<Branch>,
    /// Time to collision when the branch is an impact.
    pub time_to_collision: Option<[f64; 2]>,
}

/// The certified orbit of a counterexample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CertifiedOrbit {
    /// The restitution coefficient (the witness's, else the tile's lower end).
    pub alpha: f64,
    /// "witness" or "box centre".
    pub start: &'static str,
    /// E_c(α) (lower end of its enclosure).
    pub energy_cap: f64,
    /// The states f̄ᵏ(b̄0), k = 0, 1, ….
    pub steps: Vec<OrbitStep>,
}

/// How many returns an orbit is followed for.
pub const ORBIT_RETURNS: usize = 10;

/// Follows (h, v) for up to `returns` returns at α, enclosing every state; stops early when the
/// guard g = β̄/2 + β̄̇ − 1 cannot be decided (β1: g < 0 with β̄ ≥ 0; β2: g ≥ 0, since ∂β2 ⊂ β2).
pub fn certified_orbit(h: I, v: I, alpha: f64, returns: usize) -> Vec<OrbitStep> {
    let a = pt(alpha);
    let cap = model::energy_cap(a);
    let (mut h, mut v) = (h, v);
    let mut steps = Vec::new();
    for k in 0..=returns {
        let e = model::energy(h, v);
        let g = model::impact_guard(h, v);
        let branch = if h.is_empty() || v.is_empty() || h.inf() < 0.0 {
            Branch::Undecided
        } else if g.sup() < 0.0 {
            Branch::Impact
        } else if g.inf() >= 0.0 {
            Branch::Flight
        } else {
            Branch::Undecided
        };
        let last = k == returns || branch == Branch::Undecided;
        steps.push(OrbitStep {
            state: [bounds(h), bounds(v)],
            energy: bounds(e),
            in_r: !e.is_empty() && h.inf() >= 0.0 && e.sup() <= cap.inf(),
            next: if k == returns { None } else { Some(branch) },
            time_to_collision: (branch == Branch::Impact && !last)
                .then(|| bounds(model::time_to_collision(h, v))),
        });
        if last {
            break;
        }
        (h, v) = match branch {
            Branch::Impact => model::impact_map(h, v, a),
            _ => model::flight_map(h, v),
        };
    }
    steps
}

/// The orbit of a counterexample: from its witness if it has one, else from its box's centre.
pub fn counterexample_orbit(t: &TileRecord, cx: &Counterexample) -> Option<CertifiedOrbit> {
    let (h, v, alpha, start) = match &cx.witness {
        Some(w) => (
            interval(&w.sampled[0]),
            interval(&w.sampled[1]),
            w.alpha,
            "witness",
        ),
        None => {
            let chart = plot::chart_named(&cx.chart)?;
            let b = crate::certificate::record_box(&cx.box_chart);
            let c = b.centre();
            let (h, v) = chart.to_sampled(pt(c[0]), pt(c[1]));
            (h, v, t.alpha[0], "box centre")
        }
    };
    if h.is_empty() || v.is_empty() || !(h.inf().is_finite() && v.inf().is_finite()) {
        return None;
    }
    Some(CertifiedOrbit {
        alpha,
        start,
        energy_cap: model::energy_cap(pt(alpha)).inf(),
        steps: certified_orbit(h, v, alpha, ORBIT_RETURNS),
    })
}

/// The first counterexample of the selected tile and its orbit.
fn selected_orbit(cert: &Certificate, sel: Selection) -> Option<(usize, CertifiedOrbit)> {
    let t = &cert.claims[sel.claim].tiles[sel.tile];
    t.counterexamples
        .iter()
        .enumerate()
        .find_map(|(i, cx)| counterexample_orbit(t, cx).map(|o| (i, o)))
}

/// "mid ± radius" of a tight enclosure scaled to display units.
fn fmt_pm(x: [f64; 2], scale: f64) -> String {
    let (lo, hi) = (x[0] * scale, x[1] * scale);
    let mid = 0.5 * (lo + hi) + 0.0;
    let radius = (hi - mid).max(mid - lo);
    if radius > 0.0 {
        format!("{mid:.9} ± {radius:.0e}")
    } else {
        format!("{mid:.9} ± 0")
    }
}

fn plain(p: &[ExtF64; 2]) -> [f64; 2] {
    [p[0].0, p[1].0]
}

/// The "units:" line of the report.
fn units_line(u: &Units) -> String {
    if u.is_normalized() {
        "units: normalized (γ = 1, ρ̇0 = 1, T = 2)".into()
    } else {
        format!(
            "units: γ = {}, ρ̇0 = {} (heights × {}, velocities × {}, times × {} of the normalized \
             values); inequality values are normalized",
            u.gravity,
            u.table_speed,
            u.length(),
            u.velocity(),
            u.time()
        )
    }
}

/// The lines describing one impact.
fn impact_line(i: &ImpactCoordinates, u: &Units) -> String {
    format!(
        "τc ∈ {}, table velocity ∈ {}, ball velocity ∈ {} (approach {})",
        fmt_iv(i.time_to_collision, u.time()),
        fmt_iv(i.table_velocity, u.velocity()),
        fmt_iv(i.ball_velocity, u.velocity()),
        fmt_iv(i.relative_velocity, u.velocity())
    )
}

/// The name of a chart's first coordinate.
fn chart_coordinate(chart: &str) -> &'static str {
    match chart {
        "impact" => "τ",
        "flight" => "σ",
        _ => "β̄",
    }
}

/// One counterexample, numbered `n`, indented by six spaces.
fn describe(n: usize, cx: &Counterexample, u: &Units) -> String {
    let b = &cx.box_sampled;
    let mut s = format!(
        "    #{n} {} chart, path {} ({} splits)\n      sampled: β̄ ∈ {}, β̄̇ ∈ {}\n",
        cx.chart,
        cx.path,
        cx.path.len(),
        fmt_iv(plain(&b[0]), u.length()),
        fmt_iv(plain(&b[1]), u.velocity())
    );
    match counterexample_impact(cx) {
        Some(i) => {
            let _ = writeln!(s, "      impact:  {}", impact_line(&i, u));
        }
        None => {
            let _ = writeln!(s, "      impact:  none in this period (β2)");
        }
    }
    let v = &cx.violation;
    let margin = v.lhs[1].0 - v.rhs[0].0;
    let margin = if margin.is_nan() {
        String::new()
    } else {
        format!(" (sup lhs − inf rhs = {margin:.3e})")
    };
    let _ = writeln!(s, "      violated: {}{margin}", v.describe(9));
    if let Some(w) = &cx.witness {
        let wv = &w.violation;
        let _ = writeln!(
            s,
            "      witness at α = {}: ({}, β̄̇) = ({}, {}), β̄ ∈ {}: lhs ∈ [{:.9}, {:.9}] > rhs ∈ [{:.9}, {:.9}] by ≥ {:.3e}",
            w.alpha,
            chart_coordinate(&cx.chart),
            w.point[0],
            w.point[1],
            fmt_iv(plain(&w.sampled[0]), u.length()),
            wv.lhs[0].0,
            wv.lhs[1].0,
            wv.rhs[0].0,
            wv.rhs[1].0,
            wv.lhs[0].0 - wv.rhs[1].0
        );
        if let Some(i) = witness_impact(cx) {
            let _ = writeln!(s, "        its impact: {}", impact_line(&i, u));
        }
    }
    s
}

/// How many counterexamples are shown for a tile that is not selected.
const BRIEF_COUNTEREXAMPLES: usize = 3;

/// The failed tiles of a claim, with their counterexamples (all of them for the selected tile).
fn failed_tiles(c: &ClaimRecord, selected: Option<usize>, u: &Units) -> String {
    let mut s = String::new();
    for (i, t) in c.tiles.iter().enumerate() {
        if t.status != Status::Failed {
            continue;
        }
        let boxes: u64 = t.covers.iter().map(|cv| cv.leaves).sum();
        let orbit = plot::tile_orbit(t);
        let what = match &orbit {
            Some(o) => format!(
                "refuted by a certified period-{} orbit e_{} in R (no box cover needed)",
                o.states.len(),
                o.states.len()
            ),
            None => format!(
                "{} of {}, {}",
                t.failed_leaves,
                crate::display::count(boxes, "box unproved", "boxes unproved"),
                crate::display::count(
                    t.counterexamples.len() as u64,
                    "counterexample listed",
                    "counterexamples listed"
                )
            ),
        };
        let _ = writeln!(
            s,
            "  tile {} of {}, {}: {what}",
            i + 1,
            c.tiles.len(),
            fmt_alpha(&t.alpha),
        );
        if orbit.is_none() {
            for f in &t.tile_failures {
                let _ = writeln!(s, "    tile inequality {}", f.describe(9));
            }
        }
        if let Some(orbit) = orbit {
            let states: Vec<String> = orbit
                .states
                .iter()
                .map(|p| format!("({:.6}, {:.6})", p[0] * u.length(), p[1] * u.velocity()))
                .collect();
            let _ = writeln!(
                s,
                "    certified periodic orbit (tile parameters): {}",
                states.join(" → ")
            );
        }
        let shown = if Some(i) == selected {
            t.counterexamples.len()
        } else {
            BRIEF_COUNTEREXAMPLES
        };
        for (n, cx) in t.counterexamples.iter().take(shown).enumerate() {
            s.push_str(&describe(n + 1, cx, u));
        }
        if t.counterexamples.len() > shown {
            let _ = writeln!(
                s,
                "    … {} more (select this tile with --claim {} --alpha {} to list them)",
                t.counterexamples.len() - shown,
                c.name,
                t.alpha[0]
            );
        }
    }
    s
}

/// `s` padded with spaces to `width` columns (combining marks take no column).
fn pad(s: &str, width: usize) -> String {
    let columns = s
        .chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count();
    format!("{s}{}", " ".repeat(width.saturating_sub(columns)))
}

/// The orbit as a table.
fn orbit_text(n: usize, o: &CertifiedOrbit, u: &Units) -> String {
    let mut s = format!(
        "  certified orbit of counterexample #{} (from its {}) at α = {}, E_c(α) = {:.6}:\n",
        n + 1,
        o.start,
        o.alpha,
        o.energy_cap * u.energy()
    );
    let _ = writeln!(
        s,
        "    {:>2}  {} {} {} then",
        "k",
        pad("β̄", 24),
        pad("β̄̇", 24),
        pad("E", 12)
    );
    for (k, st) in o.steps.iter().enumerate() {
        let then = match (st.next, st.time_to_collision) {
            (Some(Branch::Impact), Some(tau)) => {
                format!("impact after τc = {}", fmt_pm(tau, u.time()))
            }
            (Some(Branch::Impact), None) => "impact".into(),
            (Some(Branch::Flight), _) => "flight (no impact)".into(),
            (Some(Branch::Undecided), _) => "branch undecided: stop".into(),
            (None, _) => String::new(),
        };
        let notes = [if st.in_r { "in R" } else { "" }, then.as_str()];
        let notes: Vec<&str> = notes.into_iter().filter(|n| !n.is_empty()).collect();
        let _ = writeln!(
            s,
            "    {k:>2}  {:<24} {:<24} {:<12} {}",
            fmt_pm(st.state[0], u.length()),
            fmt_pm(st.state[1], u.velocity()),
            format!("{:.6}", st.energy[1] * u.energy()),
            notes.join("; ")
        );
    }
    s
}

/// The text report of a certificate, with the selected tile in detail.
pub fn text(cert: &Certificate, sel: Selection) -> String {
    let u = units(cert);
    let mut s = format!(
        "{} certificate (format {}), α ∈ [{}, {}], written by {}\n{}\n",
        cert.model.name,
        cert.format_version,
        cert.alpha_range[0],
        cert.alpha_range[1],
        cert.generator,
        units_line(&u)
    );
    for c in &cert.claims {
        let boxes: u64 = c
            .tiles
            .iter()
            .flat_map(|t| &t.covers)
            .map(|cv| cv.leaves)
            .sum();
        let _ = writeln!(
            s,
            "  {:<12} {:<10} {}, {}, certified α: {}",
            c.name,
            match c.status {
                Status::Certified => "certified",
                Status::Failed => "FAILED",
            },
            crate::display::count(c.tiles.len() as u64, "tile", "tiles"),
            crate::display::count(boxes, "box", "boxes"),
            fmt_ranges(&c.alpha_certified)
        );
    }
    for (ci, c) in cert.claims.iter().enumerate() {
        if c.status == Status::Failed {
            let _ = writeln!(s, "failed claim {}: {}", c.name, c.statement);
            let selected = (ci == sel.claim).then_some(sel.tile);
            s.push_str(&failed_tiles(c, selected, &u));
        }
    }
    let c = &cert.claims[sel.claim];
    let t = &c.tiles[sel.tile];
    let _ = writeln!(
        s,
        "selected: {} tile {} of {}, {} ({}; --claim and --alpha select another)",
        c.name,
        sel.tile + 1,
        c.tiles.len(),
        fmt_alpha(&t.alpha),
        match t.status {
            Status::Certified => "certified",
            Status::Failed => "failed",
        }
    );
    if let Some((n, o)) = selected_orbit(cert, sel) {
        s.push_str(&orbit_text(n, &o, &u));
    }
    s
}

/// The display units recorded in the certificate (normalized when they are not valid).
fn units(cert: &Certificate) -> Units {
    Units::new(cert.display_units.gravity, cert.display_units.table_speed).unwrap_or_default()
}

/// A counterexample as JSON, with the impact coordinates of its box and of its witness.
fn counterexample_json(cx: &Counterexample) -> Value {
    let mut v = serde_json::to_value(cx).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.insert("impact".into(), json!(counterexample_impact(cx)));
        if let Some(Value::Object(w)) = m.get_mut("witness") {
            w.insert("impact".into(), json!(witness_impact(cx)));
        }
    }
    v
}

/// The JSON report: every claim with its failed tiles and counterexamples (with impact
/// coordinates, normalized units), the selection and the orbit.
pub fn json_report(cert: &Certificate, sel: Selection, plot: Option<&std::path::Path>) -> Value {
    let claims: Vec<Value> = cert
        .claims
        .iter()
        .map(|c| {
            let failed: Vec<Value> = c
                .tiles
                .iter()
                .filter(|t| t.status == Status::Failed)
                .map(|t| {
                    json!({
                        "alpha": t.alpha,
                        "failed_leaves": t.failed_leaves,
                        "boxes": t.covers.iter().map(|cv| cv.leaves).sum::<u64>(),
                        "tile_failures": t.tile_failures,
                        "parameters": t.parameters,
                    })
                })
                .collect();
            json!({
                "name": c.name,
                "status": c.status,
                "alpha_certified": c.alpha_certified,
                "tiles": c.tiles.len(),
                "boxes": c.tiles.iter().flat_map(|t| &t.covers).map(|cv| cv.leaves).sum::<u64>(),
                "failed_tiles": failed,
                "counterexamples": c.tiles.iter().flat_map(|t| &t.counterexamples)
                    .map(counterexample_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    let c = &cert.claims[sel.claim];
    let orbit = selected_orbit(cert, sel).map(|(n, o)| {
        let mut v = json!(o);
        if let Value::Object(m) = &mut v {
            m.insert("counterexample".into(), json!(n));
        }
        v
    });
    json!({
        "model": cert.model.name,
        "alpha_range": cert.alpha_range,
        "display_units": cert.display_units,
        "claims": claims,
        "selected": {"claim": c.name, "tile": sel.tile, "alpha": c.tiles[sel.tile].alpha},
        "orbit": orbit,
        "plot": plot.map(|p| p.display().to_string()),
    })
}

/// The orbit and its start as additions to the picture.
fn plot_extras(cert: &Certificate, sel: Selection) -> Extras {
    let mut extras = Extras::default();
    if let Some((n, o)) = selected_orbit(cert, sel) {
        let mid = |x: [f64; 2]| 0.5 * (x[0] + x[1]);
        let states: Vec<plot::Pt> = o
            .steps
            .iter()
            .map(|s| [mid(s.state[0]), mid(s.state[1])])
            .collect();
        extras.points.push(LabelledPoint {
            label: format!("b̄0: start of the orbit (counterexample #{})", n + 1),
            tag: "b̄0".into(),
            at: states[0],
            kind: PointKind::Other,
        });
        extras.orbits.push(Orbit {
            label: format!(
                "certified orbit f̄ᵏ(b̄0), k ≤ {}, α = {} (from the {})",
                states.len() - 1,
                o.alpha,
                o.start
            ),
            states,
            closed: false,
            kind: OrbitKind::Counterexample,
        });
    }
    extras
}

/// The model this program inspects.
const MODEL: &str = "relaxation-oscillator";

/// Reads the certificate; a certificate of another model (e.g. `puck`) is named as such.
fn read_certificate(path: &std::path::Path) -> Result<Certificate, Error> {
    let other_model = || -> Option<String> {
        let doc: Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
        let name = doc.get("model")?.get("name")?.as_str()?;
        (name != MODEL).then(|| name.to_string())
    };
    let result = Certificate::read(path);
    if matches!(result, Err(Error::Io { .. })) {
        return result;
    }
    match other_model() {
        Some(name) => Err(Error::Certificate {
            path: path.to_path_buf(),
            message: format!(
                "a {name} certificate: inspect reads {MODEL} certificates (check it with impactcheck; `impactcert puck` prints its report)"
            ),
        }),
        None => result,
    }
}

/// Runs `inspect`: exit 0 if every claim is certified, 1 otherwise.
pub fn run(args: &InspectArgs) -> Result<i32, Error> {
    let format = args.plot.as_deref().map(ImageFormat::of).transpose()?;
    let cert = read_certificate(&args.certificate)?;
    let sel = select(&cert, args.claim.as_deref(), args.alpha)?;
    if let (Some(path), Some(_)) = (&args.plot, format) {
        let scene = plot::scene(&cert, sel.claim, sel.tile, plot_extras(&cert, sel))?;
        plot::write(path, &scene)?;
        eprintln!("impactcert: picture written to {}", path.display());
    }
    match args.format {
        Format::Text => crate::cli::emit(&text(&cert, sel)),
        Format::Json => {
            let doc = json_report(&cert, sel, args.plot.as_deref());
            crate::cli::emit(&(serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"));
        }
    }
    let ok = cert.claims.iter().all(|c| c.status == Status::Certified);
    Ok(if ok { 0 } else { 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impact_coordinates_of_a_collision_time() {
        let i = from_collision_time(pt(0.5), pt(-1.0));
        assert_eq!(i.time_to_collision, [0.5, 0.5]);
        assert_eq!(i.table_velocity, [0.5, 0.5]);
        assert_eq!(i.ball_velocity, [-1.5, -1.5]);
        assert_eq!(i.relative_velocity, [-2.0, -2.0]);
        assert!(from_sampled(pt(3.0), pt(0.0)).is_none(), "τc = 3 ≥ T");
        assert!(from_sampled(pt(0.5), pt(1.0)).is_none(), "never hit");
        let s = from_sampled(pt(1.0), pt(-1.0)).unwrap();
        assert_eq!(s.time_to_collision, [0.5, 0.5]);
    }

    #[test]
    fn intervals_show_the_digits_that_tell_their_ends_apart() {
        assert_eq!(fmt_iv([0.5, 0.75], 1.0), "[0.500000, 0.750000]");
        assert_eq!(fmt_iv([-0.0, 1.5e-8], 1.0), "[0.0000000000, 0.0000000150]");
        assert_eq!(
            fmt_iv([1.0, 1.0 + 2e-9], 2.0),
            "[2.0000000000, 2.0000000040]"
        );
        assert_eq!(fmt_iv([2e-5, 2e-5], 1.0), "[0.0000200, 0.0000200]");
        assert_eq!(fmt_pm([0.5, 0.5 + 2e-16], 1.0), "0.500000000 ± 1e-16");
    }

    #[test]
    fn orbit_of_the_fixed_point_stays_there() {
        let a = 0.25;
        let (h, v) = model::fixed_point(a);
        let steps = certified_orbit(pt(h), pt(v), a, 4);
        assert_eq!(steps.len(), 5);
        for s in &steps {
            assert!((s.state[0][0] - h).abs() < 1e-12 && (s.state[1][1] - v).abs() < 1e-12);
            assert!(s.in_r);
        }
        assert!(steps[..4].iter().all(|s| s.next == Some(Branch::Impact)));
        assert_eq!(steps[4].next, None);
    }

    #[test]
    fn orbit_stops_where_the_guard_is_undecided() {
        // g(0, 1) = 0 exactly, but the box [0, 0.1] × [0.9, 1] straddles ∂β2.
        let steps = certified_orbit(iv(0.0, 0.1), iv(0.9, 1.0), 0.25, 5);
        assert_eq!(steps.len(), 1);
        assert_eq!(steps[0].next, Some(Branch::Undecided));
        // A high ball flies first: β̄ = 5, β̄̇ = 0 is in β2.
        let steps = certified_orbit(pt(5.0), pt(0.0), 0.25, 2);
        assert_eq!(steps[0].next, Some(Branch::Flight));
        assert_eq!(steps[1].state[0], [3.0, 3.0]);
    }
}
