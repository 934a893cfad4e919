//! The model-file reader: TOML with infix expressions (`proofs/model-format.md`) into a
//! [`Model`], with every name resolved and every error naming the TOML key it is in.

use super::expr::{Constraint, Expr};
use super::parse::{self, decimal};
use super::{
    Bound, Branch, Chart, ClaimDecl, Equilibrium, Form, Model, Parameter, Quantity, Set, Step, Var,
};
use std::collections::{HashMap, HashSet};
use std::fmt;
use toml::{Table, Value};

/// What is wrong with a model file, and where (a dotted TOML key such as
/// `charts.impact.state.beta`).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// The TOML key.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl std::error::Error for ModelError {}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

type R<T> = Result<T, ModelError>;

fn err<T>(key: &str, message: impl Into<String>) -> R<T> {
    Err(ModelError {
        key: key.to_string(),
        message: message.into(),
    })
}

/// Names reserved by the expression language.
const RESERVED: [&str; 13] = [
    "pi", "inf", "root", "min", "max", "sqrt", "sin", "cos", "exp", "log", "atan", "abs", "sinc",
];

fn check_name(key: &str, name: &str) -> R<()> {
    let ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_alphanumeric() || c == '_');
    if !ok {
        return err(
            key,
            format!("'{name}' is not a name (letters, digits and _, not starting with a digit)"),
        );
    }
    if RESERVED.contains(&name) {
        return err(key, format!("'{name}' is reserved"));
    }
    Ok(())
}

fn text(v: &Value, key: &str) -> R<String> {
    match v {
        Value::String(s) => Ok(s.clone()),
        Value::Integer(i) => Ok(i.to_string()),
        Value::Float(_) => err(
            key,
            "write non-integer numbers as strings (\"0.1\"), so that they are read exactly",
        ),
        _ => err(key, "expected a string"),
    }
}

fn string_field(t: &Table, key: &str, field: &str) -> R<Option<String>> {
    match t.get(field) {
        None => Ok(None),
        Some(v) => text(v, &format!("{key}.{field}")).map(Some),
    }
}

fn table<'a>(v: &'a Value, key: &str) -> R<&'a Table> {
    v.as_table().ok_or_else(|| ModelError {
        key: key.to_string(),
        message: "expected a table".into(),
    })
}

fn list(v: &Value, key: &str) -> R<Vec<String>> {
    match v {
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| text(x, &format!("{key}[{i}]")))
            .collect(),
        Value::String(s) => Ok(vec![s.clone()]),
        _ => err(key, "expected a string or a list of strings"),
    }
}

fn only_keys(t: &Table, key: &str, allowed: &[&str]) -> R<()> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            let prefix = if key.is_empty() {
                String::new()
            } else {
                format!("{key}.")
            };
            return err(
                &format!("{prefix}{k}"),
                format!("unknown key (expected one of: {})", allowed.join(", ")),
            );
        }
    }
    Ok(())
}

/// Reads an expression, naming the key on error.
pub fn expression(s: &str, key: &str) -> R<Expr> {
    parse::expression(s).map_err(|e| ModelError {
        key: key.to_string(),
        message: format!("{e} in '{s}'"),
    })
}

fn constraint(s: &str, key: &str) -> R<Constraint> {
    parse::constraint(s).map_err(|e| ModelError {
        key: key.to_string(),
        message: format!("{e} in '{s}'"),
    })
}

fn constraints(t: &Table, key: &str, field: &str) -> R<Vec<Constraint>> {
    match t.get(field) {
        None => Ok(Vec::new()),
        Some(v) => {
            let k = format!("{key}.{field}");
            list(v, &k)?
                .iter()
                .enumerate()
                .map(|(i, s)| constraint(s, &format!("{k}[{i}]")))
                .collect()
        }
    }
}

