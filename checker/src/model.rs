//! The model a certificate carries, read from its canonical JSON form (`certificate-format.md`,
//! "The model") by strict serde records into the checker's own structs, with the rules the
//! evaluator relies on (unique names, matching lengths, known branches, a coordinate that
//! shares a state variable's name is the identity for it), and printed back in the spec's
//! infix notation.

use rug::Rational;
use serde::Deserialize;
use serde_json::Value as J;
use std::fmt;

/// A binary operator (in the order of `BOPS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BOp {
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
}

/// A function of one argument (in the order of `FNS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fn1 {
    Sqrt,
    Sin,
    Cos,
    Exp,
    Log,
    Atan,
    Abs,
    Sinc,
}

const BOPS: [&str; 6] = ["+", "-", "*", "/", "min", "max"];
const FNS: [&str; 8] = ["sqrt", "sin", "cos", "exp", "log", "atan", "abs", "sinc"];
const BOP: [BOp; 6] = [BOp::Add, BOp::Sub, BOp::Mul, BOp::Div, BOp::Min, BOp::Max];
pub const FN: [Fn1; 8] = [Fn1::Sqrt, Fn1::Sin, Fn1::Cos, Fn1::Exp, Fn1::Log, Fn1::Atan, Fn1::Abs, Fn1::Sinc];

/// An expression tree.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "J")]
pub enum Ex {
    Num(Rational),
    Pi,
    Var(String),
    Neg(Box<Ex>),
    Bin(BOp, Box<Ex>, Box<Ex>),
    Pow(Box<Ex>, i32),
    F(Fn1, Box<Ex>),
    /// root(gap, variable, lo, hi).
    Root(Box<Ex>, String, Box<Ex>, Box<Ex>),
}

/// A constraint a ≤ b (a < b if strict), read from `["<=" | "<", a, b]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "(String, Ex, Ex)")]
pub struct Con {
    pub a: Ex,
    pub b: Ex,
    pub strict: bool,
}

/// The quantity a form encloses: `X` at the point, `X'` at the image, or `X' - X`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Qk {
    Here,
    Image,
    Change,
}

/// A form `[[quantity, name], expression]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(from = "((Qk, String), Ex)")]
pub struct Form {
    pub q: Qk,
    pub name: String,
    pub e: Ex,
}

/// A side of a box or a range: a rational or ±∞ (`Inf(true)` is −∞).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "String")]
pub enum Bd {
    Q(Rational),
    Inf(bool),
}

pub type Named = Vec<(String, Ex)>;

/// A state variable or input.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Var {
    pub name: String,
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Branch {
    pub name: String,
    pub guard: Vec<Con>,
    pub steps: Vec<(Vec<String>, Vec<Ex>)>,
    pub requires: Vec<Con>,
    #[serde(rename = "let")]
    pub lets: Named,
    pub forms: Vec<Form>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chart {
    pub name: String,
    #[serde(rename = "coordinates")]
    pub coords: Vec<String>,
    #[serde(rename = "box")]
    pub bx: Vec<[Bd; 2]>,
    pub state: Vec<Ex>,
    pub inverse: Vec<Ex>,
    #[serde(rename = "branch")]
    pub branch_name: String,
    pub roots: Named,
    #[serde(rename = "let")]
    pub lets: Named,
    pub forms: Vec<Form>,
    /// The branch's index.
    #[serde(skip)]
    pub branch: usize,
}

/// A parameter: its admissible range and which ends are open.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    pub name: String,
    pub doc: String,
    pub range: [Bd; 2],
    pub open: [bool; 2],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Set {
    pub name: String,
    pub doc: String,
    #[serde(rename = "constraints")]
    pub cons: Vec<Con>,
}

/// The equilibrium (x*, u*).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Equilibrium {
    pub state: Vec<Ex>,
    pub input: Vec<Ex>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub name: String,
    pub title: String,
    pub source: String,
    pub units: String,
    pub state: Vec<Var>,
    pub inputs: Vec<Var>,
    #[serde(rename = "parameters")]
    pub params: Vec<Param>,
    #[serde(rename = "definitions")]
    pub defs: Named,
    pub domain: Vec<Con>,
    pub branches: Vec<Branch>,
    pub charts: Vec<Chart>,
    pub sets: Vec<Set>,
    #[serde(rename = "equilibrium")]
    pub eq: Option<Equilibrium>,
}

