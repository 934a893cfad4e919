//! The whole analysis of one task point w* (and optionally a parameter box): the five claims of
//! the `puck` command, in order — fixed point (Prop. 3.1), Jacobians (Prop. 3.2), controllability
//! (Prop. 3.2), closed-loop spectrum (law (5)), containment (§4.1) — plus the simulated outer
//! estimate. Each result says whether it was proved; nothing is dropped.

use super::containment::{Plane, Setup};
use super::controllability::{self, Conditioning};
use super::jacobian::{self, EntryComparison, Linearization};
use super::krawczyk::{self, Krawczyk};
use super::lyapunov::{self, SpectralBound};
use super::poles::{self, PlaceError};
use super::radius::{self, Search};
use super::simulate::{Failure, Loop};
use super::task::{self, ParamBox, Task, UStar};
use crate::interval::{pt, I};
use crate::subdivision::Tree;
use nalgebra::{Matrix4, Matrix4x2};

/// What to compute.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The requested closed-loop poles (re, im).
    pub poles: [poles::Pole; 4],
    /// The juggling plane (normalized units).
    pub plane: Plane,
    /// Contraction factor λ of the containment claim.
    pub lambda: f64,
    /// Which u* to certify.
    pub u_star: UStar,
    /// Leaf budget per radius attempt.
    pub max_leaves: u64,
    /// Depth limit of the containment trees.
    pub max_depth: u32,
    /// Bisection steps of log r.
    pub bisection_steps: u32,
    /// A parameter box for the controllability claim (besides the point).
    pub param_box: Option<ParamBox>,
    /// Whether to run the simulated outer estimate.
    pub outer: bool,
}

/// The fixed-point claim's result.
#[derive(Clone, Debug)]
pub struct FixedPoint {
    /// Enclosure of f(w*, u*) − w* for the u* asked for (informative, and the refutation).
    pub residual: [I; 4],
    /// The u* used.
    pub u_star: [I; 2],
    /// Certified: the derived u* and a Krawczyk box of the closed loop.
    pub certified: bool,
    /// Components whose enclosure excludes 0 (the claim is refuted there).
    pub refuted: Vec<usize>,
    /// The Krawczyk box of the closed loop with the derived u* and the spectrum claim's K
    /// (`proofs/puck.md` §3), whichever u* is asked for; `None` if there is no gain or the test
    /// failed.
    pub krawczyk: Option<Krawczyk>,
}

/// The controllability claim's result.
#[derive(Clone, Debug)]
pub struct Controllability {
    /// det(B, A²B) at the point.
    pub minor: I,
    /// The paper's closed form at the point.
    pub paper_determinant: I,
    /// The entries (row, col, from 1) of the paper's printed (B, A²B) that provably differ.
    pub paper_matrix_wrong: Vec<(usize, usize, I, I)>,
    /// κ(C) enclosure.
    pub conditioning: Option<Conditioning>,
    /// The cover of the parameter box (scaled coordinates (α, x̃)), if one was asked for.
    pub over_box: Option<(ParamBox, Tree<2>)>,
}

impl Controllability {
    /// Whether every part was proved.
    pub fn certified(&self) -> bool {
        !self.minor.is_empty()
            && !self.minor.contains(0.0)
            && self.over_box.as_ref().is_none_or(|(_, t)| t.certified())
    }
}

/// The spectrum claim's result.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// K (2 × 4), binary64.
    pub k: [[f64; 4]; 2],
    /// κ₂ of the eigenvector matrix of the placement.
    pub eigenvector_condition: f64,
    /// The floating-point spectrum of A + BK (re, im).
    pub computed: Vec<(f64, f64)>,
    /// A + BK enclosure.
    pub a_cl: [[I; 4]; 4],
    /// The certified bound ρ(A + BK) < ρ̄ (with its P), if any.
    pub bound: Option<SpectralBound>,
    /// A certified eigenvalue outside the disk: (t, p(t)) with p(t) < 0.
    pub refuted: Option<(f64, I)>,
}

impl Spectrum {
    /// Whether the spectrum is proved inside the open unit disk.
    pub fn certified(&self) -> bool {
        self.bound.as_ref().is_some_and(|b| b.rho < 1.0)
    }
}

/// The containment claim's result.
#[derive(Clone, Debug)]
pub struct Containment {
    /// P of S_r (floating-point Stein solution; the certified set uses P = LLᵀ exactly).
    pub p: [[f64; 4]; 4],
    /// L.
    pub l: [[f64; 4]; 4],
    /// λ.
    pub lambda: f64,
    /// The shape parameter ρ_P: P solves (A_cl/ρ_P)ᵀ P (A_cl/ρ_P) − P = −Q.
    pub rho_p: f64,
    /// The weights of Q chosen (scaled coordinates).
    pub q_weights: [f64; 4],
    /// The quick search: each candidate's certified ż half-width (%), if any.
    pub q_search: Vec<([f64; 4], Option<f64>)>,
    /// The search.
    pub search: Search,
    /// The base setup (radius unset).
    pub setup: Setup,
}