/// An end of an interval: a decimal or rational (`1/3`), `inf`, `-inf`.
pub fn bound(s: &str, key: &str) -> R<Bound> {
    let s = s.trim();
    match s {
        "inf" | "+inf" => return Ok(Bound::PosInf),
        "-inf" => return Ok(Bound::NegInf),
        _ => {}
    }
    let (negative, body) = match s.strip_prefix('-') {
        Some(b) => (true, b.trim()),
        None => (false, s),
    };
    let value = match body.split_once('/') {
        Some((p, q)) => match (decimal(p.trim()), decimal(q.trim())) {
            (Some(p), Some(q)) if q != 0 => Some(p / q),
            _ => None,
        },
        None => decimal(body),
    };
    match value {
        Some(v) => Ok(Bound::Finite(if negative { -v } else { v })),
        None => err(key, format!("'{s}' is not a number, 'inf' or '-inf'")),
    }
}

/// An interval written `[lo, hi]`, `[lo, hi)`, `(lo, hi]` or `(lo, hi)`, as (lo, hi, lo open,
/// hi open).
pub fn interval(s: &str, key: &str) -> R<(Bound, Bound, bool, bool)> {
    let s = s.trim();
    let lo_open = s.starts_with('(');
    let hi_open = s.ends_with(')');
    if !(s.starts_with('[') || lo_open) || !(s.ends_with(']') || hi_open) {
        return err(
            key,
            format!("'{s}' is not an interval such as [0, 1] or [0, 1)"),
        );
    }
    let inner = &s[1..s.len() - 1];
    let Some((a, b)) = inner.split_once(',') else {
        return err(key, format!("'{s}' is not an interval such as [0, 1]"));
    };
    let (lo, hi) = (bound(a, key)?, bound(b, key)?);
    let ordered = match (&lo, &hi) {
        (Bound::Finite(a), Bound::Finite(b)) => a <= b,
        (Bound::PosInf, _) | (_, Bound::NegInf) => false,
        _ => true,
    };
    if !ordered {
        return err(key, format!("'{s}' is empty"));
    }
    Ok((lo, hi, lo_open, hi_open))
}

/// Splits at the top-level commas (not inside parentheses).
fn split_top(s: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut depth = 0i32;
    for c in s.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(String::new());
                continue;
            }
            _ => {}
        }
        if let Some(o) = out.last_mut() {
            o.push(c)
        }
    }
    out.into_iter().map(|x| x.trim().to_string()).collect()
}

fn step(s: &str, key: &str) -> R<Step> {
    let bytes: Vec<char> = s.chars().collect();
    let eq = (0..bytes.len()).find(|&i| {
        bytes[i] == '='
            && !matches!(bytes.get(i.wrapping_sub(1)), Some('<' | '>' | '='))
            && bytes.get(i + 1) != Some(&'=')
    });
    let Some(eq) = eq else {
        return err(
            key,
            format!("a step is 'name = expression' or 'a, b = e1, e2', not '{s}'"),
        );
    };
    let lhs: String = bytes[..eq].iter().collect();
    let rhs: String = bytes[eq + 1..].iter().collect();
    let targets: Vec<String> = lhs.split(',').map(|x| x.trim().to_string()).collect();
    let values_text = split_top(&rhs);
    if targets.len() != values_text.len() {
        return err(
            key,
            format!(
                "{} names but {} values in '{s}'",
                targets.len(),
                values_text.len()
            ),
        );
    }
    for t in &targets {
        check_name(key, t)?;
    }
    let values = values_text
        .iter()
        .map(|v| expression(v, key))
        .collect::<R<Vec<_>>>()?;
    Ok(Step { targets, values })
}

