//! A hybrid impact map described as data: the model a user writes in a model file
//! (`proofs/model-format.md`), read by [`file::read`] and written into every certificate in
//! the canonical form of [`canonical`].
//!
//! A model is a return map x ↦ x' on a state space:
//! - state variables, parameters (each proved over an interval), control inputs, constants,
//!   and named definitions (expressions of the state and parameters);
//! - the return map as *branches*, each selected by a guard (a conjunction of inequalities)
//!   and computed by *steps*: assignments whose right sides are expressions, among them the
//!   certified impact time `root(g, t, lo, hi)`;
//! - optional *charts*: coordinates of a part of the state space (a possibly unbounded box),
//!   the state as a function of them, and the branch that applies there, so that a guard
//!   becomes a box face (`proofs/charts.md`);
//! - *forms*: other expressions for the same quantity (a definition, an image component, the
//!   change of a function), each proved equal to it by an exact identity, that give tighter
//!   enclosures;
//! - named sets, an equilibrium and a linear feedback law for systems with control, and the
//!   claims to prove.

pub mod canonical;
pub mod expr;
pub mod file;
pub mod parse;

use expr::{Constraint, Expr};
use rug::Rational;

/// A named variable with a description.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// The name used in expressions.
    pub name: String,
    /// What it is, for reports.
    pub doc: String,
}

/// An end of a closed interval in the extended reals.
#[derive(Clone, Debug, PartialEq)]
pub enum Bound {
    /// An exact rational.
    Finite(Rational),
    /// −∞.
    NegInf,
    /// +∞.
    PosInf,
}

impl Bound {
    /// The value as the nearest binary64, rounded down (`down`) or up.
    pub fn to_f64(&self, down: bool) -> f64 {
        match self {
            Bound::NegInf => f64::NEG_INFINITY,
            Bound::PosInf => f64::INFINITY,
            Bound::Finite(r) => crate::eval::scalar::rational_bound(r, down),
        }
    }
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Bound::NegInf => write!(f, "-inf"),
            Bound::PosInf => write!(f, "inf"),
            Bound::Finite(r) if *r.denom() == 1 => write!(f, "{}", r.numer()),
            Bound::Finite(r) => write!(f, "{}/{}", r.numer(), r.denom()),
        }
    }
}

/// A model parameter and the range of values it may take.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Name and description.
    pub var: Var,
    /// The smallest admissible value.
    pub lo: Bound,
    /// The largest admissible value.
    pub hi: Bound,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Whether `hi` itself is excluded.
    pub hi_open: bool,
}

/// One assignment step `a, b = e1, e2` (simultaneous: every right side sees the values
/// before the step).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The names assigned (state variables, or new step variables).
    pub targets: Vec<String>,
    /// Their new values.
    pub values: Vec<Expr>,
}

/// A quantity that a form gives another expression for.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Quantity {
    /// A definition, step variable or root at the point (`E`, `tc`).
    Here(String),
    /// A state variable or definition at the image (`beta'`, `E'`).
    Image(String),
    /// The change of a definition over one return (`E' - E`).
    Change(String),
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Quantity::Here(n) => write!(f, "{n}"),
            Quantity::Image(n) => write!(f, "{n}'"),
            Quantity::Change(n) => write!(f, "{n}' - {n}"),
        }
    }
}

/// Another expression for a quantity, to be proved equal to it exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Form {
    /// What it is a form of.
    pub quantity: Quantity,
    /// The expression, in the names of its context (chart coordinates or state, parameters,
    /// definitions at the point, the context's local definitions).
    pub expr: Expr,
}

/// A branch of the return map.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// Its name.
    pub name: String,
    /// The branch applies where every guard holds.
    pub guard: Vec<Constraint>,
    /// The steps from the state to its image.
    pub steps: Vec<Step>,
    /// Conditions that must hold wherever the branch is used (physical validity, e.g. the
    /// flight stays in the juggling plane); a claim is proved only where they are proved.
    pub requires: Vec<Constraint>,
    /// Local definitions for its forms, in state coordinates.
    pub lets: Vec<(String, Expr)>,
    /// Forms in state coordinates.
    pub forms: Vec<Form>,
}