impl Containment {
    /// The half-width of S_r along the ż axis, r/L₄₄, as a percentage of |ż*|, rounded down:
    /// the lower end of the enclosure of 100·r/(L₄₄·√(2h)) (the format page's shape, so a
    /// checker's tighter enclosure has a lower end at least as large).
    pub fn zdot_halfwidth_percent(&self, r: f64) -> f64 {
        // Along the ż axis, y = t e₄ and η = Lᵀ y = t L₄₄ e₄, so |t| ≤ r / L₄₄.
        let v = pt(r) / pt(self.l[3][3]) / self.setup.w_star[3].abs() * pt(100.0);
        if v.is_empty() {
            0.0
        } else {
            v.inf().max(0.0)
        }
    }
}

/// Everything about one task.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The task.
    pub task: Task,
    /// The settings.
    pub settings: Settings,
    /// Claim 1.
    pub fixed_point: FixedPoint,
    /// Claim 2: the AD linearization.
    pub linearization: Linearization,
    /// Claim 2: the paper's A, B entries that provably differ.
    pub jacobian_discrepancies: Vec<EntryComparison>,
    /// Claim 3.
    pub controllability: Controllability,
    /// Claim 4 (None if the placement failed).
    pub spectrum: Result<Spectrum, PlaceError>,
    /// Claim 5 (None if the spectrum claim failed).
    pub containment: Option<Containment>,
    /// The outer estimate along ż: (|t|, reason).
    pub outer: Option<(f64, Failure)>,
}

/// The Q of the containment Lyapunov equation: diag(weights) in the coordinates scaled by the
/// length 2h and the speed √(2h) (so the shape of S_r does not depend on the units).
pub fn q_matrix(h: f64, weights: [f64; 4]) -> Matrix4<f64> {
    let l = 2.0 * h;
    Matrix4::from_diagonal(&nalgebra::Vector4::new(
        weights[0] / (l * l),
        weights[1] / (l * l),
        weights[2] / l,
        weights[3] / l,
    ))
}

/// The weights (x, z, ẋ, ż) of Q tried for the Lyapunov set, in this order (`proofs/puck.md`
/// §9): penalizing ẋ shrinks S_r across the direction where the bar rotation couples the
/// coordinates most, which leaves room along ż.
pub const Q_WEIGHTS: [[f64; 4]; 6] = [
    [1.0, 1.0, 1.0, 1.0],
    [1.0, 1.0, 4.0, 1.0],
    [1.0, 1.0, 16.0, 1.0],
    [1.0, 1.0, 32.0, 1.0],
    [0.25, 1.0, 32.0, 1.0],
    [1.0, 1.0, 64.0, 1.0],
];

/// A 4 × 4 binary64 matrix, row major.
type Mat4 = [[f64; 4]; 4];

/// The Stein solution P for Q(weights) and its lower-triangular Cholesky factor L.
fn lyapunov_factor(
    acl: &Matrix4<f64>,
    rho_p: f64,
    h: f64,
    weights: [f64; 4],
) -> Option<(Mat4, Mat4)> {
    let pm = lyapunov::solve_stein(&(acl / rho_p), &q_matrix(h, weights))?;
    let lm = pm.cholesky()?.l();
    let p = std::array::from_fn(|i| std::array::from_fn(|j| pm[(i, j)]));
    let l = std::array::from_fn(|i| std::array::from_fn(|j| if j <= i { lm[(i, j)] } else { 0.0 }));
    Some((p, l))
}