type R<T> = Result<T, String>;

/// An exact rational `"p"` or `"p/q"`.
pub fn rational(s: &str) -> R<Rational> {
    let ok = !s.is_empty() && s.bytes().all(|c| c.is_ascii_digit() || c == b'-' || c == b'/');
    ok.then(|| s.parse().ok()).flatten().ok_or(format!("schema: {s:?} is not a rational"))
}

impl TryFrom<J> for Ex {
    type Error = String;
    /// An expression from its canonical array form.
    fn try_from(j: J) -> R<Ex> {
        let v = j.as_array().ok_or("schema: an expression is not a list")?;
        let s = |i: usize| v.get(i).and_then(J::as_str).ok_or("schema: an expression's name");
        let arg =
            |i: usize| -> R<Box<Ex>> { Ok(Box::new(Ex::try_from(v.get(i).ok_or("schema: an operand")?.clone())?)) };
        let int = |j: &J| j.as_i64().filter(|n| n.abs() <= 1 << 16).map(|n| n as i32).ok_or("schema: an exponent");
        let (head, n) = (s(0)?, v.len());
        let (op, f) = (BOPS.iter().position(|b| *b == head), FNS.iter().position(|f| *f == head));
        Ok(match (head, n, op, f) {
            ("num", 2, ..) => Ex::Num(rational(s(1)?)?),
            ("pi", 1, ..) => Ex::Pi,
            ("var", 2, ..) => Ex::Var(s(1)?.into()),
            ("neg", 2, ..) => Ex::Neg(arg(1)?),
            ("^", 3, ..) => Ex::Pow(arg(1)?, int(&v[2])?),
            ("root", 5, ..) => Ex::Root(arg(1)?, s(2)?.into(), arg(3)?, arg(4)?),
            (_, 3, Some(o), _) => Ex::Bin(BOP[o], arg(1)?, arg(2)?),
            (_, 2, _, Some(f)) => Ex::F(FN[f], arg(1)?),
            _ => return Err(format!("schema: unknown expression {head:?}")),
        })
    }
}

impl TryFrom<(String, Ex, Ex)> for Con {
    type Error = String;
    fn try_from((op, a, b): (String, Ex, Ex)) -> R<Con> {
        ensure!(op == "<" || op == "<=", "schema: unknown comparison {op:?}");
        Ok(Con { a, b, strict: op == "<" })
    }
}

impl From<((Qk, String), Ex)> for Form {
    fn from(((q, name), e): ((Qk, String), Ex)) -> Form {
        Form { q, name, e }
    }
}

impl TryFrom<String> for Bd {
    type Error = String;
    fn try_from(s: String) -> R<Bd> {
        match s.as_str() {
            "inf" | "-inf" => Ok(Bd::Inf(s == "-inf")),
            _ => rational(&s).map(Bd::Q),
        }
    }
}

impl Bd {
    /// The binary64 value equal to this bound (±∞ for the infinite ones), if there is one.
    pub fn exact(&self) -> Option<f64> {
        match self {
            Bd::Q(q) => Some(q.to_f64()).filter(|x| Rational::from_f64(*x).is_some_and(|r| r == *q)),
            Bd::Inf(neg) => Some(if *neg { f64::NEG_INFINITY } else { f64::INFINITY }),
        }
    }
    /// Whether `self` < x (≤ x unless `open`) as a lower end, or x < `self` as an upper end.
    pub fn admits(&self, x: f64, open: bool, lower: bool) -> bool {
        match (self, Rational::from_f64(x)) {
            (Bd::Inf(neg), _) => *neg == lower,
            (Bd::Q(q), Some(r)) => (if lower { r > *q } else { r < *q }) || (!open && r == *q),
            _ => false,
        }
    }
}

fn join<T: fmt::Display>(v: impl IntoIterator<Item = T>) -> String {
    v.into_iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")
}