fn quantity(s: &str, key: &str) -> R<Quantity> {
    let s = s.trim();
    if let Some((a, b)) = s.split_once('-') {
        let (a, b) = (a.trim(), b.trim());
        if let Some(name) = a.strip_suffix('\'') {
            if name == b {
                check_name(key, name)?;
                return Ok(Quantity::Change(name.to_string()));
            }
        }
        return err(key, format!("a form's key is X, X' or X' - X, not '{s}'"));
    }
    if let Some(name) = s.strip_suffix('\'') {
        check_name(key, name)?;
        return Ok(Quantity::Image(name.to_string()));
    }
    check_name(key, s)?;
    Ok(Quantity::Here(s.to_string()))
}

fn lets(t: &Table, key: &str) -> R<Vec<(String, Expr)>> {
    match t.get("let") {
        None => Ok(Vec::new()),
        Some(v) => {
            let k = format!("{key}.let");
            table(v, &k)?
                .iter()
                .map(|(n, e)| {
                    let kk = format!("{k}.{n}");
                    check_name(&kk, n)?;
                    Ok((n.clone(), expression(&text(e, &kk)?, &kk)?))
                })
                .collect()
        }
    }
}

fn forms(t: &Table, key: &str) -> R<Vec<Form>> {
    let mut out = Vec::new();
    if let Some(v) = t.get("forms") {
        let k = format!("{key}.forms");
        for (q, e) in table(v, &k)? {
            let kk = format!("{k}.{q}");
            let quantity = quantity(q, &kk)?;
            for (i, s) in list(e, &kk)?.iter().enumerate() {
                out.push(Form {
                    quantity: quantity.clone(),
                    expr: expression(s, &format!("{kk}[{i}]"))?,
                });
            }
        }
    }
    Ok(out)
}

fn vars(v: Option<&Value>, key: &str) -> R<Vec<Var>> {
    let Some(v) = v else { return Ok(Vec::new()) };
    let names: Vec<(String, String)> = match v {
        Value::Array(_) => list(v, key)?
            .into_iter()
            .map(|n| (n, String::new()))
            .collect(),
        Value::Table(t) => t
            .iter()
            .map(|(n, d)| Ok((n.clone(), text(d, &format!("{key}.{n}"))?)))
            .collect::<R<_>>()?,
        _ => {
            return err(
                key,
                "expected a list of names or a table of name = description",
            )
        }
    };
    names
        .into_iter()
        .map(|(name, doc)| {
            check_name(key, &name)?;
            Ok(Var { name, doc })
        })
        .collect()
}

/// Orders definitions so that each uses only earlier ones; names a cycle.
fn order_definitions(defs: Vec<(String, Expr)>) -> R<Vec<(String, Expr)>> {
    let names: HashSet<String> = defs.iter().map(|(n, _)| n.clone()).collect();
    let mut done: Vec<(String, Expr)> = Vec::new();
    let mut pending = defs;
    while !pending.is_empty() {
        let before = pending.len();
        let mut rest = Vec::new();
        for (n, e) in pending {
            let ready = e
                .vars()
                .iter()
                .all(|v| !names.contains(v) || done.iter().any(|(d, _)| d == v));
            if ready {
                done.push((n, e));
            } else {
                rest.push((n, e));
            }
        }
        if rest.len() == before {
            let cycle: Vec<&str> = rest.iter().map(|(n, _)| n.as_str()).collect();
            return err(
                "definitions",
                format!(
                    "definitions refer to each other in a cycle: {}",
                    cycle.join(", ")
                ),
            );
        }
        pending = rest;
    }
    Ok(done)
}

/// The names in scope and what they are, for checking that every expression's names resolve.
struct Scope {
    state: Vec<String>,
    coordinates: Vec<String>,
    parameters: Vec<String>,
    inputs: Vec<String>,
    definitions: Vec<String>,
    /// Definitions that depend on the state (not allowed inside steps, where the state changes).
    state_dependent: HashSet<String>,
}

