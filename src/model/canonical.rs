//! The canonical form of a model, written into every certificate and read by `impactcheck`
//! with its own reader (`proofs/certificate-format.md`, "The model"): JSON arrays for
//! expression trees, exact rationals as strings, every list in the model file's order. Its
//! SHA-256 names the model a certificate is about.

use super::expr::{Constraint, Expr};
use super::{Bound, Form, Model, Quantity, Step};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// An exact rational as `"p"` or `"p/q"`.
pub fn rational(r: &rug::Rational) -> Value {
    if *r.denom() == 1 {
        Value::String(r.numer().to_string())
    } else {
        Value::String(format!("{}/{}", r.numer(), r.denom()))
    }
}

/// An expression tree.
pub fn expr(e: &Expr) -> Value {
    match e {
        Expr::Num(r) => json!(["num", rational(r)]),
        Expr::Pi => json!(["pi"]),
        Expr::Var(n) => json!(["var", n]),
        Expr::Neg(a) => json!(["neg", expr(a)]),
        Expr::Bin(op, a, b) => json!([op.symbol(), expr(a), expr(b)]),
        Expr::Pow(a, n) => json!(["^", expr(a), n]),
        Expr::Fun(f, a) => json!([f.name(), expr(a)]),
        Expr::Root { body, var, lo, hi } => json!(["root", expr(body), var, expr(lo), expr(hi)]),
    }
}

/// A constraint `[op, lhs, rhs]` with op `<=` or `<`.
pub fn constraint(c: &Constraint) -> Value {
    json!([
        if c.strict { "<" } else { "<=" },
        expr(&c.lhs),
        expr(&c.rhs)
    ])
}

fn bound(b: &Bound) -> Value {
    Value::String(b.to_string())
}

fn quantity(q: &Quantity) -> Value {
    match q {
        Quantity::Here(n) => json!(["here", n]),
        Quantity::Image(n) => json!(["image", n]),
        Quantity::Change(n) => json!(["change", n]),
    }
}

fn named(list: &[(String, Expr)]) -> Value {
    Value::Array(list.iter().map(|(n, e)| json!([n, expr(e)])).collect())
}

fn forms(list: &[Form]) -> Value {
    Value::Array(
        list.iter()
            .map(|f| json!([quantity(&f.quantity), expr(&f.expr)]))
            .collect(),
    )
}

fn step(s: &Step) -> Value {
    json!([s.targets, s.values.iter().map(expr).collect::<Vec<_>>()])
}

fn constraints(cs: &[Constraint]) -> Value {
    Value::Array(cs.iter().map(constraint).collect())
}

/// The canonical form of a model.
pub fn model(m: &Model) -> Value {
    json!({
        "name": m.name,
        "title": m.title,
        "source": m.source,
        "units": m.units,
        "state": m.state.iter().map(|v| json!({"name": v.name, "doc": v.doc})).collect::<Vec<_>>(),
        "inputs": m.inputs.iter().map(|v| json!({"name": v.name, "doc": v.doc})).collect::<Vec<_>>(),
        "parameters": m.parameters.iter().map(|p| json!({
            "name": p.var.name, "doc": p.var.doc,
            "range": [bound(&p.lo), bound(&p.hi)], "open": [p.lo_open, p.hi_open],
        })).collect::<Vec<_>>(),
        "definitions": named(&m.definitions),
        "domain": constraints(&m.domain),
        "branches": m.branches.iter().map(|b| json!({
            "name": b.name,
            "guard": constraints(&b.guard),
            "steps": b.steps.iter().map(step).collect::<Vec<_>>(),
            "requires": constraints(&b.requires),
            "let": named(&b.lets),
            "forms": forms(&b.forms),
        })).collect::<Vec<_>>(),
        "charts": m.charts.iter().map(|c| json!({
            "name": c.name,
            "coordinates": c.coordinates,
            "box": c.bounds.iter().map(|(lo, hi)| json!([bound(lo), bound(hi)])).collect::<Vec<_>>(),
            "state": c.state.iter().map(expr).collect::<Vec<_>>(),
            "inverse": c.inverse.iter().map(expr).collect::<Vec<_>>(),
            "branch": c.branch,
            "roots": named(&c.roots),
            "let": named(&c.lets),
            "forms": forms(&c.forms),
        })).collect::<Vec<_>>(),
        "sets": m.sets.iter().map(|s| json!({
            "name": s.name, "doc": s.doc, "constraints": constraints(&s.constraints),
        })).collect::<Vec<_>>(),
        "equilibrium": m.equilibrium.as_ref().map(|e| json!({
            "state": e.state.iter().map(expr).collect::<Vec<_>>(),
            "input": e.input.iter().map(expr).collect::<Vec<_>>(),
        })),
    })
}

