//! A model compiled for evaluation at the points of one *place*: a chart, or the state
//! space itself (`proofs/model-format.md`, "Evaluation").
//!
//! The program's inputs are the place's coordinates, then the parameters, then (open loop)
//! the control inputs, or (closed loop u = u* + K(x − x*)) the gain's entries. It computes, in
//! this order: the state at the point (a chart's state map), the definitions, the local
//! definitions, and for each branch the guard, the steps (a chart's roots replace the branch's
//! roots there), the image, the definitions at the image and the `requires` conditions.
//!
//! In [`Mode::Proof`] every form is met with the quantity it is a form of (`Scalar::meet`), and
//! the name then stands for the meet. In [`Mode::Identity`] nothing is met: each form and its
//! quantity are recorded as an [`Obligation`] to be proved exactly, roots are replaced by their
//! forms, and the place's further identities (a chart's maps inverse to each other, its roots
//! zeros of their gaps, a root's contact at its lower end) are added.

use super::program::{Builder, CompileError, Narrow, Program, Slot};
use crate::model::expr::{BinOp, Constraint, Expr};
use crate::model::{Branch, Form, Model, Quantity};
use std::collections::HashMap;

/// Where the points are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Place {
    /// In state coordinates; branches are decided per box by their guards.
    State,
    /// In chart number k's coordinates; its branch applies.
    Chart(usize),
}

/// Whether forms are met (proofs) or recorded (identities).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Forms narrow their quantities.
    Proof,
    /// Forms become obligations.
    Identity,
}

/// The control law the steps see, for models with inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loop {
    /// The inputs are program inputs.
    Open,
    /// u = u* + K(x − x*), K's entries program inputs `K[i,j]` (row i: input i).
    Closed,
}

/// A constraint lhs ≤ rhs (or <) as two slots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotConstraint {
    /// The left side.
    pub lhs: Slot,
    /// The right side.
    pub rhs: Slot,
    /// Strict.
    pub strict: bool,
}

/// What a claim adds to a place: the constraints it assumes (step 6), expressions at the point
/// after them, constraints at every branch's image, and whether to locate the image in every
/// chart.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// Assumed constraints (narrowing).
    pub assume: Vec<Constraint>,
    /// Named expressions at the point, after the narrowing (exported under their names).
    pub point: Vec<(String, Expr)>,
    /// Constraints at each branch's image (after its forms).
    pub image: Vec<Constraint>,
    /// Constraints at the point to be proved, not assumed: compiled after the assumptions and
    /// never narrowing (a claim that a box lies in a set).
    pub check: Vec<Constraint>,
    /// Compile every chart's inverse at each branch's image.
    pub locate: bool,
}

/// A branch's slots.
#[derive(Clone, Debug)]
pub struct BranchSlots {
    /// The branch's index in the model.
    pub index: usize,
    /// Its guard.
    pub guard: Vec<SlotConstraint>,
    /// The image, one slot per state variable.
    pub image: Vec<Slot>,
    /// Its validity conditions.
    pub requires: Vec<SlotConstraint>,
    /// The claim's image constraints (`Extras::image`).
    pub image_constraints: Vec<SlotConstraint>,
    /// The image's coordinates in each chart (`Extras::locate`), or the image itself for the
    /// state space (last).
    pub located: Vec<Vec<Slot>>,
}

/// Two slots to be proved equal exactly, and what the equality says.
#[derive(Clone, Debug)]
pub struct Obligation {
    /// What it says, for error messages and reports.
    pub what: String,
    /// One side.
    pub a: Slot,
    /// The other.
    pub b: Slot,
}

