//! Claims: what a model file asks to prove, as generic kinds (`proofs/certificate-format.md`,
//! "Claims"). Each kind reads its settings from the model file (`Spec::read`), states itself
//! (`statement`), proves its own exact identities when the model is loaded (`identities`), and
//! proves one parameter tile at a time (`Claim::prove_tile`), returning one of three outcomes:
//! certified, refuted (a certified counterexample), or undecided with the reason.

pub mod attraction;
pub mod basin;
pub mod controllability;
pub mod decrease;
pub mod ellipsoid;
pub mod invariance;
pub mod orbit;
pub mod place;
pub mod stable;

use crate::cover::{Boxd, Tree};
use crate::eval::context::{Loop, Place};
use crate::model::canonical;
use crate::model::expr::Expr;
use crate::model::file::{expression, ModelError};
use crate::model::Model;
use serde_json::{json, Value};

/// One side of the peak rule: V' − V = majorant + remainder, the majorant monotone along the
/// rule's coordinate (its slope, optionally given as a form, proved equal to the derivative).
#[derive(Clone, Debug, PartialEq)]
pub struct PeakSide {
    /// M, a function of the coordinate and the parameters.
    pub majorant: Expr,
    /// dM/dy, if given (else by dual numbers only).
    pub slope: Option<Expr>,
    /// R ≤ 0 on the set.
    pub remainder: Expr,
}

/// The peak rule's settings (`decrease`).
#[derive(Clone, Debug, PartialEq)]
pub struct Peak {
    /// The coordinate along which the majorants are monotone.
    pub along: String,
    /// Where the supremum is approached: a function of the parameters.
    pub at: Expr,
    /// For along ≤ at: M non-decreasing.
    pub below: PeakSide,
    /// For along ≥ at: M non-increasing.
    pub above: PeakSide,
    /// The places where the rule is used (its identities are proved there).
    pub places: Vec<Place>,
}

/// How an attraction claim is refuted: a periodic orbit through these branches.
#[derive(Clone, Debug, PartialEq)]
pub struct Refute {
    /// The branches of one period, in order.
    pub branches: Vec<String>,
    /// A first guess of the orbit's first point (functions of the parameters).
    pub seed: Vec<Expr>,
}

/// A fixed-point claim's two forms.
#[derive(Clone, Debug, PartialEq)]
pub enum FixedPoint {
    /// x*(p) is a fixed point of the open loop for the input u*(p): an exact identity (refuted
    /// where a residual component is certainly nonzero).
    Exact {
        /// x*, one expression of the parameters per state variable.
        state: Vec<Expr>,
        /// u*, one expression of the parameters per input.
        input: Vec<Expr>,
    },
    /// f − shift has a unique zero in a certified box (Krawczyk).
    Krawczyk {
        /// The branch.
        branch: String,
        /// The shift, one expression of the parameters per state variable.
        shift: Vec<Expr>,
        /// A first guess (functions of the parameters).
        seed: Vec<Expr>,
        /// Open or closed loop.
        control: Loop,
    },
}

/// The fixed point an ellipsoid is centred on.
#[derive(Clone, Debug, PartialEq)]
pub enum Center {
    /// Exact expressions of the parameters, proved a fixed point by an exact identity.
    Exact(Vec<Expr>),
    /// The fixed point of a Krawczyk `fixed-point` claim without shift (named): on each tile the
    /// centre is its certified box, which holds exactly one fixed point.
    FixedPoint(String),
}