/// Runs the analysis.
pub fn analyse(t: Task, s: &Settings, progress: &crate::prover::Progress) -> Analysis {
    let pbox = ParamBox::point(t);
    let [alpha, x, h] = pbox.sides();
    let asked = jacobian::linearize(&pbox, s.u_star);
    // The linearization for claims 2-5 is always at the derived u* (the only one that fixes w*).
    let lin = jacobian::linearize(&pbox, UStar::Derived);
    let jacobian_discrepancies = jacobian::discrepancies(&lin, &jacobian::paper_matrices(&pbox));
    let c = controllability::controllability_matrix(&lin.a, &lin.b);
    let paper = controllability::paper_b_a2b(alpha, x, h);
    let mut paper_matrix_wrong = Vec::new();
    for i in 0..4 {
        for (j, &col) in controllability::MINOR_COLUMNS.iter().enumerate() {
            if jacobian::proved_apart(c[i][col], paper[i][j]) {
                paper_matrix_wrong.push((i + 1, j + 1, c[i][col], paper[i][j]));
            }
        }
    }
    let controllability = Controllability {
        minor: controllability::minor(&c),
        paper_determinant: controllability::paper_determinant(alpha, x, h),
        paper_matrix_wrong,
        conditioning: controllability::conditioning(&c),
        over_box: s
            .param_box
            .map(|p| (p, controllability::prove_over_box(&p, 60, 1 << 20))),
    };
    let a = Matrix4::from_fn(|i, j| lin.a[i][j].mid());
    let b = Matrix4x2::from_fn(|i, j| lin.b[i][j].mid());
    let spectrum = poles::place(&a, &b, &s.poles).map(|pl| {
        let k: [[f64; 4]; 2] = std::array::from_fn(|i| std::array::from_fn(|j| pl.k[(i, j)]));
        let ki = super::imatrix::from_f64(&k);
        let bk = super::imatrix::mul(&lin.b, &ki);
        let a_cl: [[I; 4]; 4] =
            std::array::from_fn(|i| std::array::from_fn(|j| lin.a[i][j] + bk[i][j]));
        Spectrum {
            k,
            eigenvector_condition: pl.eigenvector_condition,
            computed: poles::spectrum(&(a + b * pl.k)),
            a_cl,
            bound: lyapunov::certify_radius(&a_cl),
            refuted: lyapunov::refute(&a_cl),
        }
    });
    let w_star = task::w_star(x, h);
    let u_star = task::u_star(alpha, h, UStar::Derived);
    let zdot = -(2.0 * t.h).sqrt();
    let fixed_point = {
        let scale = t.x.abs().max(zdot.abs()).max(1.0);
        let refuted: Vec<usize> = (0..4)
            .filter(|&i| !asked.residual[i].is_empty() && !asked.residual[i].contains(0.0))
            .collect();
        let krawczyk = spectrum
            .as_ref()
            .ok()
            .and_then(|sp| krawczyk::prove(alpha, &w_star, &u_star, &sp.k, scale));
        FixedPoint {
            residual: asked.residual,
            u_star: task::u_star(alpha, h, s.u_star),
            certified: s.u_star == UStar::Derived && krawczyk.is_some(),
            refuted,
            krawczyk,
        }
    };
    let containment = spectrum
        .as_ref()
        .ok()
        .filter(|sp| sp.certified())
        .and_then(|sp| {
            let rho_est = sp.bound.as_ref().map_or(0.5, |b| b.rho);
            let rho_p = (0.5 * (rho_est + 1.0)).min(s.lambda);
            let acl = Matrix4::from_fn(|i, j| sp.a_cl[i][j].mid());
            let setup_for = |l: [[f64; 4]; 4]| Setup {
                alpha,
                w_star,
                u_star,
                k: sp.k,
                l,
                lambda: s.lambda,
                r: 0.0,
                plane: s.plane,
                max_depth: s.max_depth,
            };
            // A quick search (an eighth of the budget, 3 bisections) for each Q of
            // `Q_WEIGHTS`; the full search runs with the weights that certified the widest
            // ż half-width (the first on ties).
            let mut q_search = Vec::new();
            let mut best: Option<([f64; 4], f64)> = None;
            for w in Q_WEIGHTS {
                let Some((_, l)) = lyapunov_factor(&acl, rho_p, t.h, w) else {
                    q_search.push((w, None));
                    continue;
                };
                let quick = radius::search(
                    &setup_for(l),
                    0.01 * zdot.abs() * l[3][3],
                    s.bisection_steps.min(3),
                    (s.max_leaves / 8).max(1024),
                    &|| {},
                );
                let pct = quick
                    .certified
                    .as_ref()
                    .map(|p| p.r / l[3][3] / zdot.abs() * 100.0);
                q_search.push((w, pct));
                if let Some(v) = pct {
                    if best.is_none_or(|(_, b)| v > b) {
                        best = Some((w, v));
                    }
                }
                progress.advance(0.0);
            }
            let weights = best.map_or(Q_WEIGHTS[0], |(w, _)| w);
            let (p, l) = lyapunov_factor(&acl, rho_p, t.h, weights)?;
            let setup = setup_for(l);
            let r0 = 0.01 * zdot.abs() * l[3][3];
            let search = radius::search(&setup, r0, s.bisection_steps, s.max_leaves, &|| {
                progress.advance(0.0)
            });
            Some(Containment {
                p,
                l,
                lambda: s.lambda,
                rho_p,
                q_weights: weights,
                q_search,
                search,
                setup,
            })
        });
    let outer = match (&spectrum, s.outer) {
        (Ok(sp), true) => {
            let l = Loop {
                alpha: t.alpha,
                w_star: w_star.map(|x| x.mid()),
                u_star: u_star.map(|x| x.mid()),
                k: sp.k,
                plane: s.plane,
            };
            let o = l.outer_estimate(1e-4 * zdot.abs(), 1.0);
            progress.advance(0.0);
            o
        }
        _ => None,
    };
    Analysis {
        task: t,
        settings: s.clone(),
        fixed_point,
        linearization: lin,
        jacobian_discrepancies,
        controllability,
        spectrum,
        containment,
        outer,
    }
}