/// A compiled place.
#[derive(Clone, Debug)]
pub struct Context {
    /// The program.
    pub program: Program,
    /// The place.
    pub place: Place,
    /// The state at the point, one slot per state variable.
    pub state: Vec<Slot>,
    /// The place's own domain: the model's domain constraints.
    pub domain: Vec<SlotConstraint>,
    /// The claim's assumed constraints.
    pub assume: Vec<SlotConstraint>,
    /// Their narrowings, sorted.
    pub narrow: Vec<Narrow>,
    /// The claim's constraints to prove at the point (`Extras::check`).
    pub check: Vec<SlotConstraint>,
    /// The branches compiled (a chart: its own; the state space: all).
    pub branches: Vec<BranchSlots>,
    /// Identity obligations (`Mode::Identity` only).
    pub obligations: Vec<Obligation>,
    /// The number of coordinates (the first inputs).
    pub dims: usize,
}

/// The coordinate names of a place.
pub fn coordinates(model: &Model, place: Place) -> Vec<String> {
    match place {
        Place::State => model.state.iter().map(|v| v.name.clone()).collect(),
        Place::Chart(k) => model.charts[k].coordinates.clone(),
    }
}

/// The name of gain entry (i, j) as a program input.
pub fn gain_name(i: usize, j: usize) -> String {
    format!("K[{},{}]", i + 1, j + 1)
}

struct Compiler<'m> {
    model: &'m Model,
    b: Builder,
    mode: Mode,
    obligations: Vec<Obligation>,
}

impl<'m> Compiler<'m> {
    fn expr(&mut self, e: &Expr, what: &str) -> Result<Slot, CompileError> {
        self.b
            .expr(e)
            .map_err(|err| CompileError(format!("{what}: {err}")))
    }

    fn constraint(&mut self, c: &Constraint, what: &str) -> Result<SlotConstraint, CompileError> {
        Ok(SlotConstraint {
            lhs: self.expr(&c.lhs, what)?,
            rhs: self.expr(&c.rhs, what)?,
            strict: c.strict,
        })
    }

    /// Applies a form: meets (proof) or records (identity) `slot` with the form's expression,
    /// returning the slot the quantity's name should stand for.
    fn form(&mut self, slot: Slot, form: &Form, where_: &str) -> Result<Slot, CompileError> {
        let f = self.expr(&form.expr, &format!("{where_} form {}", form.quantity))?;
        Ok(match self.mode {
            Mode::Proof => self.b.meet(slot, f),
            Mode::Identity => {
                self.obligations.push(Obligation {
                    what: format!("{where_}: {} = {}", form.quantity, form.expr),
                    a: slot,
                    b: f,
                });
                slot
            }
        })
    }

    fn definitions(&mut self, suffix: &str, export: bool) -> Result<(), CompileError> {
        for (name, e) in &self.model.definitions {
            let s = self.expr(e, &format!("definition {name}"))?;
            self.b.bind(name, s);
            if export {
                self.b.export(&format!("{name}{suffix}"), s);
            }
        }
        Ok(())
    }

    fn lets(&mut self, lets: &[(String, Expr)], where_: &str) -> Result<(), CompileError> {
        for (name, e) in lets {
            let s = self.expr(e, &format!("{where_} let {name}"))?;
            self.b.bind(name, s);
            self.b.export(name, s);
        }
        Ok(())
    }

    fn here_forms(&mut self, forms: &[Form], where_: &str) -> Result<(), CompileError> {
        for f in forms {
            if let Quantity::Here(name) = &f.quantity {
                if self.model.definition(name).is_some() {
                    let s = self
                        .b
                        .lookup(name)
                        .ok_or_else(|| CompileError(format!("{where_}: no '{name}'")))?;
                    let m = self.form(s, f, where_)?;
                    self.b.bind(name, m);
                    self.b.export(name, m);
                }
            }
        }
        Ok(())
    }