/// Whether the names are distinct.
pub fn unique<'a>(v: impl IntoIterator<Item = &'a String>) -> bool {
    let v: Vec<&String> = v.into_iter().collect();
    v.iter().enumerate().all(|(i, n)| !v[..i].contains(n))
}

impl Model {
    /// Reads a model's canonical form and validates it.
    pub fn read(text: &str) -> R<Model> {
        let mut m: Model = serde_json::from_str(text).map_err(|e| format!("schema: model: {e}"))?;
        for c in &mut m.charts {
            let b = m.branches.iter().position(|b| b.name == c.branch_name);
            c.branch = b.ok_or(format!("schema: chart {}: unknown branch", c.name))?;
        }
        m.validate().map(|_| m).map_err(|e| format!("schema: model: {e}"))
    }

    fn validate(&self) -> R<()> {
        let vars = self.state.iter().chain(&self.inputs).map(|v| &v.name);
        let names = vars.chain(self.params.iter().map(|p| &p.name)).chain(self.defs.iter().map(|d| &d.0));
        ensure!(unique(names), "a name is not unique");
        ensure!(unique(self.branches.iter().map(|b| &b.name)), "a branch name is not unique");
        ensure!(unique(self.charts.iter().map(|b| &b.name)), "a chart name is not unique");
        ensure!(unique(self.sets.iter().map(|s| &s.name)), "a set name is not unique");
        let interval = |b: &[Bd; 2]| match b {
            [Bd::Inf(false), _] | [_, Bd::Inf(true)] => false,
            [Bd::Q(a), Bd::Q(b)] => a <= b,
            _ => true,
        };
        ensure!(self.params.iter().all(|p| interval(&p.range)), "a parameter range is empty");
        for c in &self.charts {
            let n = c.coords.len();
            let ok = c.bx.len() == n && c.inverse.len() == n && c.state.len() == self.state.len();
            ensure!(ok && c.name != "state" && unique(&c.coords), "chart {}: its lists differ", c.name);
            let mut named = self.state.iter().zip(&c.state);
            let named = named.any(|(v, e)| c.coords.contains(&v.name) && *e != Ex::Var(v.name.clone()));
            ensure!(!named, "chart {}: a coordinate named as a state variable is not itself", c.name);
            ensure!(c.bx.iter().all(interval), "chart {}: a box side is empty", c.name);
        }
        let (n, nu) = (self.state.len(), self.inputs.len());
        ensure!(self.eq.as_ref().is_none_or(|e| e.state.len() == n && e.input.len() == nu), "equilibrium");
        Ok(())
    }

    pub fn branch(&self, name: &str) -> Option<usize> {
        self.branches.iter().position(|b| b.name == name)
    }
    pub fn set(&self, name: &str) -> Option<usize> {
        self.sets.iter().position(|s| s.name == name)
    }
    pub fn def(&self, name: &str) -> Option<&Ex> {
        self.defs.iter().find(|d| d.0 == name).map(|d| &d.1)
    }
    /// A place by name: `state` (`None`) or a chart.
    pub fn place(&self, name: &str) -> R<Option<usize>> {
        let c = self.charts.iter().position(|c| c.name == name);
        if name == "state" {
            Ok(None)
        } else {
            c.map(Some).ok_or(format!("unknown place {name:?}"))
        }
    }
    pub fn place_name(&self, p: Option<usize>) -> &str {
        p.map_or("state", |c| &self.charts[c].name)
    }
    /// The places a box claim covers: every chart, or the state space when there are none.
    pub fn places(&self) -> Vec<Option<usize>> {
        if self.charts.is_empty() {
            vec![None]
        } else {
            (0..self.charts.len()).map(Some).collect()
        }
    }
    /// A place's root box: a chart's box (None if an end is not exactly binary64) or the whole
    /// state space.
    pub fn place_root(&self, p: Option<usize>) -> Option<Vec<[f64; 2]>> {
        let whole = || Some(vec![[f64::NEG_INFINITY, f64::INFINITY]; self.state.len()]);
        p.map_or_else(whole, |c| self.charts[c].bx.iter().map(|s| Some([s[0].exact()?, s[1].exact()?])).collect())
    }
    /// A place's coordinates.
    pub fn coords(&self, p: Option<usize>) -> Vec<&String> {
        p.map_or_else(|| self.state.iter().map(|v| &v.name).collect(), |c| self.charts[c].coords.iter().collect())
    }