/// A claim kind and its settings (a model has a handful: their sizes do not matter).
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Spec {
    /// V(f(x)) − V(x) ≤ B(p) < 0 on a set.
    Decrease {
        /// V, a definition.
        function: String,
        /// The set.
        set: String,
        /// B.
        bound: Expr,
        /// Where the set is covered.
        places: Vec<Place>,
        /// The peak rule.
        peak: Option<Peak>,
    },
    /// f(S) ⊆ S.
    Invariance {
        /// S.
        set: String,
        /// Where the set is covered.
        places: Vec<Place>,
    },
    /// A Lyapunov ellipsoid around a fixed point that f maps into itself, contracting it (kind
    /// `contraction`) or not necessarily (kind `ellipsoid-invariance`).
    Contraction {
        /// The fixed point.
        center: Center,
        /// The branch on the ellipsoid.
        branch: String,
        /// A set the ellipsoid must lie in.
        inside: Option<String>,
        /// Open or closed loop.
        control: Loop,
        /// The state variable along which the prover makes the ellipsoid widest (a choice of
        /// shape, not part of the statement).
        widest: Option<usize>,
        /// Kind `contraction` (f contracts the ellipsoid) rather than `ellipsoid-invariance`
        /// (f maps it into itself).
        contracts: bool,
    },
    /// Every orbit from a set enters a contraction claim's ellipsoid.
    Attraction {
        /// The set.
        set: String,
        /// The contraction claim.
        into: String,
        /// Where the set is covered.
        places: Vec<Place>,
        /// How to refute it.
        refute: Option<Refute>,
    },
    /// Every orbit from a larger ellipsoid of the same shape enters a contraction claim's
    /// ellipsoid within N returns.
    Basin {
        /// The contraction claim.
        into: String,
        /// Its loop.
        control: Loop,
    },
    /// A fixed point.
    FixedPoint(FixedPoint),
    /// Local asymptotic stability of a fixed-point claim's fixed point.
    Stable {
        /// The fixed-point claim.
        fixed_point: String,
        /// Open or closed loop.
        control: Loop,
        /// Whether that claim is a Krawczyk one (its fixed point is the one in each tile's box).
        krawczyk: bool,
    },
    /// A nonzero minor of the controllability matrix at the equilibrium.
    Controllability {
        /// 1-based columns of [B, AB, …].
        columns: Vec<usize>,
    },
}

/// A claim of a model.
#[derive(Clone, Debug)]
pub struct Claim {
    /// Its name.
    pub name: String,
    /// What the model file says it is.
    pub doc: String,
    /// Kind and settings.
    pub spec: Spec,
}

fn get_str(t: &toml::Table, key: &str, field: &str) -> Result<String, ModelError> {
    match t.get(field) {
        Some(toml::Value::String(s)) => Ok(s.clone()),
        Some(_) => Err(merr(&format!("{key}.{field}"), "expected a string")),
        None => Err(merr(&format!("{key}.{field}"), "missing")),
    }
}

fn merr(key: &str, message: impl Into<String>) -> ModelError {
    ModelError {
        key: key.to_string(),
        message: message.into(),
    }
}

fn exprs(t: &toml::Table, key: &str, field: &str, len: usize) -> Result<Vec<Expr>, ModelError> {
    let k = format!("{key}.{field}");
    let list = match t.get(field) {
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| {
                v.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| merr(&k, "expected strings"))
            })
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err(merr(&k, "expected a list of expressions")),
    };
    if list.len() != len {
        return Err(merr(
            &k,
            format!(
                "expected {len} expressions (one per state variable), got {}",
                list.len()
            ),
        ));
    }
    list.iter().map(|s| expression(s, &k)).collect()
}

/// The places a box claim covers: every chart (they cover the domain), or the state space.
fn places(model: &Model) -> Vec<Place> {
    if model.charts.is_empty() {
        vec![Place::State]
    } else {
        (0..model.charts.len()).map(Place::Chart).collect()
    }
}

fn control(t: &toml::Table, key: &str, model: &Model) -> Result<Loop, ModelError> {
    match t.get("loop").and_then(|v| v.as_str()) {
        None | Some("open") => Ok(Loop::Open),
        Some("closed") if model.equilibrium.is_some() && !model.inputs.is_empty() => {
            Ok(Loop::Closed)
        }
        Some("closed") => Err(merr(
            &format!("{key}.loop"),
            "a closed loop needs inputs and an equilibrium",
        )),
        Some(other) => Err(merr(
            &format!("{key}.loop"),
            format!("'{other}' is neither open nor closed"),
        )),
    }
}