/// A chart: coordinates on a part of the state space in which one branch applies.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    /// Its name.
    pub name: String,
    /// The coordinate names.
    pub coordinates: Vec<String>,
    /// The chart's box, one closed interval per coordinate.
    pub bounds: Vec<(Bound, Bound)>,
    /// The state as a function of the coordinates, one expression per state variable.
    pub state: Vec<Expr>,
    /// The coordinates as a function of the state (to locate image points in the chart).
    pub inverse: Vec<Expr>,
    /// The branch that applies on the chart.
    pub branch: String,
    /// The values of the branch's roots in the chart (e.g. the impact time is a coordinate).
    pub roots: Vec<(String, Expr)>,
    /// Local definitions for its forms, in chart coordinates.
    pub lets: Vec<(String, Expr)>,
    /// Forms in chart coordinates.
    pub forms: Vec<Form>,
}

/// A named set of states.
#[derive(Clone, Debug, PartialEq)]
pub struct Set {
    /// Its name.
    pub name: String,
    /// What it is.
    pub doc: String,
    /// Its points satisfy the model's domain constraints and these.
    pub constraints: Vec<Constraint>,
}

/// The equilibrium of a system with inputs: a state and an input that the open loop fixes.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// x*, one expression of the parameters per state variable.
    pub state: Vec<Expr>,
    /// u*, one expression of the parameters per input.
    pub input: Vec<Expr>,
}

/// A claim as the model file declares it: a kind, and the kind's settings as TOML.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimDecl {
    /// Its name (stable: used in JSON, reports and `--claims`).
    pub name: String,
    /// What it says, for reports (the statement itself is generated from the kind).
    pub doc: String,
    /// The claim kind and its settings (`claims::spec` reads them).
    pub settings: toml::Table,
}

/// A model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Short name (file names, certificates).
    pub name: String,
    /// One-line title.
    pub title: String,
    /// Where the system comes from.
    pub source: String,
    /// The unit system every number is in.
    pub units: String,
    /// State variables.
    pub state: Vec<Var>,
    /// Control inputs.
    pub inputs: Vec<Var>,
    /// Parameters.
    pub parameters: Vec<Parameter>,
    /// Definitions, in an order in which each uses only earlier ones.
    pub definitions: Vec<(String, Expr)>,
    /// Constraints every state satisfies.
    pub domain: Vec<Constraint>,
    /// The branches of the return map.
    pub branches: Vec<Branch>,
    /// Charts (none: the claims are proved in state coordinates, guards decided per box).
    pub charts: Vec<Chart>,
    /// Named sets.
    pub sets: Vec<Set>,
    /// The equilibrium (systems with inputs).
    pub equilibrium: Option<Equilibrium>,
    /// The claims.
    pub claims: Vec<ClaimDecl>,
}

impl Model {
    /// The index of a state variable.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state.iter().position(|v| v.name == name)
    }

    /// The parameters' names, in order (the order of every parameter box).
    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.var.name.clone()).collect()
    }

    /// The index of a parameter.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.var.name == name)
    }

    /// A branch by name.
    pub fn branch(&self, name: &str) -> Option<&Branch> {
        self.branches.iter().find(|b| b.name == name)
    }

    /// A set by name.
    pub fn set(&self, name: &str) -> Option<&Set> {
        self.sets.iter().find(|s| s.name == name)
    }

    /// A claim by name.
    pub fn claim(&self, name: &str) -> Option<&ClaimDecl> {
        self.claims.iter().find(|c| c.name == name)
    }

    /// The definitions that use, directly or through earlier definitions, neither a state
    /// variable nor an input: the ones an equilibrium may name.
    pub fn parameter_definitions(&self) -> Vec<&(String, Expr)> {
        let dependent = state_dependent(&self.definitions, &self.state, &self.inputs);
        self.definitions
            .iter()
            .filter(|(n, _)| !dependent.contains(n))
            .collect()
    }

    /// A definition by name.
    pub fn definition(&self, name: &str) -> Option<&Expr> {
        self.definitions
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, e)| e)
    }
}

/// The names of the `definitions` (in order, each using only earlier ones) that use a state
/// variable or an input, directly or through an earlier definition.
pub fn state_dependent(
    definitions: &[(String, Expr)],
    state: &[Var],
    inputs: &[Var],
) -> std::collections::HashSet<String> {
    let mut dependent = std::collections::HashSet::new();
    for (n, e) in definitions {
        if e.vars()
            .iter()
            .any(|v| state.iter().chain(inputs).any(|s| &s.name == v) || dependent.contains(v))
        {
            dependent.insert(n.clone());
        }
    }
    dependent
}