    /// The model in the notation of model files, for reports.
    pub fn describe(&self) -> String {
        let cs = |v: &[Con]| if v.is_empty() { "true".into() } else { join(v) };
        let eqs = |v: &Named| join(v.iter().map(|(n, e)| format!("{n} = {e}")));
        let names = |v: &[Var]| join(v.iter().map(|v| &v.name));
        let (l, h) = (|p: &Param| ["[", "("][p.open[0] as usize], |p: &Param| ["]", ")"][p.open[1] as usize]);
        let ps =
            join(self.params.iter().map(|p| format!("{} in {}{}, {}{}", p.name, l(p), p.range[0], p.range[1], h(p))));
        let mut s = format!("model {}: {} ({}; {})\n", self.name, self.title, self.source, self.units);
        s += &format!("state ({}), inputs ({}), parameters {ps}\n", names(&self.state), names(&self.inputs));
        s += &format!("definitions: {}\ndomain: {}\n", eqs(&self.defs), cs(&self.domain));
        for b in &self.branches {
            let steps = join(b.steps.iter().map(|(t, v)| format!("{} = {}", t.join(", "), join(v))));
            let (g, r, lets) = (cs(&b.guard), cs(&b.requires), eqs(&b.lets));
            let lets = if b.lets.is_empty() { String::new() } else { format!("let {lets}; ") };
            s += &format!("branch {} where {g}: {lets}{steps}; requires {r}\n", b.name);
        }
        for c in &self.charts {
            let co = join(c.coords.iter().zip(&c.bx).map(|(n, b)| format!("{n} in [{}, {}]", b[0], b[1])));
            let (st, inv, roots, lets) = (join(&c.state), join(&c.inverse), eqs(&c.roots), eqs(&c.lets));
            s += &format!(
                "chart {} of {}: {co}; state ({st}); inverse ({inv}); roots {roots}; let {lets}\n",
                c.name, c.branch_name
            );
        }
        let forms =
            self.branches.iter().map(|b| (&b.name, &b.forms)).chain(self.charts.iter().map(|c| (&c.name, &c.forms)));
        forms.for_each(|(n, f)| {
            f.iter().for_each(|f| s += &format!("form at {n}: {} = {}\n", quant(f.q, &f.name), f.e))
        });
        self.sets.iter().for_each(|t| s += &format!("set {} = {{{}}} ({})\n", t.name, join(&t.cons), t.doc));
        let eq =
            self.eq.iter().map(|e| format!("equilibrium: state ({}), input ({})\n", join(&e.state), join(&e.input)));
        s + &eq.collect::<String>()
    }
}

impl fmt::Display for Bd {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Bd::Q(q) => write!(f, "{q}"),
            Bd::Inf(neg) => write!(f, "{}inf", if *neg { "-" } else { "" }),
        }
    }
}

/// A quantity as the spec prints it: `X`, `X'` or `X' - X`.
pub fn quant(q: Qk, n: &str) -> String {
    [n.to_string(), format!("{n}'"), format!("{n}' - {n}")][q as usize].clone()
}

impl Ex {
    /// Binding strength (the spec's Infix paragraph).
    fn prec(&self) -> u8 {
        match self {
            Ex::Bin(BOp::Add | BOp::Sub, ..) => 1,
            Ex::Bin(BOp::Mul | BOp::Div, ..) => 2,
            Ex::Neg(_) => 3,
            Ex::Num(r) if *r < 0 => 3,
            Ex::Num(r) if *r.denom() != 1 => 2,
            Ex::Pow(..) => 4,
            _ => 5,
        }
    }
    /// `a op b` as an expression.
    pub fn bin(o: BOp, a: &Ex, b: &Ex) -> Ex {
        Ex::Bin(o, Box::new(a.clone()), Box::new(b.clone()))
    }
}