impl Scope {
    fn check(&self, e: &Expr, key: &str, extra: &[String], allow_state_defs: bool) -> R<()> {
        for name in e.vars() {
            let known = self.state.contains(&name)
                || self.coordinates.contains(&name)
                || self.parameters.contains(&name)
                || self.inputs.contains(&name)
                || extra.contains(&name)
                || self.definitions.contains(&name);
            if !known {
                return err(key, format!("unknown name '{name}'"));
            }
            if !allow_state_defs && self.state_dependent.contains(&name) && !extra.contains(&name) {
                return err(
                    key,
                    format!("'{name}' depends on the state, which the steps change: compute it in a step instead"),
                );
            }
        }
        check_roots(e, key)
    }
}

fn check_roots(e: &Expr, key: &str) -> R<()> {
    match e {
        Expr::Root { body, var, lo, hi } => {
            check_name(key, var)?;
            if !contains_var(body, var) {
                return err(
                    key,
                    format!("the root's expression does not use its variable '{var}'"),
                );
            }
            if lo.has_root() || hi.has_root() || body.has_root() {
                return err(key, "roots may not be nested");
            }
            Ok(())
        }
        Expr::Neg(a) | Expr::Pow(a, _) | Expr::Fun(_, a) => check_roots(a, key),
        Expr::Bin(_, a, b) => {
            check_roots(a, key)?;
            check_roots(b, key)
        }
        _ => Ok(()),
    }
}

fn contains_var(e: &Expr, name: &str) -> bool {
    match e {
        Expr::Var(n) => n == name,
        Expr::Num(_) | Expr::Pi => false,
        Expr::Neg(a) | Expr::Pow(a, _) | Expr::Fun(_, a) => contains_var(a, name),
        Expr::Bin(_, a, b) => contains_var(a, name) || contains_var(b, name),
        Expr::Root { body, lo, hi, .. } => {
            contains_var(body, name) || contains_var(lo, name) || contains_var(hi, name)
        }
    }
}