/// `sha256:` and the hex digest of the compact JSON text of `v` (keys sorted).
pub fn hash(v: &Value) -> String {
    let text = serde_json::to_string(v).unwrap_or_default();
    let digest = Sha256::digest(text.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("sha256:{hex}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::parse::expression;

    #[test]
    fn expressions_are_arrays() {
        let e = expression("-(1 + alpha)/2 + sqrt(x)^3").unwrap();
        assert_eq!(
            serde_json::to_string(&expr(&e)).unwrap(),
            r#"["+",["/",["neg",["+",["num","1"],["var","alpha"]]],["num","2"]],["^",["sqrt",["var","x"]],3]]"#
        );
        assert_eq!(expr(&expression("0.25").unwrap()), json!(["num", "1/4"]));
    }
}

/// Why a canonical form could not be read.
fn bad(what: &str) -> String {
    format!("the certificate's model is malformed: {what}")
}

fn rational_of(v: &Value) -> Result<rug::Rational, String> {
    let s = v.as_str().ok_or_else(|| bad("a number is not a string"))?;
    match crate::model::file::bound(s, "") {
        Ok(Bound::Finite(r)) => Ok(r),
        _ => Err(bad(&format!("'{s}' is not a rational"))),
    }
}

/// Reads an expression tree.
pub fn read_expr(v: &Value) -> Result<Expr, String> {
    use super::expr::{BinOp, Fun};
    let a = v
        .as_array()
        .ok_or_else(|| bad("an expression is not an array"))?;
    let tag = a
        .first()
        .and_then(|t| t.as_str())
        .ok_or_else(|| bad("an expression has no tag"))?;
    let arg = |k: usize| -> Result<Expr, String> {
        read_expr(a.get(k).ok_or_else(|| bad("missing operand"))?)
    };
    Ok(match tag {
        "num" => Expr::Num(rational_of(a.get(1).ok_or_else(|| bad("num"))?)?),
        "pi" => Expr::Pi,
        "var" => Expr::Var(
            a.get(1)
                .and_then(|x| x.as_str())
                .ok_or_else(|| bad("var"))?
                .to_string(),
        ),
        "neg" => Expr::Neg(Box::new(arg(1)?)),
        "^" => Expr::Pow(
            Box::new(arg(1)?),
            a.get(2).and_then(|x| x.as_i64()).ok_or_else(|| bad("^"))? as i32,
        ),
        "root" => Expr::Root {
            body: Box::new(arg(1)?),
            var: a
                .get(2)
                .and_then(|x| x.as_str())
                .ok_or_else(|| bad("root"))?
                .to_string(),
            lo: Box::new(arg(3)?),
            hi: Box::new(arg(4)?),
        },
        t => match (BinOp::from_symbol(t), Fun::from_name(t)) {
            (Some(op), _) => Expr::bin(op, arg(1)?, arg(2)?),
            (_, Some(f)) => Expr::Fun(f, Box::new(arg(1)?)),
            _ => return Err(bad(&format!("unknown operation '{t}'"))),
        },
    })
}

fn read_constraint(v: &Value) -> Result<Constraint, String> {
    let a = v
        .as_array()
        .ok_or_else(|| bad("a constraint is not an array"))?;
    let strict = match a.first().and_then(|t| t.as_str()) {
        Some("<") => true,
        Some("<=") => false,
        _ => return Err(bad("a constraint's operator")),
    };
    Ok(Constraint {
        lhs: read_expr(a.get(1).ok_or_else(|| bad("constraint"))?)?,
        rhs: read_expr(a.get(2).ok_or_else(|| bad("constraint"))?)?,
        strict,
    })
}

fn list<T>(v: &Value, f: impl Fn(&Value) -> Result<T, String>) -> Result<Vec<T>, String> {
    v.as_array()
        .ok_or_else(|| bad("a list"))?
        .iter()
        .map(f)
        .collect()
}

fn text(v: &Value) -> String {
    v.as_str().unwrap_or_default().to_string()
}

fn named_list(v: &Value) -> Result<Vec<(String, Expr)>, String> {
    list(v, |p| Ok((text(&p[0]), read_expr(&p[1])?)))
}

fn read_bound(v: &Value) -> Result<Bound, String> {
    match v.as_str() {
        Some("inf") => Ok(Bound::PosInf),
        Some("-inf") => Ok(Bound::NegInf),
        _ => Ok(Bound::Finite(rational_of(v)?)),
    }
}

fn read_forms(v: &Value) -> Result<Vec<Form>, String> {
    list(v, |f| {
        let q = &f[0];
        let name = text(&q[1]);
        let quantity = match q[0].as_str() {
            Some("here") => Quantity::Here(name),
            Some("image") => Quantity::Image(name),
            Some("change") => Quantity::Change(name),
            _ => return Err(bad("a form's quantity")),
        };
        Ok(Form {
            quantity,
            expr: read_expr(&f[1])?,
        })
    })
}

/// Reads the canonical form back into a [`Model`] (for `inspect` and `merge`; the checker has
/// its own reader). Claims are not part of the canonical model (each claim carries its spec).
pub fn read(v: &Value) -> Result<Model, String> {
    use super::{Branch, Chart, Equilibrium, Parameter, Set, Var};
    let vars = |k: &str| {
        list(&v[k], |x| {
            Ok(Var {
                name: text(&x["name"]),
                doc: text(&x["doc"]),
            })
        })
    };
    Ok(Model {
        name: text(&v["name"]),
        title: text(&v["title"]),
        source: text(&v["source"]),
        units: text(&v["units"]),
        state: vars("state")?,
        inputs: vars("inputs")?,
        parameters: list(&v["parameters"], |p| {
            Ok(Parameter {
                var: Var {
                    name: text(&p["name"]),
                    doc: text(&p["doc"]),
                },
                lo: read_bound(&p["range"][0])?,
                hi: read_bound(&p["range"][1])?,
                lo_open: p["open"][0].as_bool().unwrap_or(false),
                hi_open: p["open"][1].as_bool().unwrap_or(false),
            })
        })?,
        definitions: named_list(&v["definitions"])?,
        domain: list(&v["domain"], read_constraint)?,
        branches: list(&v["branches"], |b| {
            Ok(Branch {
                name: text(&b["name"]),
                guard: list(&b["guard"], read_constraint)?,
                steps: list(&b["steps"], |s| {
                    Ok(Step {
                        targets: list(&s[0], |t| Ok(text(t)))?,
                        values: list(&s[1], read_expr)?,
                    })
                })?,
                requires: list(&b["requires"], read_constraint)?,
                lets: named_list(&b["let"])?,
                forms: read_forms(&b["forms"])?,
            })
        })?,
        charts: list(&v["charts"], |c| {
            Ok(Chart {
                name: text(&c["name"]),
                coordinates: list(&c["coordinates"], |t| Ok(text(t)))?,
                bounds: list(&c["box"], |b| Ok((read_bound(&b[0])?, read_bound(&b[1])?)))?,
                state: list(&c["state"], read_expr)?,
                inverse: list(&c["inverse"], read_expr)?,
                branch: text(&c["branch"]),
                roots: named_list(&c["roots"])?,
                lets: named_list(&c["let"])?,
                forms: read_forms(&c["forms"])?,
            })
        })?,
        sets: list(&v["sets"], |s| {
            Ok(Set {
                name: text(&s["name"]),
                doc: text(&s["doc"]),
                constraints: list(&s["constraints"], read_constraint)?,
            })
        })?,
        equilibrium: match &v["equilibrium"] {
            Value::Null => None,
            e => Some(Equilibrium {
                state: list(&e["state"], read_expr)?,
                input: list(&e["input"], read_expr)?,
            }),
        },
        claims: Vec::new(),
    })
}

#[cfg(test)]
mod read_back {
    #[test]
    fn the_canonical_form_reads_back_to_the_model() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/oscillator.toml"
        ))
        .unwrap();
        let mut m = crate::model::file::read(&text).unwrap();
        let back = super::read(&super::model(&m)).unwrap();
        m.claims.clear();
        assert_eq!(back, m);
    }
}