impl fmt::Display for Ex {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let sub = |f: &mut fmt::Formatter, e: &Ex, min: u8| match e.prec() < min {
            true => write!(f, "({e})"),
            false => write!(f, "{e}"),
        };
        match self {
            Ex::Num(r) => write!(f, "{r}"),
            Ex::Pi => write!(f, "pi"),
            Ex::Var(n) => write!(f, "{n}"),
            Ex::Neg(a) => write!(f, "-").and_then(|_| sub(f, a, 4)),
            Ex::Bin(o @ (BOp::Min | BOp::Max), a, b) => write!(f, "{}({a}, {b})", BOPS[*o as usize]),
            Ex::Bin(o, a, b) => {
                sub(f, a, self.prec())?;
                write!(f, " {} ", BOPS[*o as usize])?;
                sub(f, b, self.prec() + 1)
            }
            Ex::Pow(a, n) => sub(f, a, 5).and_then(|_| if *n < 0 { write!(f, "^({n})") } else { write!(f, "^{n}") }),
            Ex::F(g, a) => write!(f, "{}({a})", FNS[*g as usize]),
            Ex::Root(g, t, lo, hi) => write!(f, "root({g}, {t}, {lo}, {hi})"),
        }
    }
}

impl fmt::Display for Con {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} {} {}", self.a, if self.strict { "<" } else { "<=" }, self.b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(s: &str) -> String {
        let s = s.replace('A', r#"["var", "a"]"#).replace('B', r#"["var", "b"]"#).replace('C', r#"["var", "c"]"#);
        Ex::try_from(serde_json::from_str::<J>(&s).unwrap()).unwrap().to_string()
    }

    #[test]
    fn infix_of_tricky_trees() {
        assert_eq!(e(r#"["-", A, ["-", B, C]]"#), "a - (b - c)");
        assert_eq!(e(r#"["-", ["-", A, B], C]"#), "a - b - c");
        assert_eq!(e(r#"["/", A, ["*", B, C]]"#), "a / (b * c)");
        assert_eq!(e(r#"["*", ["+", A, B], C]"#), "(a + b) * c");
        assert_eq!(e(r#"["neg", ["neg", A]]"#), "-(-a)");
        assert_eq!(e(r#"["neg", ["^", A, 2]]"#), "-a^2");
        assert_eq!(e(r#"["^", ["neg", A], 2]"#), "(-a)^2");
        assert_eq!(e(r#"["^", ["^", A, 2], -3]"#), "(a^2)^(-3)");
        assert_eq!(e(r#"["*", ["num", "1/2"], A]"#), "1/2 * a");
        assert_eq!(e(r#"["*", A, ["num", "1/2"]]"#), "a * (1/2)");
        assert_eq!(e(r#"["-", A, ["num", "-3"]]"#), "a - -3");
        assert_eq!(e(r#"["^", ["num", "-3"], 2]"#), "(-3)^2");
        assert_eq!(e(r#"["^", ["num", "3"], 2]"#), "3^2");
        assert_eq!(e(r#"["*", ["neg", A], B]"#), "-a * b");
        assert_eq!(e(r#"["neg", ["*", A, B]]"#), "-(a * b)");
        assert_eq!(e(r#"["max", ["+", A, B], ["sqrt", ["pi"]]]"#), "max(a + b, sqrt(pi))");
        assert_eq!(e(r#"["root", ["-", A, ["var", "t"]], "t", ["num", "0"], ["num", "2"]]"#), "root(a - t, t, 0, 2)");
        assert_eq!(e(r#"["*", ["sin", ["+", A, B]], ["^", ["exp", A], 3]]"#), "sin(a + b) * exp(a)^3");
        let con: Result<Con, _> = serde_json::from_str(r#"["<", ["pi"], ["num", "1"]]"#);
        assert_eq!(con.unwrap().to_string(), "pi < 1");
        assert!(serde_json::from_str::<Con>(r#"[">", ["pi"], ["num", "1"]]"#).is_err());
        for bad in [r#"["sin", 1, 2]"#, r#"["num", "1.5"]"#, r#"["^", A, 1.5]"#, r#"["var"]"#, "[]", r#"["f", A]"#] {
            let j = serde_json::from_str::<J>(&bad.replace('A', r#"["var", "a"]"#)).unwrap();
            assert!(Ex::try_from(j).is_err(), "{bad}");
        }
    }
}