    /// Compiles one branch's guard, steps, image, image definitions and forms.
    fn branch(
        &mut self,
        index: usize,
        forms: &[Form],
        roots: &[(String, Expr)],
        where_: &str,
        extras: &Extras,
    ) -> Result<BranchSlots, CompileError> {
        let model = self.model;
        let br: &Branch = &model.branches[index];
        let p = format!("{}.", br.name);
        let guard = br
            .guard
            .iter()
            .map(|c| self.constraint(c, &format!("branch {} guard", br.name)))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, g) in guard.iter().enumerate() {
            self.b.export(&format!("{p}guard{i}.lhs"), g.lhs);
            self.b.export(&format!("{p}guard{i}.rhs"), g.rhs);
        }
        let point_state: Vec<Slot> = model
            .state
            .iter()
            .map(|v| {
                self.b
                    .lookup(&v.name)
                    .ok_or_else(|| CompileError(format!("no value for {}", v.name)))
            })
            .collect::<Result<_, _>>()?;
        let root_form = |name: &str| -> Option<&Form> {
            forms
                .iter()
                .find(|f| f.quantity == Quantity::Here(name.to_string()))
        };
        // A chart's root must lie in its root's interval [lo, hi]: checked on every box as a
        // validity condition of the branch (that it is the first zero there is the model's
        // assertion, `proofs/model-format.md`).
        let mut root_ranges = Vec::new();
        for (si, step) in br.steps.iter().enumerate() {
            let mut slots = Vec::new();
            for (t, v) in step.targets.iter().zip(&step.values) {
                let what = format!("branch {} step {}", br.name, si + 1);
                let chart_root = roots.iter().find(|(n, _)| n == t);
                let s = match (v, chart_root) {
                    (Expr::Root { body, var, lo, hi }, Some((_, value))) => {
                        let s = self.expr(value, &what)?;
                        let (lo, hi) = (self.expr(lo, &what)?, self.expr(hi, &what)?);
                        root_ranges.push(SlotConstraint {
                            lhs: lo,
                            rhs: s,
                            strict: false,
                        });
                        root_ranges.push(SlotConstraint {
                            lhs: s,
                            rhs: hi,
                            strict: false,
                        });
                        if self.mode == Mode::Identity {
                            self.root_is_zero(
                                body,
                                var,
                                s,
                                &format!("{where_}: {t} = {value} is a zero of its gap"),
                            )?;
                        }
                        s
                    }
                    (Expr::Root { body, var, lo, .. }, None) => match (self.mode, root_form(t)) {
                        (Mode::Identity, Some(f)) => {
                            let s = self.expr(&f.expr, &what)?;
                            self.root_is_zero(
                                body,
                                var,
                                s,
                                &format!("{where_}: form {t} = {} is a zero of its gap", f.expr),
                            )?;
                            let _ = lo;
                            s
                        }
                        (Mode::Identity, None) => self.expr(v, &what)?,
                        (Mode::Proof, form) => {
                            // The hint is computed before the root that starts from it.
                            let h = match form {
                                Some(f) => Some(self.expr(&f.expr, &what)?),
                                None => None,
                            };
                            let s = self.expr(v, &what)?;
                            if let Some(h) = h {
                                self.b.hint_root(s, h)?;
                            }
                            s
                        }
                    },
                    _ => self.expr(v, &what)?,
                };
                slots.push(s);
            }
            for (t, s) in step.targets.iter().zip(slots) {
                self.b.bind(t, s);
                self.b.export(&format!("{p}{t}"), s);
            }
        }
        let image: Vec<Slot> = model
            .state
            .iter()
            .map(|v| {
                self.b
                    .lookup(&v.name)
                    .ok_or_else(|| CompileError(format!("no value for {}", v.name)))
            })
            .collect::<Result<_, _>>()?;
        let mut requires = br
            .requires
            .iter()
            .map(|c| self.constraint(c, &format!("branch {} requires", br.name)))
            .collect::<Result<Vec<_>, _>>()?;
        requires.extend(root_ranges);
        // Definitions at the image: the state names now stand for the image.
        let here: HashMap<String, Slot> = model
            .definitions
            .iter()
            .filter_map(|(n, _)| self.b.lookup(n).map(|s| (n.clone(), s)))
            .collect();
        let mut image_defs: HashMap<String, Slot> = HashMap::new();
        for (name, e) in &model.definitions {
            let s = self.expr(e, &format!("definition {name} at the image"))?;
            self.b.bind(name, s);
            image_defs.insert(name.clone(), s);
        }
        for (k, v) in model.state.iter().enumerate() {
            image_defs.insert(v.name.clone(), image[k]);
        }
        // Back to the point for the forms (they are written at the point).
        for (n, s) in &here {
            self.b.bind(n, *s);
        }
        for (v, s) in model.state.iter().zip(&point_state) {
            self.b.bind(&v.name, *s);
        }
        let mut image_out = image.clone();
        for f in forms {
            match &f.quantity {
                Quantity::Image(name) => {
                    let s = *image_defs
                        .get(name)
                        .ok_or_else(|| CompileError(format!("{where_}: no quantity {name}'")))?;
                    let m = self.form(s, f, where_)?;
                    image_defs.insert(name.clone(), m);
                    if let Some(k) = model.state_index(name) {
                        image_out[k] = m;
                    }
                }
                Quantity::Change(name) => {
                    let (img, at) = match (image_defs.get(name), here.get(name)) {
                        (Some(a), Some(b)) => (*a, *b),
                        _ => return Err(CompileError(format!("{where_}: no definition {name}"))),
                    };
                    let change_name = format!("{p}{name}'-{name}");
                    let ch = match self.b.lookup(&change_name) {
                        Some(c) => c,
                        None => self.b.bin(BinOp::Sub, img, at),
                    };
                    let m = self.form(ch, f, where_)?;
                    self.b.bind(&change_name, m);
                    self.b.export(&change_name, m);
                }
                Quantity::Here(_) => {}
            }
        }
        for (n, s) in &image_defs {
            self.b.export(&format!("{p}{n}'"), *s);
        }
        // The change of every definition, where no form gave one.
        for (n, at) in &here {
            let name = format!("{p}{n}'-{n}");
            if self.b.lookup(&name).is_none() {
                let c = self.b.bin(BinOp::Sub, image_defs[n], *at);
                self.b.export(&name, c);
            }
        }
        for (i, r) in requires.iter().enumerate() {
            self.b.export(&format!("{p}requires{i}.lhs"), r.lhs);
            self.b.export(&format!("{p}requires{i}.rhs"), r.rhs);
        }
        // The claim's image constraints and locations: names stand for the image values.
        let point_bindings: Vec<(String, Option<Slot>)> = image_defs
            .keys()
            .map(|n| (n.clone(), self.b.lookup(n)))
            .collect();
        for (n, s) in &image_defs {
            self.b.bind(n, *s);
        }
        let image_constraints = extras
            .image
            .iter()
            .map(|c| self.constraint(c, &format!("branch {} image constraint", br.name)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut located = Vec::new();
        if extras.locate {
            for chart in &model.charts {
                let coords = chart
                    .inverse
                    .iter()
                    .map(|e| self.expr(e, &format!("chart {} inverse at the image", chart.name)))
                    .collect::<Result<Vec<_>, _>>()?;
                located.push(coords);
            }
            located.push(image_out.clone());
        }
        for (n, s) in point_bindings {
            if let Some(s) = s {
                self.b.bind(&n, s);
            }
        }
        Ok(BranchSlots {
            index,
            guard,
            image: image_out,
            requires,
            image_constraints,
            located,
        })
    }

    /// Obligation: the root's gap vanishes at t = `value`.
    fn root_is_zero(
        &mut self,
        body: &Expr,
        var: &str,
        value: Slot,
        what: &str,
    ) -> Result<(), CompileError> {
        self.b.bind(var, value);
        let g = self.expr(body, what)?;
        let zero = self.b.constant(&rug::Rational::new());
        self.obligations.push(Obligation {
            what: what.to_string(),
            a: g,
            b: zero,
        });
        Ok(())
    }
}

/// Compiles `model` at `place`.
pub fn compile(
    model: &Model,
    place: Place,
    mode: Mode,
    control: Loop,
    extras: &Extras,
) -> Result<Context, CompileError> {
    let mut c = Compiler {
        model,
        b: Builder::new(),
        mode,
        obligations: Vec::new(),
    };
    c.b.contact = Some(Box::new(contact));
    let coords = coordinates(model, place);
    let coord_slots: Vec<Slot> = coords.iter().map(|n| c.b.input(n)).collect();
    for p in &model.parameters {
        c.b.input(&p.var.name);
    }
    // The state at the point.
    let state: Vec<Slot> = match place {
        Place::State => coord_slots.clone(),
        Place::Chart(k) => {
            let chart = &model.charts[k];
            let slots = chart
                .state
                .iter()
                .map(|e| c.expr(e, &format!("chart {} state", chart.name)))
                .collect::<Result<Vec<_>, _>>()?;
            for (v, s) in model.state.iter().zip(&slots) {
                c.b.bind(&v.name, *s);
            }
            slots
        }
    };
    for (v, s) in model.state.iter().zip(&state) {
        c.b.export(&v.name, *s);
    }
    // Inputs.
    match control {
        Loop::Open => {
            for u in &model.inputs {
                c.b.input(&u.name);
            }
        }
        Loop::Closed => {
            let eq = model.equilibrium.as_ref().ok_or_else(|| {
                CompileError("a closed loop needs the model's equilibrium".into())
            })?;
            let gains: Vec<Vec<Slot>> = (0..model.inputs.len())
                .map(|i| {
                    (0..model.state.len())
                        .map(|j| c.b.input(&gain_name(i, j)))
                        .collect()
                })
                .collect();
            // The equilibrium may name the definitions that use no state and no input.
            for (name, e) in model.parameter_definitions() {
                let s = c.expr(e, &format!("definition {name}"))?;
                c.b.bind(name, s);
            }
            let xs = eq
                .state
                .iter()
                .map(|e| c.expr(e, "equilibrium state"))
                .collect::<Result<Vec<_>, _>>()?;
            for (i, u) in model.inputs.iter().enumerate() {
                let mut s = c.expr(&eq.input[i], "equilibrium input")?;
                for j in 0..model.state.len() {
                    let dx = c.b.bin(BinOp::Sub, state[j], xs[j]);
                    let term = c.b.bin(BinOp::Mul, gains[i][j], dx);
                    s = c.b.bin(BinOp::Add, s, term);
                }
                c.b.bind(&u.name, s);
                c.b.export(&u.name, s);
            }
        }
    }
    c.definitions("", true)?;
    let domain = model
        .domain
        .iter()
        .map(|k| c.constraint(k, "domain"))
        .collect::<Result<Vec<_>, _>>()?;
    let (branch_list, lets, forms, roots, where_): (Vec<usize>, _, _, _, String) = match place {
        Place::State => (
            (0..model.branches.len()).collect(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            "state space".to_string(),
        ),
        Place::Chart(k) => {
            let ch = &model.charts[k];
            let bi = model
                .branches
                .iter()
                .position(|b| b.name == ch.branch)
                .ok_or_else(|| {
                    CompileError(format!("chart {}: no branch {}", ch.name, ch.branch))
                })?;
            (
                vec![bi],
                ch.lets.clone(),
                ch.forms.clone(),
                ch.roots.clone(),
                format!("chart {}", ch.name),
            )
        }
    };
    c.lets(&lets, &where_)?;
    c.here_forms(&forms, &where_)?;
    // Step 6: the claim's assumptions, then their narrowings, then its point expressions.
    let assume = extras
        .assume
        .iter()
        .map(|k| c.constraint(k, "assumed constraint"))
        .collect::<Result<Vec<_>, _>>()?;
    let at = c.b.len().saturating_sub(1);
    let mut narrow = Vec::new();
    for (k, sc) in extras.assume.iter().zip(&assume) {
        if matches!(k.lhs, Expr::Var(_)) {
            narrow.push(Narrow {
                at,
                target: sc.lhs,
                by: sc.rhs,
                upper: true,
            });
        }
        if matches!(k.rhs, Expr::Var(_)) {
            narrow.push(Narrow {
                at,
                target: sc.rhs,
                by: sc.lhs,
                upper: false,
            });
        }
    }
    let check = extras
        .check
        .iter()
        .map(|k| c.constraint(k, "constraint to prove"))
        .collect::<Result<Vec<_>, _>>()?;
    for (name, e) in &extras.point {
        let s = c.expr(e, &format!("claim expression {name}"))?;
        c.b.export(name, s);
    }
    let mut branches = Vec::new();
    for bi in branch_list {
        let br = &model.branches[bi];
        // Branch lets and forms are in state coordinates: they apply in the state space only.
        let (bforms, here_name) = if place == Place::State {
            (br.forms.clone(), format!("branch {}", br.name))
        } else {
            (forms.clone(), where_.clone())
        };
        if place == Place::State {
            c.lets(&br.lets, &here_name)?;
        }
        branches.push(c.branch(bi, &bforms, &roots, &here_name, extras)?);
    }
    if mode == Mode::Identity {
        if let Place::Chart(k) = place {
            chart_inverse_obligations(&mut c, k, &coord_slots, &state)?;
        }
    }
    Ok(Context {
        program: c.b.finish(),
        place,
        state,
        domain,
        assume,
        narrow,
        check,
        branches,
        obligations: c.obligations,
        dims: coords.len(),
    })
}

/// ψ(φ(y)) = y for a chart's state map φ and inverse ψ.
fn chart_inverse_obligations(
    c: &mut Compiler<'_>,
    k: usize,
    coords: &[Slot],
    state: &[Slot],
) -> Result<(), CompileError> {
    let chart = &c.model.charts[k];
    for (v, s) in c.model.state.iter().zip(state) {
        c.b.bind(&v.name, *s);
    }
    for (i, e) in chart.inverse.iter().enumerate() {
        let s = c.expr(e, &format!("chart {} inverse", chart.name))?;
        c.obligations.push(Obligation {
            what: format!(
                "chart {}: inverse.{} of the state map is {}",
                chart.name, chart.coordinates[i], chart.coordinates[i]
            ),
            a: s,
            b: coords[i],
        });
    }
    Ok(())
}

/// Whether `body` vanishes identically at `var` = `lo` (exactly, by `symbolic`).
pub fn contact(body: &Expr, var: &str, lo: &Expr) -> bool {
    let at_lo = body.substitute(&|n| (n == var).then(|| lo.clone()));
    super::identity::vanishes(&at_lo)
}

/// Compiles expressions of the given inputs (names of state variables or parameters), after
/// `bindings` (names bound to expressions, in order), with the definitions they use compiled
/// on demand; an expression that needs any other name is an error. Used for functions of the
/// parameters (bounds, centres) and of one coordinate and the parameters (the peak rule's
/// majorants).
pub fn compile_function(
    model: &Model,
    inputs: &[String],
    bindings: &[(String, Expr)],
    exprs: &[Expr],
) -> Result<(Program, Vec<Slot>), CompileError> {
    let mut b = Builder::new();
    b.contact = Some(Box::new(contact));
    for n in inputs {
        b.input(n);
    }
    fn need(model: &Model, b: &mut Builder, e: &Expr) -> Result<(), CompileError> {
        for name in e.vars() {
            if b.lookup(&name).is_some() {
                continue;
            }
            match model.definition(&name) {
                Some(d) => {
                    need(model, b, d)?;
                    let s = b.expr(d)?;
                    b.bind(&name, s);
                }
                None => return Err(CompileError(format!("'{name}' is not available here"))),
            }
        }
        Ok(())
    }
    for (name, e) in bindings {
        need(model, &mut b, e)?;
        let s = b.expr(e)?;
        b.bind(name, s);
    }
    let mut out = Vec::new();
    for e in exprs {
        need(model, &mut b, e)?;
        out.push(b.expr(e)?);
    }
    Ok((b.finish(), out))
}
