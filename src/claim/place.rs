//! A place compiled for one claim, and the interval tests every box rule is built from.
//!
//! Every test holds for every point of its operands: `holds(c)` means sup a ≤ inf b (sup a <
//! inf b for a strict constraint), so the constraint holds at every point of the box;
//! `fails(c)` means inf a > sup b (inf a ≥ sup b), so it holds at none. An empty operand (an
//! undefined value) satisfies neither.

use crate::cover::Boxd;
use crate::eval::context::{
    compile, BranchSlots, Context, Extras, Loop, Mode, Place, SlotConstraint,
};
use crate::eval::dual::Dual;
use crate::eval::program::Evaluable;
use crate::eval::scalar::{Scalar, I};
use crate::model::Model;

/// The constraint holds at every point.
pub fn holds(vals: &[I], c: &SlotConstraint) -> bool {
    let (a, b) = (vals[c.lhs as usize], vals[c.rhs as usize]);
    !a.is_empty()
        && !b.is_empty()
        && if c.strict {
            a.sup() < b.inf()
        } else {
            a.sup() <= b.inf()
        }
}

/// The constraint's closure holds at every point (a < b read as a ≤ b).
pub fn holds_closed(vals: &[I], c: &SlotConstraint) -> bool {
    let (a, b) = (vals[c.lhs as usize], vals[c.rhs as usize]);
    !a.is_empty() && !b.is_empty() && a.sup() <= b.inf()
}

/// The constraint holds at no point.
pub fn fails(vals: &[I], c: &SlotConstraint) -> bool {
    let (a, b) = (vals[c.lhs as usize], vals[c.rhs as usize]);
    !a.is_empty()
        && !b.is_empty()
        && if c.strict {
            a.inf() >= b.sup()
        } else {
            a.inf() > b.sup()
        }
}

/// A place compiled with a claim's extras.
pub struct PlaceEval {
    /// The compiled context.
    pub ctx: Context,
    /// The place's name (a chart's, or `state`).
    pub name: String,
    /// The number of parameters.
    pub params: usize,
}

/// The place's name in certificates.
pub fn place_name(model: &Model, place: Place) -> String {
    match place {
        Place::State => "state".into(),
        Place::Chart(k) => model.charts[k].name.clone(),
    }
}

impl PlaceEval {
    /// Compiles `place` for a claim.
    pub fn new(
        model: &Model,
        place: Place,
        control: Loop,
        extras: &Extras,
    ) -> Result<Self, String> {
        let ctx = compile(model, place, Mode::Proof, control, extras).map_err(|e| e.0)?;
        Ok(PlaceEval {
            ctx,
            name: place_name(model, place),
            params: model.parameters.len(),
        })
    }