fn only(t: &toml::Table, key: &str, allowed: &[&str]) -> Result<(), ModelError> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(merr(
                &format!("{key}.{k}"),
                format!("unknown setting (expected one of: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn set_name(model: &Model, t: &toml::Table, key: &str, field: &str) -> Result<String, ModelError> {
    let s = get_str(t, key, field)?;
    if model.set(&s).is_none() {
        return Err(merr(&format!("{key}.{field}"), format!("no set '{s}'")));
    }
    Ok(s)
}

fn branch_name(model: &Model, t: &toml::Table, key: &str) -> Result<String, ModelError> {
    match t.get("branch") {
        None if model.branches.len() == 1 => Ok(model.branches[0].name.clone()),
        None => Err(merr(&format!("{key}.branch"), "name the branch")),
        Some(_) => {
            let b = get_str(t, key, "branch")?;
            model
                .branch(&b)
                .map(|_| b.clone())
                .ok_or_else(|| merr(&format!("{key}.branch"), format!("no branch '{b}'")))
        }
    }
}

impl Spec {
    /// Reads a claim's settings.
    pub fn read(model: &Model, name: &str, t: &toml::Table) -> Result<Spec, ModelError> {
        let key = format!("claims.{name}");
        let kind = get_str(t, &key, "kind")?;
        let n = model.state.len();
        match kind.as_str() {
            "decrease" => {
                only(t, &key, &["kind", "function", "set", "bound", "peak"])?;
                let function = get_str(t, &key, "function")?;
                if model.definition(&function).is_none() {
                    return Err(merr(
                        &format!("{key}.function"),
                        format!("no definition '{function}'"),
                    ));
                }
                let peak = match t.get("peak") {
                    None => None,
                    Some(v) => {
                        let pk = format!("{key}.peak");
                        let pt = v.as_table().ok_or_else(|| merr(&pk, "expected a table"))?;
                        only(pt, &pk, &["along", "at", "below", "above", "charts"])?;
                        let side = |s: &str| -> Result<PeakSide, ModelError> {
                            let k = format!("{pk}.{s}");
                            let st = pt
                                .get(s)
                                .and_then(|v| v.as_table())
                                .ok_or_else(|| merr(&k, "expected {majorant, slope, remainder}"))?;
                            only(st, &k, &["majorant", "slope", "remainder"])?;
                            Ok(PeakSide {
                                majorant: expression(&get_str(st, &k, "majorant")?, &k)?,
                                slope: match st.get("slope") {
                                    None => None,
                                    Some(_) => Some(expression(&get_str(st, &k, "slope")?, &k)?),
                                },
                                remainder: expression(&get_str(st, &k, "remainder")?, &k)?,
                            })
                        };
                        let along = get_str(pt, &pk, "along")?;
                        if model.state_index(&along).is_none() {
                            return Err(merr(
                                &format!("{pk}.along"),
                                "the peak rule runs along a state variable",
                            ));
                        }
                        let peak_places = match pt.get("charts") {
                            None => places(model),
                            Some(toml::Value::Array(a)) => a
                                .iter()
                                .map(|v| {
                                    let name = v.as_str().unwrap_or("");
                                    model
                                        .charts
                                        .iter()
                                        .position(|c| c.name == name)
                                        .map(Place::Chart)
                                        .ok_or_else(|| {
                                            merr(
                                                &format!("{pk}.charts"),
                                                format!("no chart '{name}'"),
                                            )
                                        })
                                })
                                .collect::<Result<Vec<_>, _>>()?,
                            Some(_) => {
                                return Err(merr(
                                    &format!("{pk}.charts"),
                                    "expected a list of chart names",
                                ))
                            }
                        };
                        Some(Peak {
                            places: peak_places,
                            along,
                            at: expression(&get_str(pt, &pk, "at")?, &format!("{pk}.at"))?,
                            below: side("below")?,
                            above: side("above")?,
                        })
                    }
                };
                Ok(Spec::Decrease {
                    function,
                    set: set_name(model, t, &key, "set")?,
                    bound: expression(&get_str(t, &key, "bound")?, &format!("{key}.bound"))?,
                    places: places(model),
                    peak,
                })
            }
            "invariance" => {
                only(t, &key, &["kind", "set"])?;
                Ok(Spec::Invariance {
                    set: set_name(model, t, &key, "set")?,
                    places: places(model),
                })
            }
            kind @ ("contraction" | "ellipsoid-invariance") => {
                only(
                    t,
                    &key,
                    &[
                        "kind",
                        "center",
                        "fixed-point",
                        "branch",
                        "inside",
                        "loop",
                        "widest",
                    ],
                )?;
                let widest = match t.get("widest") {
                    None => None,
                    Some(_) => {
                        let v = get_str(t, &key, "widest")?;
                        Some(
                            model
                                .state
                                .iter()
                                .position(|s| s.name == v)
                                .ok_or_else(|| {
                                    merr(&format!("{key}.widest"), format!("no state variable {v}"))
                                })?,
                        )
                    }
                };
                let center = match (t.get("center"), t.get("fixed-point")) {
                    (Some(toml::Value::String(s)), None) if s == "equilibrium" => {
                        Center::Exact(model.equilibrium.as_ref().map(|e| e.state.clone()).ok_or_else(
                            || merr(&format!("{key}.center"), "the model has no equilibrium"),
                        )?)
                    }
                    (Some(_), None) => Center::Exact(exprs(t, &key, "center", n)?),
                    (None, Some(_)) => {
                        let fp = get_str(t, &key, "fixed-point")?;
                        let settings = model.claim(&fp).map(|c| &c.settings);
                        let krawczyk = settings.is_some_and(|c| {
                            c.get("kind").and_then(|k| k.as_str()) == Some("fixed-point")
                                && c.contains_key("branch")
                                && !c.contains_key("shift")
                        });
                        if !krawczyk {
                            return Err(merr(
                                &format!("{key}.fixed-point"),
                                format!("'{fp}' is not a fixed-point claim with a branch and no shift"),
                            ));
                        }
                        Center::FixedPoint(fp)
                    }
                    _ => {
                        return Err(merr(
                            &key,
                            "give the center (\"equilibrium\" or expressions) or a fixed-point claim, not both",
                        ))
                    }
                };
                Ok(Spec::Contraction {
                    center,
                    branch: branch_name(model, t, &key)?,
                    inside: match t.get("inside") {
                        None => None,
                        Some(_) => Some(set_name(model, t, &key, "inside")?),
                    },
                    control: control(t, &key, model)?,
                    widest,
                    contracts: kind == "contraction",
                })
            }
            "basin" => {
                only(t, &key, &["kind", "into"])?;
                let into = get_str(t, &key, "into")?;
                let target = model.claim(&into).map(|c| &c.settings);
                let Some(s) = target
                    .filter(|s| s.get("kind").and_then(|k| k.as_str()) == Some("contraction"))
                else {
                    return Err(merr(
                        &format!("{key}.into"),
                        format!("'{into}' is not a contraction claim"),
                    ));
                };
                Ok(Spec::Basin {
                    into: into.clone(),
                    control: control(s, &format!("claims.{into}"), model)?,
                })
            }
            "attraction" => {
                only(t, &key, &["kind", "set", "into", "refute"])?;
                let into = get_str(t, &key, "into")?;
                match model.claim(&into).map(|c| &c.settings) {
                    Some(s)
                        if s.get("kind").and_then(|k| k.as_str()) == Some("contraction")
                            && !s.contains_key("fixed-point") => {}
                    _ => {
                        return Err(merr(
                            &format!("{key}.into"),
                            format!("'{into}' is not a contraction claim around an exact center"),
                        ))
                    }
                }
                let refute = match t.get("refute") {
                    None => None,
                    Some(v) => {
                        let rk = format!("{key}.refute");
                        let rt = v.as_table().ok_or_else(|| merr(&rk, "expected a table"))?;
                        only(rt, &rk, &["branches", "seed"])?;
                        let branches: Vec<String> = match rt.get("branches") {
                            Some(toml::Value::Array(a)) => a
                                .iter()
                                .filter_map(|b| b.as_str().map(str::to_string))
                                .collect(),
                            _ => {
                                return Err(merr(
                                    &format!("{rk}.branches"),
                                    "expected a list of branch names",
                                ))
                            }
                        };
                        if branches.is_empty() || branches.iter().any(|b| model.branch(b).is_none())
                        {
                            return Err(merr(
                                &format!("{rk}.branches"),
                                "expected names of branches",
                            ));
                        }
                        Some(Refute {
                            branches,
                            seed: exprs(rt, &rk, "seed", n)?,
                        })
                    }
                };
                Ok(Spec::Attraction {
                    set: set_name(model, t, &key, "set")?,
                    into,
                    places: places(model),
                    refute,
                })
            }
            "fixed-point" => {
                only(t, &key, &["kind", "at", "branch", "shift", "seed", "loop"])?;
                if let Some(at) = t.get("at") {
                    let eq = model.equilibrium.as_ref().ok_or_else(|| {
                        merr(&format!("{key}.at"), "the model has no equilibrium")
                    })?;
                    return match at {
                        toml::Value::String(s) if s == "equilibrium" => {
                            Ok(Spec::FixedPoint(FixedPoint::Exact {
                                state: eq.state.clone(),
                                input: eq.input.clone(),
                            }))
                        }
                        toml::Value::Table(at) => {
                            let ak = format!("{key}.at");
                            only(at, &ak, &["state", "input"])?;
                            let state = if at.contains_key("state") {
                                exprs(at, &ak, "state", n)?
                            } else {
                                eq.state.clone()
                            };
                            let input = if at.contains_key("input") {
                                exprs(at, &ak, "input", model.inputs.len())?
                            } else {
                                eq.input.clone()
                            };
                            Ok(Spec::FixedPoint(FixedPoint::Exact { state, input }))
                        }
                        _ => Err(merr(
                            &format!("{key}.at"),
                            "expected \"equilibrium\" or {state = [...], input = [...]}",
                        )),
                    };
                }
                let shift = match t.get("shift") {
                    None => vec![Expr::int(0); n],
                    Some(_) => exprs(t, &key, "shift", n)?,
                };
                Ok(Spec::FixedPoint(FixedPoint::Krawczyk {
                    branch: branch_name(model, t, &key)?,
                    shift,
                    seed: exprs(t, &key, "seed", n)?,
                    control: control(t, &key, model)?,
                }))
            }
            "stable" => {
                only(t, &key, &["kind", "fixed-point", "loop"])?;
                let fp = get_str(t, &key, "fixed-point")?;
                match model
                    .claim(&fp)
                    .map(|c| c.settings.get("kind").and_then(|k| k.as_str()))
                {
                    Some(Some("fixed-point")) => {}
                    _ => {
                        return Err(merr(
                            &format!("{key}.fixed-point"),
                            format!("'{fp}' is not a fixed-point claim"),
                        ))
                    }
                }
                let krawczyk = model
                    .claim(&fp)
                    .is_some_and(|c| c.settings.contains_key("branch"));
                Ok(Spec::Stable {
                    fixed_point: fp,
                    control: control(t, &key, model)?,
                    krawczyk,
                })
            }
            "controllability" => {
                only(t, &key, &["kind", "columns"])?;
                if model.equilibrium.is_none() || model.inputs.is_empty() {
                    return Err(merr(
                        &key,
                        "controllability needs inputs and an equilibrium",
                    ));
                }
                let columns: Vec<usize> = match t.get("columns") {
                    Some(toml::Value::Array(a)) => a
                        .iter()
                        .filter_map(|v| v.as_integer())
                        .map(|k| k as usize)
                        .collect(),
                    _ => {
                        return Err(merr(
                            &format!("{key}.columns"),
                            "expected a list of column numbers",
                        ))
                    }
                };
                let total = n * model.inputs.len();
                if columns.len() != n || columns.iter().any(|&c| c == 0 || c > total) {
                    return Err(merr(
                        &format!("{key}.columns"),
                        format!("expected {n} column numbers in 1..={total}"),
                    ));
                }
                Ok(Spec::Controllability { columns })
            }
            other => Err(merr(
                &format!("{key}.kind"),
                format!("unknown claim kind '{other}'"),
            )),
        }
    }

    /// The kind's name.
    pub fn kind(&self) -> &'static str {
        match self {
            Spec::Decrease { .. } => "decrease",
            Spec::Invariance { .. } => "invariance",
            Spec::Contraction {
                contracts: true, ..
            } => "contraction",
            Spec::Contraction { .. } => "ellipsoid-invariance",
            Spec::Attraction { .. } => "attraction",
            Spec::Basin { .. } => "basin",
            Spec::FixedPoint(_) => "fixed-point",
            Spec::Stable { .. } => "stable",
            Spec::Controllability { .. } => "controllability",
        }
    }
}

fn place_json(model: &Model, p: &[Place]) -> Value {
    Value::Array(
        p.iter()
            .map(|&pl| Value::String(place::place_name(model, pl)))
            .collect(),
    )
}

fn loop_json(l: Loop) -> Value {
    json!(if l == Loop::Closed { "closed" } else { "open" })
}

fn infix_list(es: &[Expr]) -> String {
    es.iter()
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

impl Claim {
    /// Every claim of a model.
    pub fn all(model: &Model) -> Result<Vec<Claim>, ModelError> {
        model
            .claims
            .iter()
            .map(|d| {
                Ok(Claim {
                    name: d.name.clone(),
                    doc: d.doc.clone(),
                    spec: Spec::read(model, &d.name, &d.settings)?,
                })
            })
            .collect()
    }

    /// The canonical form of the spec.
    pub fn spec_json(&self, model: &Model) -> Value {
        let e = canonical::expr;
        match &self.spec {
            Spec::Decrease {
                function,
                set,
                bound,
                places,
                peak,
            } => json!({
                "function": function, "set": set, "bound": e(bound), "places": place_json(model, places),
                "peak": peak.as_ref().map(|p| {
                    let side = |s: &PeakSide| json!({
                        "majorant": e(&s.majorant), "slope": s.slope.as_ref().map(e), "remainder": e(&s.remainder),
                    });
                    json!({"along": p.along, "at": e(&p.at), "below": side(&p.below), "above": side(&p.above), "places": place_json(model, &p.places)})
                }),
            }),
            Spec::Invariance { set, places } => {
                json!({"set": set, "places": place_json(model, places)})
            }
            Spec::Contraction {
                center,
                branch,
                inside,
                control,
                ..
            } => {
                let mut j =
                    json!({"branch": branch, "inside": inside, "loop": loop_json(*control)});
                match center {
                    Center::Exact(c) => j["center"] = json!(c.iter().map(e).collect::<Vec<_>>()),
                    Center::FixedPoint(f) => j["fixed-point"] = json!(f),
                }
                j
            }
            Spec::Attraction {
                set,
                into,
                places,
                refute,
            } => json!({
                "set": set, "into": into, "places": place_json(model, places),
                "refute": refute.as_ref().map(|r| json!({
                    "branches": r.branches, "seed": r.seed.iter().map(e).collect::<Vec<_>>(),
                })),
            }),
            Spec::Basin { into, .. } => json!({"into": into}),
            Spec::FixedPoint(FixedPoint::Exact { state, input }) => json!({
                "at": {"state": state.iter().map(e).collect::<Vec<_>>(), "input": input.iter().map(e).collect::<Vec<_>>()},
            }),
            Spec::FixedPoint(FixedPoint::Krawczyk {
                branch,
                shift,
                seed,
                control,
            }) => json!({
                "branch": branch, "shift": shift.iter().map(e).collect::<Vec<_>>(),
                "seed": seed.iter().map(e).collect::<Vec<_>>(), "loop": loop_json(*control),
            }),
            Spec::Stable {
                fixed_point,
                control,
                ..
            } => json!({"fixed-point": fixed_point, "loop": loop_json(*control)}),
            Spec::Controllability { columns } => json!({"columns": columns}),
        }
    }

    /// The claim's statement (`proofs/certificate-format.md`).
    pub fn statement(&self) -> String {
        let all = "for every parameter value in a certified tile";
        match &self.spec {
            Spec::Decrease { function: v, set, bound, .. } => {
                format!("{all} and every state x of the set {set}: {v}(f(x)) - {v}(x) <= {bound}, and {bound} < 0")
            }
            Spec::Invariance { set, .. } => format!("{all}: f maps the set {set} into itself"),
            Spec::Contraction { center, branch, inside, contracts, .. } => format!(
                "{all}: the part K in the domain of the ellipsoid {{x : |Lᵀ(x - c)|_2 <= r}} around the fixed point {} lies in {} and in branch {branch}, {}",
                match center {
                    Center::Exact(c) => format!("c = ({})", infix_list(c)),
                    Center::FixedPoint(f) => format!("c in the tile's Krawczyk box (the only one there, proved as for claim {f})"),
                },
                inside.as_ref().map_or("the domain".to_string(), |s| format!("the set {s}")),
                if *contracts {
                    "f maps K into itself, and |f(x) - f(y)|_P <= λ |x - y|_P on K, with P = LLᵀ and λ < 1"
                } else {
                    "and f maps K into itself"
                }
            ),
            Spec::Attraction { set, into, .. } => {
                format!("{all}: every orbit of f from the set {set} enters the contracting ellipsoid of claim {into} within N returns")
            }
            Spec::Basin { into, .. } => format!(
                "{all}: every orbit of f from the part K in the domain of the ellipsoid {{x : |Lᵀ(x - c)|_2 <= R}}, c the centre of claim {into}, enters the contracting ellipsoid of claim {into} within N returns, each in its branch with the branch's conditions met, and so converges to c"
            ),
            Spec::FixedPoint(FixedPoint::Exact { state, input }) => format!(
                "x* = ({}) is a fixed point for the input u* = ({}): f(x*, u*) = x* for every parameter value where both sides are defined (exact identity)",
                infix_list(state),
                infix_list(input)
            ),
            Spec::FixedPoint(FixedPoint::Krawczyk { shift, .. }) => {
                format!("{all}: f(x) - ({}) - x has exactly one zero in the tile's box", infix_list(shift))
            }
            Spec::Stable { fixed_point, krawczyk: false, .. } => format!(
                "{all}: the Jacobian of f at the fixed point of claim {fixed_point} has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable"
            ),
            Spec::Stable { fixed_point, krawczyk: true, .. } => format!(
                "{all}: the Jacobian of f at the fixed point in the tile's Krawczyk box (the only zero there of f(x) - shift - x, proved as for claim {fixed_point}) has spectral radius < λ <= 1, so the fixed point is locally asymptotically stable"
            ),
            Spec::Controllability { columns } => format!(
                "{all}: the minor of columns ({}) of [B, AB, ..., A^(n-1)B] at the equilibrium is nonzero",
                columns.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    /// Proves the claim's own exact identities; returns their statements.
    pub fn identities(&self, model: &Model) -> Result<Vec<String>, String> {
        match &self.spec {
            Spec::Decrease { .. } => decrease::identities(model, self),
            Spec::Contraction { center, branch, .. } => {
                let mut out = match center {
                    Center::Exact(c) => orbit::center_identity(model, &self.name, c, branch)?,
                    Center::FixedPoint(_) => Vec::new(),
                };
                out.extend(orbit::affine_domain(model, &self.name)?);
                Ok(out)
            }
            _ => Ok(Vec::new()),
        }
    }
}

/// Limits of one run.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Deepest leaf of a cover.
    pub max_depth: u32,
    /// Most leaves of one cover.
    pub max_boxes: u64,
}

impl Limits {
    /// The defaults of the command line (`--max-depth`, `--max-boxes`): deep enough for the
    /// oscillator's attraction within 10⁻¹³ of α = 1/3 (`proofs/attraction.md`).
    pub const DEFAULT: Limits = Limits {
        max_depth: 96,
        max_boxes: 1 << 18,
    };
}

/// The outcome of one tile.
#[derive(Clone, Debug)]
pub enum Status {
    /// Proved for every parameter of the tile.
    Certified,
    /// A certified counterexample.
    Refuted,
    /// Neither; why.
    Undecided(String),
}

/// One cover of a tile, as the certificate records it.
#[derive(Clone, Debug)]
pub struct CoverRecord {
    /// The place.
    pub place: String,
    /// The tree.
    pub tree: Tree,
    /// Ranks of the `a` leaves (attraction).
    pub ranks: Option<String>,
}

/// What proving a tile produced.
#[derive(Clone, Debug)]
pub struct TileOutcome {
    /// The status.
    pub status: Status,
    /// The tile's data (radii, matrices, gains).
    pub data: Option<Value>,
    /// Its covers.
    pub covers: Vec<CoverRecord>,
    /// A tile-level refutation.
    pub refutation: Option<Value>,
    /// Whether splitting the tile may help.
    pub split_may_help: bool,
    /// Informative figures.
    pub notes: Value,
}

impl TileOutcome {
    /// An undecided tile without covers.
    pub fn undecided(reason: impl Into<String>, split_may_help: bool) -> Self {
        TileOutcome {
            status: Status::Undecided(reason.into()),
            data: None,
            covers: Vec::new(),
            refutation: None,
            split_may_help,
            notes: Value::Null,
        }
    }

    /// The outcome of a tile whose only proof is its covers.
    pub fn from_covers(covers: Vec<CoverRecord>, data: Option<Value>) -> Self {
        let refuted = covers.iter().any(|c| c.tree.refuted());
        let open: usize = covers.iter().map(|c| c.tree.open.len()).sum();
        let status = if refuted {
            Status::Refuted
        } else if open > 0 {
            let first = covers
                .iter()
                .flat_map(|c| c.tree.open.iter())
                .next()
                .map(|o| o.reason.clone())
                .unwrap_or_default();
            Status::Undecided(format!(
                "{open} undecided box{}; first: {first}",
                if open == 1 { "" } else { "es" }
            ))
        } else {
            Status::Certified
        };
        TileOutcome {
            split_may_help: !matches!(status, Status::Certified),
            status,
            data,
            covers,
            refutation: None,
            notes: Value::Null,
        }
    }

    /// What is kept of a tile once proved (`cert` writes no more): a certified tile keeps its
    /// covers; one that is not keeps at most [`MAX_WITNESSES`](crate::cert::MAX_WITNESSES)
    /// witnesses and [`MAX_UNDECIDED`](crate::cert::MAX_UNDECIDED) undecided leaves, and its
    /// covers' codes only when they total at most
    /// [`MAX_PARTIAL_COVER`](crate::cert::MAX_PARTIAL_COVER) characters (an informative
    /// picture of how far the proof got; `cert` writes them while the claim's allowance lasts).
    /// So memory grows with the certified covers only.
    pub fn settle(mut self) -> Self {
        if matches!(self.status, Status::Certified) {
            return self;
        }
        let small = self.covers.iter().map(|c| c.tree.code.len()).sum::<usize>()
            <= crate::cert::MAX_PARTIAL_COVER;
        let (mut witnesses, mut undecided) = (0, 0);
        for c in &mut self.covers {
            c.tree.open.retain(|o| {
                let (count, most) = if o.witness.is_some() {
                    (&mut witnesses, crate::cert::MAX_WITNESSES)
                } else {
                    (&mut undecided, crate::cert::MAX_UNDECIDED)
                };
                *count += 1;
                *count <= most
            });
            c.tree.open.shrink_to_fit();
            if !small {
                c.tree.code = String::new();
            }
        }
        self
    }
}

/// The context a tile is proved in.
#[derive(Clone)]
pub struct Run<'a> {
    /// The model.
    pub model: &'a Model,
    /// All claims of the model (for cross references).
    pub claims: &'a [Claim],
    /// Budgets.
    pub limits: Limits,
    /// A gain for closed-loop claims (the model's inputs × state), if any.
    pub gain: Option<Vec<Vec<f64>>>,
    /// Whether the tile can still be split (the prover may then give up early: it only
    /// decides when to stop trying, never what is proved).
    pub splittable: bool,
    /// The ellipsoid searches made so far in the run, for the claims that rest on them.
    pub searches: &'a ellipsoid::SearchMemo,
}

/// A claim compiled for proving tiles.
pub trait TileProver: Sync {
    /// Proves the claim on one parameter tile.
    fn prove(&self, run: &Run<'_>, tile: &Boxd) -> TileOutcome;
}

impl Claim {
    /// Compiles the claim for proving tiles.
    pub fn prover(&self, model: &Model, claims: &[Claim]) -> Result<Box<dyn TileProver>, String> {
        Ok(match &self.spec {
            Spec::Decrease { .. } => Box::new(decrease::Prover::new(model, self)?),
            Spec::Invariance { .. } => Box::new(invariance::Prover::new(model, self)?),
            Spec::Contraction { .. } => Box::new(ellipsoid::Prover::new(model, self, claims)?),
            Spec::Attraction { .. } => Box::new(attraction::Prover::new(model, self, claims)?),
            Spec::Basin { into, .. } => Box::new(basin::Prover::new(
                model,
                Claim::find(claims, into).ok_or("no such contraction claim")?,
                claims,
            )?),
            Spec::FixedPoint(_) => Box::new(orbit::FixedPointProver::new(model, self)?),
            Spec::Stable { .. } => Box::new(stable::Prover::new(model, self, claims)?),
            Spec::Controllability { .. } => Box::new(controllability::Prover::new(model, self)?),
        })
    }

    /// Whether the claim is about the closed loop of a linear feedback (it needs a gain).
    pub fn closed_loop(&self) -> bool {
        matches!(
            &self.spec,
            Spec::Contraction {
                control: Loop::Closed,
                ..
            } | Spec::Stable {
                control: Loop::Closed,
                ..
            } | Spec::Basin {
                control: Loop::Closed,
                ..
            } | Spec::FixedPoint(FixedPoint::Krawczyk {
                control: Loop::Closed,
                ..
            })
        )
    }

    /// The claim named `name` among `claims`.
    pub fn find<'a>(claims: &'a [Claim], name: &str) -> Option<&'a Claim> {
        claims.iter().find(|c| c.name == name)
    }
}

/// The root box of a place's cover: a chart's box, or the whole state space.
pub fn place_root(model: &Model, place: Place) -> Boxd {
    match place {
        Place::Chart(k) => Boxd::new(
            &model.charts[k]
                .bounds
                .iter()
                .map(|(lo, hi)| (lo.to_f64(true), hi.to_f64(false)))
                .collect::<Vec<_>>(),
        ),
        Place::State => Boxd::new(&vec![(f64::NEG_INFINITY, f64::INFINITY); model.state.len()]),
    }
}

/// The parameter values at a tile's centre.
pub fn tile_mid(tile: &Boxd) -> Vec<f64> {
    (0..tile.dims())
        .map(|d| 0.5 * (tile.lo[d] + tile.hi[d]))
        .collect()
}
