//! Claims about the relaxation-oscillator juggler: each states an inequality that must hold for
//! every state of a domain and every α of a tile, and proves it by subdivision.
//!
//! | name | statement | proof page |
//! |---|---|---|
//! | `energy-loss` | ΔE(b̄) ≤ ΔE_sup(α) < 0 on β1 ∖ R | `proofs/energy-loss.md` |
//! | `invariance` | f̄(R) ⊆ R | `proofs/invariance.md` |
//! | `contraction` | 𝒦 ⊆ β1 ∩ R, f̄(𝒦) ⊆ 𝒦, ‖Df̄‖_c ≤ λ < 1 on 𝒦 | `proofs/contraction.md` |
//! | `attraction` | every orbit from R enters 𝒦 within N returns | `proofs/attraction.md` |
//!
//! A claim proves one α tile at a time (`prove_tile`); the prover in `crate::prover` tiles the
//! requested α range adaptively.

pub mod attraction;
pub mod contraction;
pub mod energy_loss;
pub mod invariance;
pub mod periodic_orbit;

use crate::alpha::AlphaTile;
use crate::boxes::Box2;
use crate::interval::I;
use crate::oscillator::charts::Chart;
use crate::oscillator::model;
use crate::subdivision::{self, BoxTest, Decision, Tree, Violation};
use serde::Serialize;

/// The stable name of a claim, used alike in the CLI, JSON, certificates and `proofs/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClaimName {
    /// ΔE ≤ ΔE_sup on β1 ∖ R.
    EnergyLoss,
    /// f̄(R) ⊆ R.
    Invariance,
    /// f̄(𝒦) ⊆ 𝒦 with contraction factor λ < 1.
    Contraction,
    /// Every orbit from R enters 𝒦.
    Attraction,
}

impl ClaimName {
    /// Every claim, in report order.
    pub const ALL: [ClaimName; 4] = [
        ClaimName::EnergyLoss,
        ClaimName::Invariance,
        ClaimName::Contraction,
        ClaimName::Attraction,
    ];

    /// The stable name.
    pub fn as_str(self) -> &'static str {
        match self {
            ClaimName::EnergyLoss => "energy-loss",
            ClaimName::Invariance => "invariance",
            ClaimName::Contraction => "contraction",
            ClaimName::Attraction => "attraction",
        }
    }

    /// Parses a stable name.
    pub fn parse(s: &str) -> Option<ClaimName> {
        ClaimName::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

/// Limits on the subdivision of one tile.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Maximum number of splits from a root box to a leaf (at most 64).
    pub max_depth: u32,
    /// Maximum number of leaves of one tree.
    pub max_leaves: u64,
    /// Whether the prover could still split the tile in α if this proof fails (claims may then
    /// give up earlier when phase-space refinement stops paying off).
    pub alpha_splittable: bool,
}

impl Limits {
    /// The subdivision budget of one tree.
    pub fn budget(&self) -> subdivision::Budget {
        subdivision::Budget {
            max_depth: self.max_depth,
            max_leaves: self.max_leaves,
            stop_at_first_failure: self.alpha_splittable,
        }
    }
}

/// One proved (or failed) cover of a chart region.
#[derive(Clone, Debug)]
pub struct CoverProof {
    /// The chart the root box lives in.
    pub chart: Chart,
    /// The root box, in chart coordinates.
    pub root: Box2,
    /// The subdivision tree of the root.
    pub tree: Tree,
    /// Per-leaf annotations written beside the tree (attraction: the ranks of the `a` leaves).
    pub ranks: Option<String>,
}

/// The outcome of proving a claim on one α tile.
#[derive(Clone, Debug, Default)]
pub struct TileProof {
    /// Box covers of the claim's domain.
    pub covers: Vec<CoverProof>,
    /// Claim-specific parameters of the tile (e.g. 𝒦's radius), written into the certificate.
    pub parameters: Option<serde_json::Value>,
    /// Inequalities of the tile itself (not of a box) that failed.
    pub tile_failures: Vec<Violation>,
    /// Whether the tile carries a certified refutation (e.g. a periodic orbit).
    pub refuted: bool,
}

impl TileProof {
    /// Whether every box and every tile-level inequality was proved.
    pub fn certified(&self) -> bool {
        self.tile_failures.is_empty() && self.covers.iter().all(|c| c.tree.certified())
    }

    /// Whether some leaf carries a certified counterexample.
    pub fn refuted(&self) -> bool {
        self.refuted
            || self
                .covers
                .iter()
                .any(|c| c.tree.failures.iter().any(|f| f.witness.is_some()))
    }

    /// Number of box tests run for this tile.
    pub fn examined(&self) -> u64 {
        self.covers.iter().map(|c| c.tree.examined).sum()
    }

    /// Total number of leaves.
    pub fn boxes(&self) -> u64 {
        self.covers.iter().map(|c| c.tree.leaves).sum()
    }

    /// Greatest leaf depth.
    pub fn max_depth(&self) -> u32 {
        self.covers
            .iter()
            .map(|c| c.tree.max_depth)
            .max()
            .unwrap_or(0)
    }
}