    /// The inputs for a box, a parameter tile and (closed loop) a gain.
    pub fn inputs<S: Scalar>(
        &self,
        coords: Vec<S>,
        params: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Vec<S> {
        let mut v = coords;
        v.extend(params.sides().into_iter().map(|x| lift::<S>(x)));
        if let Some(k) = gain {
            for row in k {
                for &g in row {
                    v.push(lift::<S>(I::try_from((g, g)).unwrap_or(I::EMPTY)));
                }
            }
        }
        v
    }

    /// Every slot over a box, with the claim's assumptions narrowed or not.
    pub fn eval(
        &self,
        bx: &Boxd,
        params: &Boxd,
        gain: Option<&[Vec<f64>]>,
        narrow: bool,
    ) -> Vec<I> {
        let inputs = self.inputs(bx.sides(), params, gain);
        self.ctx
            .program
            .eval(&inputs, if narrow { &self.ctx.narrow } else { &[] })
    }

    /// Every slot over a box as dual numbers seeded on the coordinates (and, with `extra`, on
    /// as many further inputs after the parameters: a model's control inputs).
    pub fn eval_dual(
        &self,
        coords: &[I],
        params: &Boxd,
        gain: Option<&[Vec<f64>]>,
        extra: &[I],
    ) -> Vec<Dual<I>> {
        let n = coords.len() + extra.len();
        let mut inputs: Vec<Dual<I>> = coords
            .iter()
            .enumerate()
            .map(|(i, x)| Dual::variable(*x, i, n))
            .collect();
        inputs.extend(params.sides().into_iter().map(|x| Dual::constant(x, 0)));
        for (k, x) in extra.iter().enumerate() {
            inputs.push(Dual::variable(*x, coords.len() + k, n));
        }
        if let Some(k) = gain {
            for row in k {
                for &g in row {
                    inputs.push(Dual::constant(I::try_from((g, g)).unwrap_or(I::EMPTY), 0));
                }
            }
        }
        self.ctx.program.eval(&inputs, &[])
    }

    /// Every slot over a box as dual numbers seeded on the coordinates, with the claim's
    /// assumptions narrowed (the derivatives then enclose those at the box's points in the set).
    pub fn eval_dual_narrowed(
        &self,
        coords: &[I],
        params: &Boxd,
        gain: Option<&[Vec<f64>]>,
    ) -> Vec<Dual<I>> {
        let n = coords.len();
        let mut inputs: Vec<Dual<I>> = coords
            .iter()
            .enumerate()
            .map(|(i, x)| Dual::variable(*x, i, n))
            .collect();
        inputs.extend(params.sides().into_iter().map(|x| Dual::constant(x, 0)));
        if let Some(k) = gain {
            for row in k {
                for &g in row {
                    inputs.push(Dual::constant(I::try_from((g, g)).unwrap_or(I::EMPTY), 0));
                }
            }
        }
        self.ctx.program.eval(&inputs, &self.ctx.narrow)
    }

    /// Evaluates at one point (coordinates and parameters as point intervals), without
    /// narrowing: a witness must be shown to be in the claim's set directly.
    pub fn eval_point(&self, x: &[f64], p: &[f64], gain: Option<&[Vec<f64>]>) -> Vec<I> {
        let b = Boxd::new(&x.iter().map(|&v| (v, v)).collect::<Vec<_>>());
        let pb = Boxd::new(&p.iter().map(|&v| (v, v)).collect::<Vec<_>>());
        self.eval(&b, &pb, gain, false)
    }

    /// Whether the claim's set and the domain certainly hold at values evaluated without
    /// narrowing (a witness point or an orbit point must be shown to be in the set directly).
    pub fn in_set(&self, vals: &[I]) -> bool {
        self.ctx
            .assume
            .iter()
            .chain(&self.ctx.domain)
            .all(|c| holds(vals, c))
    }

    /// Whether the box holds no point of the claim's set: an assumed constraint's side is empty
    /// after narrowing, or the constraint (or a domain constraint) fails everywhere.
    pub fn outside(&self, vals: &[I]) -> bool {
        self.ctx.assume.iter().chain(&self.ctx.domain).any(|c| {
            vals[c.lhs as usize].is_empty() || vals[c.rhs as usize].is_empty() || fails(vals, c)
        }) || self
            .ctx
            .narrow
            .iter()
            .any(|n| vals[n.target as usize].is_empty())
    }

    /// The branches possible on the box: in a chart its own branch when its closed guard holds
    /// everywhere (none otherwise: the box is not provable), in the state space every branch
    /// whose guard does not fail everywhere.
    pub fn possible<'a>(&'a self, vals: &[I]) -> Option<Vec<&'a BranchSlots>> {
        match self.ctx.place {
            Place::Chart(_) => {
                let b = &self.ctx.branches[0];
                b.guard
                    .iter()
                    .all(|g| holds_closed(vals, g))
                    .then(|| vec![b])
            }
            Place::State => {
                let out: Vec<&BranchSlots> = self
                    .ctx
                    .branches
                    .iter()
                    .filter(|b| !b.guard.iter().any(|g| fails(vals, g)))
                    .collect();
                (!out.is_empty()).then_some(out)
            }
        }
    }

    /// A branch's validity conditions hold everywhere.
    pub fn valid(&self, vals: &[I], b: &BranchSlots) -> bool {
        b.requires.iter().all(|c| holds(vals, c))
    }

    /// The index of a coordinate of the place.
    pub fn coordinate(&self, name: &str) -> Option<usize> {
        self.ctx.program.inputs[..self.ctx.dims]
            .iter()
            .position(|n| n == name)
    }

    /// A named slot's value.
    pub fn get(&self, vals: &[I], name: &str) -> I {
        self.ctx
            .program
            .slot(name)
            .map_or(I::EMPTY, |s| vals[s as usize])
    }

    /// The state at the point, one enclosure per state variable.
    pub fn state(&self, vals: &[I]) -> Vec<I> {
        self.ctx.state.iter().map(|s| vals[*s as usize]).collect()
    }
}

fn lift<S: Scalar>(x: I) -> S {
    // Inputs are intervals; a point type takes the midpoint, a dual a constant.
    S::from_interval(x)
}

/// Evaluates a function program (`compile_function`) over intervals.
pub fn eval_function<S: Evaluable>(p: &crate::eval::program::Program, inputs: &[S]) -> Vec<S> {
    p.eval(inputs, &[])
}