/// Reads a model file's text.
pub fn read(source: &str) -> R<Model> {
    let doc: Table = source.parse().map_err(|e: toml::de::Error| ModelError {
        key: String::new(),
        message: format!("not a TOML file: {}", e.message()),
    })?;
    only_keys(
        &doc,
        "",
        &[
            "name",
            "title",
            "source",
            "units",
            "state",
            "inputs",
            "parameters",
            "constants",
            "definitions",
            "domain",
            "branches",
            "charts",
            "sets",
            "equilibrium",
            "claims",
        ],
    )?;
    let name = string_field(&doc, "", "name")?.ok_or_else(|| ModelError {
        key: "name".into(),
        message: "a model needs a name".into(),
    })?;
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    {
        return err("name", "a model name is lowercase letters, digits and -");
    }
    let title = string_field(&doc, "", "title")?.unwrap_or_else(|| name.clone());
    let source_text = string_field(&doc, "", "source")?.unwrap_or_default();
    let units = string_field(&doc, "", "units")?.unwrap_or_default();
    let state = vars(doc.get("state"), "state")?;
    if state.is_empty() {
        return err("state", "a model needs at least one state variable");
    }
    let inputs = vars(doc.get("inputs"), "inputs")?;

    let mut parameters = Vec::new();
    if let Some(v) = doc.get("parameters") {
        for (pname, pv) in table(v, "parameters")? {
            let key = format!("parameters.{pname}");
            check_name(&key, pname)?;
            let pt = table(pv, &key)?;
            only_keys(pt, &key, &["range", "description"])?;
            let range = string_field(pt, &key, "range")?.ok_or_else(|| ModelError {
                key: format!("{key}.range"),
                message: "a parameter needs its admissible range, e.g. \"[0, 1)\"".into(),
            })?;
            let (lo, hi, lo_open, hi_open) = interval(&range, &format!("{key}.range"))?;
            parameters.push(Parameter {
                var: Var {
                    name: pname.clone(),
                    doc: string_field(pt, &key, "description")?.unwrap_or_default(),
                },
                lo,
                hi,
                lo_open,
                hi_open,
            });
        }
    }

    let mut definitions = Vec::new();
    for section in ["constants", "definitions"] {
        if let Some(v) = doc.get(section) {
            for (dn, dv) in table(v, section)? {
                let key = format!("{section}.{dn}");
                check_name(&key, dn)?;
                definitions.push((dn.clone(), expression(&text(dv, &key)?, &key)?));
            }
        }
    }
    let definitions = order_definitions(definitions)?;

    // Every name is declared once.
    let mut seen: HashMap<String, &str> = HashMap::new();
    let mut declare = |n: &str, what: &'static str| -> R<()> {
        if let Some(prev) = seen.insert(n.to_string(), what) {
            return err(
                what,
                format!("'{n}' is declared twice (as a {prev} and as a {what})"),
            );
        }
        Ok(())
    };
    for v in &state {
        declare(&v.name, "state")?;
    }
    for v in &inputs {
        declare(&v.name, "inputs")?;
    }
    for p in &parameters {
        declare(&p.var.name, "parameters")?;
    }
    for (n, _) in &definitions {
        declare(n, "definitions")?;
    }

    let state_names: Vec<String> = state.iter().map(|v| v.name.clone()).collect();
    let state_dependent = super::state_dependent(&definitions, &state, &inputs);
    let scope = Scope {
        state: state_names.clone(),
        coordinates: Vec::new(),
        parameters: parameters.iter().map(|p| p.var.name.clone()).collect(),
        inputs: inputs.iter().map(|v| v.name.clone()).collect(),
        definitions: definitions.iter().map(|(n, _)| n.clone()).collect(),
        state_dependent,
    };
    for (n, e) in &definitions {
        if e.has_root() {
            return err(
                &format!("definitions.{n}"),
                "a root belongs in a branch's steps",
            );
        }
        scope.check(e, &format!("definitions.{n}"), &[], true)?;
    }

    let domain: Vec<Constraint> = match doc.get("domain") {
        None => Vec::new(),
        Some(v) => list(v, "domain")?
            .iter()
            .enumerate()
            .map(|(i, s)| constraint(s, &format!("domain[{i}]")))
            .collect::<R<_>>()?,
    };
    for (i, c) in domain.iter().enumerate() {
        scope.check(&c.gap(), &format!("domain[{i}]"), &[], true)?;
    }

    let mut branches = Vec::new();
    let Some(bv) = doc.get("branches") else {
        return err(
            "branches",
            "a model needs at least one branch of its return map",
        );
    };
    for (bname, b) in table(bv, "branches")? {
        let key = format!("branches.{bname}");
        check_name(&key, bname)?;
        let bt = table(b, &key)?;
        only_keys(bt, &key, &["guard", "steps", "requires", "let", "forms"])?;
        let guard = constraints(bt, &key, "guard")?;
        let steps_text = match bt.get("steps") {
            Some(v) => list(v, &format!("{key}.steps"))?,
            None => return err(&format!("{key}.steps"), "a branch needs its steps"),
        };
        let mut steps = Vec::new();
        let mut locals: Vec<String> = Vec::new();
        for (i, s) in steps_text.iter().enumerate() {
            let k = format!("{key}.steps[{i}]");
            let st = step(s, &k)?;
            for e in &st.values {
                scope.check(e, &k, &locals, false)?;
            }
            for t in &st.targets {
                if scope.parameters.contains(t)
                    || scope.definitions.contains(t)
                    || scope.inputs.contains(t)
                {
                    return err(
                        &k,
                        format!("'{t}' is a parameter, input or definition and cannot be assigned"),
                    );
                }
                if !state_names.contains(t) && !locals.contains(t) {
                    locals.push(t.clone());
                }
            }
            steps.push(st);
        }
        let guard_key = format!("{key}.guard");
        for c in &guard {
            scope.check(&c.gap(), &guard_key, &[], true)?;
        }
        let requires = constraints(bt, &key, "requires")?;
        for c in &requires {
            scope.check(&c.gap(), &format!("{key}.requires"), &locals, true)?;
        }
        let branch_lets = lets(bt, &key)?;
        let mut local_names: Vec<String> = locals.clone();
        for (n, e) in &branch_lets {
            scope.check(e, &format!("{key}.let.{n}"), &local_names, true)?;
            local_names.push(n.clone());
        }
        let branch_forms = forms(bt, &key)?;
        for f in &branch_forms {
            if let Quantity::Here(n) = &f.quantity {
                if !locals.contains(n) {
                    return err(
                        &format!("{key}.forms.{n}"),
                        "a branch's forms are of its step variables (a root), X' or X' - X",
                    );
                }
            }
            scope.check(&f.expr, &format!("{key}.forms"), &local_names, true)?;
        }
        branches.push(Branch {
            name: bname.clone(),
            guard,
            steps,
            requires,
            lets: branch_lets,
            forms: branch_forms,
        });
    }

    let mut charts = Vec::new();
    if let Some(cv) = doc.get("charts") {
        for (cname, c) in table(cv, "charts")? {
            let key = format!("charts.{cname}");
            check_name(&key, cname)?;
            let ct = table(c, &key)?;
            only_keys(
                ct,
                &key,
                &[
                    "coordinates",
                    "state",
                    "inverse",
                    "branch",
                    "roots",
                    "let",
                    "forms",
                ],
            )?;
            let coords_t = table(
                ct.get("coordinates").ok_or_else(|| ModelError {
                    key: format!("{key}.coordinates"),
                    message: "a chart needs its coordinates and their ranges".into(),
                })?,
                &format!("{key}.coordinates"),
            )?;
            let mut coordinates = Vec::new();
            let mut bounds = Vec::new();
            for (n, r) in coords_t {
                let k = format!("{key}.coordinates.{n}");
                check_name(&k, n)?;
                let (lo, hi, ..) = interval(&text(r, &k)?, &k)?;
                coordinates.push(n.clone());
                bounds.push((lo, hi));
            }
            let chart_scope = Scope {
                state: Vec::new(),
                coordinates: coordinates.clone(),
                parameters: scope.parameters.clone(),
                inputs: Vec::new(),
                definitions: scope
                    .definitions
                    .iter()
                    .filter(|d| !scope.state_dependent.contains(*d))
                    .cloned()
                    .collect(),
                state_dependent: HashSet::new(),
            };
            let map_of = |field: &str, names: &[String], sc: &Scope| -> R<Vec<Expr>> {
                let k = format!("{key}.{field}");
                let t = table(
                    ct.get(field).ok_or_else(|| ModelError {
                        key: k.clone(),
                        message: format!("a chart needs its {field} map"),
                    })?,
                    &k,
                )?;
                only_keys(t, &k, &names.iter().map(|s| s.as_str()).collect::<Vec<_>>())?;
                names
                    .iter()
                    .map(|n| {
                        let kk = format!("{k}.{n}");
                        let e = expression(
                            &text(
                                t.get(n).ok_or_else(|| ModelError {
                                    key: kk.clone(),
                                    message: "missing".into(),
                                })?,
                                &kk,
                            )?,
                            &kk,
                        )?;
                        sc.check(&e, &kk, &[], true)?;
                        Ok(e)
                    })
                    .collect()
            };
            let state_map = map_of("state", &state_names, &chart_scope)?;
            for (i, n) in coordinates.iter().enumerate() {
                if let Some(j) = state_names.iter().position(|s| s == n) {
                    if state_map[j] != Expr::Var(n.clone()) {
                        return err(
                            &format!("{key}.coordinates.{n}"),
                            format!("coordinate '{n}' has a state variable's name, so the chart's state.{n} must be '{n}'"),
                        );
                    }
                    let _ = i;
                }
            }
            let state_scope = Scope {
                state: state_names.clone(),
                coordinates: Vec::new(),
                parameters: scope.parameters.clone(),
                inputs: Vec::new(),
                definitions: scope.definitions.clone(),
                state_dependent: HashSet::new(),
            };
            let inverse = map_of("inverse", &coordinates, &state_scope)?;
            let branch = string_field(ct, &key, "branch")?.ok_or_else(|| ModelError {
                key: format!("{key}.branch"),
                message: "a chart names the branch that applies on it".into(),
            })?;
            if !branches.iter().any(|b: &Branch| b.name == branch) {
                return err(&format!("{key}.branch"), format!("no branch '{branch}'"));
            }
            let full_scope = Scope {
                state: state_names.clone(),
                coordinates: coordinates.clone(),
                parameters: scope.parameters.clone(),
                inputs: Vec::new(),
                definitions: scope.definitions.clone(),
                state_dependent: HashSet::new(),
            };
            let mut roots = Vec::new();
            if let Some(rv) = ct.get("roots") {
                let k = format!("{key}.roots");
                for (rn, re) in table(rv, &k)? {
                    let kk = format!("{k}.{rn}");
                    let e = expression(&text(re, &kk)?, &kk)?;
                    full_scope.check(&e, &kk, &[], true)?;
                    roots.push((rn.clone(), e));
                }
            }
            let chart_lets = lets(ct, &key)?;
            let mut local_names = Vec::new();
            for (n, e) in &chart_lets {
                full_scope.check(e, &format!("{key}.let.{n}"), &local_names, true)?;
                local_names.push(n.clone());
            }
            let chart_forms = forms(ct, &key)?;
            for f in &chart_forms {
                full_scope.check(&f.expr, &format!("{key}.forms"), &local_names, true)?;
            }
            charts.push(Chart {
                name: cname.clone(),
                coordinates,
                bounds,
                state: state_map,
                inverse,
                branch,
                roots,
                lets: chart_lets,
                forms: chart_forms,
            });
        }
    }

    let mut sets = Vec::new();
    if let Some(sv) = doc.get("sets") {
        for (sname, s) in table(sv, "sets")? {
            let key = format!("sets.{sname}");
            let st = table(s, &key)?;
            only_keys(st, &key, &["constraints", "description"])?;
            let cs = constraints(st, &key, "constraints")?;
            for (i, c) in cs.iter().enumerate() {
                scope.check(&c.gap(), &format!("{key}.constraints[{i}]"), &[], true)?;
            }
            sets.push(Set {
                name: sname.clone(),
                doc: string_field(st, &key, "description")?.unwrap_or_default(),
                constraints: cs,
            });
        }
    }

    let equilibrium = match doc.get("equilibrium") {
        None => None,
        Some(v) => {
            let et = table(v, "equilibrium")?;
            only_keys(et, "equilibrium", &["state", "input"])?;
            let param_scope = Scope {
                state: Vec::new(),
                coordinates: Vec::new(),
                parameters: scope.parameters.clone(),
                inputs: Vec::new(),
                definitions: scope
                    .definitions
                    .iter()
                    .filter(|d| !scope.state_dependent.contains(*d))
                    .cloned()
                    .collect(),
                state_dependent: HashSet::new(),
            };
            let read_map = |field: &str, names: &[String]| -> R<Vec<Expr>> {
                let k = format!("equilibrium.{field}");
                let t = match et.get(field) {
                    Some(v) => table(v, &k)?,
                    None if names.is_empty() => return Ok(Vec::new()),
                    None => return err(&k, "missing"),
                };
                only_keys(t, &k, &names.iter().map(|s| s.as_str()).collect::<Vec<_>>())?;
                names
                    .iter()
                    .map(|n| {
                        let kk = format!("{k}.{n}");
                        let e = expression(
                            &text(
                                t.get(n).ok_or_else(|| ModelError {
                                    key: kk.clone(),
                                    message: "missing".into(),
                                })?,
                                &kk,
                            )?,
                            &kk,
                        )?;
                        param_scope.check(&e, &kk, &[], true)?;
                        Ok(e)
                    })
                    .collect()
            };
            Some(Equilibrium {
                state: read_map("state", &state_names)?,
                input: read_map("input", &scope.inputs)?,
            })
        }
    };

    let mut claims = Vec::new();
    if let Some(cv) = doc.get("claims") {
        for (cname, c) in table(cv, "claims")? {
            let key = format!("claims.{cname}");
            if cname.is_empty()
                || !cname
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
            {
                return err(&key, "a claim name is lowercase letters, digits and -");
            }
            let mut settings = table(c, &key)?.clone();
            let doc_text = match settings.remove("description") {
                Some(v) => text(&v, &format!("{key}.description"))?,
                None => String::new(),
            };
            if !settings.contains_key("kind") {
                return err(&format!("{key}.kind"), "a claim needs its kind");
            }
            claims.push(ClaimDecl {
                name: cname.clone(),
                doc: doc_text,
                settings,
            });
        }
    }

    Ok(Model {
        name,
        title,
        source: source_text,
        units,
        state,
        inputs,
        parameters,
        definitions,
        domain,
        branches,
        charts,
        sets,
        equilibrium,
        claims,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"
name = "halving"
title = "x ↦ x/2"
state = ["x"]
[parameters.a]
range = "[0, 1)"
[definitions]
V = "x^2"
[branches.only]
steps = ["x = a*x/2"]
[sets.unit]
constraints = ["V <= 1"]
[claims.inv]
kind = "invariance"
set = "unit"
"#;

    #[test]
    fn reads_a_small_model() {
        let m = read(SMALL).unwrap();
        assert_eq!(m.state[0].name, "x");
        assert_eq!(m.parameters[0].hi, Bound::Finite(1.into()));
        assert!(m.parameters[0].hi_open);
        assert_eq!(m.branches[0].steps[0].values[0].to_string(), "a * x / 2");
        assert_eq!(m.claims[0].name, "inv");
    }

    #[test]
    fn errors_name_their_key() {
        let bad = SMALL.replace("x = a*x/2", "x = a*y/2");
        let e = read(&bad).unwrap_err();
        assert_eq!(e.key, "branches.only.steps[0]");
        assert!(e.message.contains("unknown name 'y'"), "{e}");
        let bad = SMALL.replace("range = \"[0, 1)\"", "range = 0.5");
        assert!(read(&bad).unwrap_err().message.contains("strings"));
        let bad = SMALL.replace("V = \"x^2\"", "V = \"W\"\nW = \"V\"");
        assert!(read(&bad).unwrap_err().message.contains("cycle"));
        let bad = SMALL.replace("steps = [\"x = a*x/2\"]", "steps = [\"x = V\"]");
        assert!(read(&bad)
            .unwrap_err()
            .message
            .contains("depends on the state"));
        let bad = format!("extra = 1\n{SMALL}");
        assert_eq!(read(&bad).unwrap_err().key, "extra");
    }

    #[test]
    fn steps_split_at_top_level_commas() {
        let s = step("b, v = min(b, 1) + 2, v - 1", "k").unwrap();
        assert_eq!(s.targets, vec!["b", "v"]);
        assert_eq!(s.values[0].to_string(), "min(b, 1) + 2");
        assert!(step("b <= 2", "k").is_err());
    }

    #[test]
    fn form_keys() {
        assert_eq!(
            quantity("E' - E", "k").unwrap(),
            Quantity::Change("E".into())
        );
        assert_eq!(
            quantity("beta'", "k").unwrap(),
            Quantity::Image("beta".into())
        );
        assert_eq!(quantity("tc", "k").unwrap(), Quantity::Here("tc".into()));
        assert!(quantity("E' - F", "k").is_err());
    }
}