/// A claim that can be proved tile by tile.
pub trait Claim: Sync {
    /// Its stable name.
    fn name(&self) -> ClaimName;
    /// Its statement in words and symbols, for the certificate and the report.
    fn statement(&self) -> String;
    /// Claim-wide settings written into the certificate (e.g. the energy-loss bound).
    fn settings(&self) -> serde_json::Value;
    /// Proves the claim for every α of `tile`.
    fn prove_tile(&self, tile: AlphaTile, limits: Limits) -> TileProof;
}

/// Interval constants of an α tile shared by the claims' box tests.
#[derive(Clone, Copy, Debug)]
pub struct TileConstants {
    /// The tile as an interval.
    pub alpha: I,
    /// E_c(α) = (1 + α)/(1 − α)².
    pub energy_cap: I,
    /// ΔE_sup(α).
    pub energy_loss_sup: I,
    /// The corner velocity −√(2 E_c(α)).
    pub corner_velocity: I,
}

impl TileConstants {
    /// The constants of `tile`.
    pub fn new(tile: AlphaTile) -> Self {
        let alpha = tile.interval();
        TileConstants {
            alpha,
            energy_cap: model::energy_cap(alpha),
            energy_loss_sup: model::energy_loss_sup(alpha),
            corner_velocity: model::corner_velocity(alpha),
        }
    }
}

/// Builds one cover per (chart, root) with the test the factory makes for each chart and tile.
///
/// When the tile can still be split in α, the covers are built with `AlphaAware` tests and stop
/// at their first failure: the tile is then split, so refining it further would be wasted.
pub fn prove_covers<T: BoxTest>(
    roots: &[(Chart, Box2)],
    tile: AlphaTile,
    limits: Limits,
    make_test: impl Fn(Chart, AlphaTile) -> T,
) -> Vec<CoverProof> {
    let mid = tile.mid();
    roots
        .iter()
        .map(|&(chart, root)| {
            let test = AlphaAware {
                tile: make_test(chart, tile),
                point: limits
                    .alpha_splittable
                    .then(|| make_test(chart, AlphaTile { lo: mid, hi: mid })),
            };
            CoverProof {
                chart,
                root,
                tree: subdivision::build(&test, root, limits.budget()),
                ranks: None,
            }
        })
        .collect()
}

/// Above this depth plain subdivision is tried before `AlphaAware` blames the α width.
pub const ALPHA_AWARE_DEPTH: u32 = 16;

/// A box test that gives up on a box as soon as the box would be decided at the tile's
/// midpoint α but is not decided over the whole tile: such a box needs a narrower tile, not a
/// finer subdivision (below depth `ALPHA_AWARE_DEPTH` only). (A heuristic for the prover's
/// effort only: it never proves anything.)
pub struct AlphaAware<T> {
    /// The test over the whole tile.
    pub tile: T,
    /// The same test at the tile's midpoint, if the tile may still be split.
    pub point: Option<T>,
}

impl<T: BoxTest> BoxTest for AlphaAware<T> {
    fn decide(&self, b: &Box2, depth: u32) -> Decision {
        let d = self.tile.decide(b, depth);
        let undecided = match &d {
            Decision::Split(_) => true,
            Decision::Fail { witness, .. } => witness.is_none(),
            Decision::Leaf(_) => false,
        };
        match &self.point {
            Some(p)
                if undecided
                    && depth >= ALPHA_AWARE_DEPTH
                    && matches!(p.decide(b, depth), Decision::Leaf(_)) =>
            {
                Decision::Fail {
                    violation: Violation {
                        inequality: "decided at the tile's midpoint α but not on the whole tile \
                                     (the α tile is too wide)"
                            .into(),
                        lhs: [b.lo[0], b.hi[0]],
                        rhs: [b.lo[1], b.hi[1]],
                    },
                    witness: None,
                }
            }
            _ => d,
        }
    }
}

/// The split a claim asks for when a box is undecided: an unbounded side first, otherwise the
/// side that is widest relative to `scale`; at the depth limit, a failure with `violation`.
pub fn split_or_fail(
    b: &Box2,
    depth: u32,
    limits: Limits,
    scale: [f64; 2],
    violation: impl FnOnce() -> Violation,
    witness: impl FnOnce() -> Option<subdivision::Witness>,
) -> Decision {
    let witness = witness();
    if witness.is_some() || depth >= limits.max_depth {
        return Decision::Fail {
            violation: violation(),
            witness,
        };
    }
    let dim = if b.unbounded(1) && !b.unbounded(0) {
        1
    } else if b.unbounded(0) {
        0
    } else {
        let w0 = (b.hi[0] - b.lo[0]) / scale[0];
        let w1 = (b.hi[1] - b.lo[1]) / scale[1];
        usize::from(w1 > w0)
    };
    Decision::Split(dim)
}

/// An interval as a [lo, hi] pair for reports.
pub fn bounds(x: I) -> [f64; 2] {
    if x.is_empty() {
        [f64::NAN, f64::NAN]
    } else {
        [x.inf(), x.sup()]
    }
}
