//! Adaptive α tiling: a claim is proved on a tile; a tile that fails is split in two and each
//! half is proved again, down to a minimum width. The tiles returned always cover the requested
//! range exactly and in order.
//!
//! A failed tile is not split further when it and its parent both carry a certified
//! counterexample: the claim is then false inside the tile, not merely unproved at this width.
//! The recursion depends only on the claim's results, so the tiles are the same for any number
//! of threads.

use crate::alpha::AlphaTile;
use crate::claims::{Claim, Limits, TileProof};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Default maximum depth of a box tree (`--max-depth`).
pub const DEFAULT_MAX_DEPTH: u32 = 56;
/// Default maximum leaves of one box tree (`--max-boxes`).
pub const DEFAULT_MAX_BOXES: u64 = 1 << 20;
/// Default maximum number of α tiles per claim (`--max-tiles`).
pub const DEFAULT_MAX_TILES: usize = 65_536;
/// Default total box budget per claim (`--max-total-boxes`).
pub const DEFAULT_MAX_TOTAL_BOXES: u64 = 1 << 24;
/// Default minimum α tile width (`--min-alpha-width`), 2⁻²⁴.
pub const DEFAULT_MIN_ALPHA_WIDTH: f64 = 1.0 / 16_777_216.0;

/// How far the prover may go.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Limits for each tile's subdivision.
    pub limits: Limits,
    /// Tiles narrower than this are not split again.
    pub min_alpha_width: f64,
    /// At most this many tiles are proved per claim.
    pub max_tiles: usize,
    /// No more α splits once the tiles proved so far (kept or discarded) hold this many leaves.
    pub max_total_boxes: u64,
}

/// The tiles of one claim over a range.
#[derive(Clone, Debug)]
pub struct ClaimRun {
    /// The tiles in increasing α, with their proofs.
    pub tiles: Vec<(AlphaTile, TileProof)>,
    /// Wall time in seconds.
    pub seconds: f64,
    /// Box tests run, including those of tiles that were split again.
    pub examined: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            limits: Limits {
                max_depth: DEFAULT_MAX_DEPTH,
                max_leaves: DEFAULT_MAX_BOXES,
                alpha_splittable: true,
            },
            min_alpha_width: DEFAULT_MIN_ALPHA_WIDTH,
            max_tiles: DEFAULT_MAX_TILES,
            max_total_boxes: DEFAULT_MAX_TOTAL_BOXES,
        }
    }
}

impl ClaimRun {
    /// Whether every tile was certified.
    pub fn certified(&self) -> bool {
        self.tiles.iter().all(|(_, p)| p.certified())
    }

    /// Total leaves over all tiles.
    pub fn boxes(&self) -> u64 {
        self.tiles.iter().map(|(_, p)| p.boxes()).sum()
    }

    /// Greatest leaf depth over all tiles.
    pub fn max_depth(&self) -> u32 {
        self.tiles
            .iter()
            .map(|(_, p)| p.max_depth())
            .max()
            .unwrap_or(0)
    }

    /// The certified tiles.
    pub fn certified_tiles(&self) -> Vec<AlphaTile> {
        self.tiles
            .iter()
            .filter(|(_, p)| p.certified())
            .map(|(t, _)| *t)
            .collect()
    }
}

/// Proves `claim` on every α of `range`.
///
/// Tiles are processed level by level (each level in parallel, kept in order); a failed tile is
/// split unless it is at the minimum width, it and its parent are both refuted, or the tile
/// budget would be exceeded. The result is therefore independent of the number of threads.
pub fn run_claim(
    claim: &dyn Claim,
    range: AlphaTile,
    opts: Options,
    progress: &Progress,
) -> ClaimRun {
    use rayon::prelude::*;
    let start = Instant::now();
    let mut done: Vec<(AlphaTile, TileProof)> = Vec::new();
    let mut level: Vec<(AlphaTile, bool)> = vec![(range, false)];
    let mut proved_tiles = 0usize;
    let mut total_boxes = 0u64;
    let mut examined = 0u64;
    let mut generation = 0u32;
    while !level.is_empty() {
        let proofs: Vec<TileProof> = level
            .par_iter()
            .map(|(tile, _)| {
                let limits = tile_limits(opts, *tile, generation);
                claim.prove_tile(*tile, limits)
            })
            .collect();
        generation += 1;
        proved_tiles += level.len();
        total_boxes += proofs.iter().map(TileProof::boxes).sum::<u64>();
        examined += proofs.iter().map(TileProof::examined).sum::<u64>();
        let wants_split = |(tile, parent_refuted): &(AlphaTile, bool), p: &TileProof| {
            !p.certified()
                && tile.width() > opts.min_alpha_width
                && !(*parent_refuted && p.refuted())
                && tile.split().is_some()
        };
        let splits = level
            .iter()
            .zip(&proofs)
            .filter(|(t, p)| wants_split(t, p))
            .count();
        let within_budget =
            proved_tiles + 2 * splits <= opts.max_tiles && total_boxes <= opts.max_total_boxes;
        let mut next = Vec::new();
        for (entry, proof) in level.iter().zip(proofs) {
            let (tile, _) = *entry;
            match tile.split() {
                Some((lo, hi)) if within_budget && wants_split(entry, &proof) => {
                    let refuted = proof.refuted();
                    next.push((lo, refuted));
                    next.push((hi, refuted));
                }
                _ => {
                    progress.advance(tile.width());
                    done.push((tile, proof));
                }
            }
        }
        level = next;
    }
    done.sort_by(|a, b| a.0.lo.total_cmp(&b.0.lo).then(a.0.hi.total_cmp(&b.0.hi)));
    ClaimRun {
        tiles: done,
        seconds: start.elapsed().as_secs_f64(),
        examined,
    }
}

/// The subdivision limits of a tile: wide tiles that fail are usually too wide in α, not too
/// coarse in phase space, so the leaf budget starts at 2^12 and grows fourfold with each
/// generation of α splits, reaching the full budget at the minimum tile width.
fn tile_limits(opts: Options, tile: AlphaTile, generation: u32) -> Limits {
    let mut limits = opts.limits;
    limits.alpha_splittable = tile.width() > opts.min_alpha_width;
    if limits.alpha_splittable {
        let grown = 1u64 << (12 + 2 * generation).min(62);
        limits.max_leaves = limits.max_leaves.min(grown);
    }
    limits
}

/// A progress bar on stderr, shown only for runs longer than a second and only when stderr is a
/// terminal.
pub struct Progress {
    bar: ProgressBar,
    total: f64,
    done: Arc<AtomicBool>,
}

/// Resolution of the progress bar.
const PROGRESS_STEPS: u64 = 10_000;

impl Progress {
    /// A bar for `claims` claims over an α range of width `width`.
    pub fn new(width: f64, claims: usize, message: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(PROGRESS_STEPS), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(message.to_string());
        let done = Arc::new(AtomicBool::new(false));
        let (b, d) = (bar.clone(), done.clone());
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(1));
            if !d.load(Ordering::Relaxed) {
                b.set_draw_target(ProgressDrawTarget::stderr());
            }
        });
        let total = if width > 0.0 {
            width * claims as f64
        } else {
            claims as f64
        };
        Progress { bar, total, done }
    }

    /// A bar that is never drawn.
    pub fn hidden() -> Self {
        Progress {
            bar: ProgressBar::hidden(),
            total: 1.0,
            done: Arc::new(AtomicBool::new(true)),
        }
    }

    /// Records that a final tile of this width is done (a point tile counts as one claim).
    pub fn advance(&self, width: f64) {
        let share = if self.total > 0.0 && width > 0.0 {
            width / self.total
        } else {
            1.0 / self.total.max(1.0)
        };
        self.bar.inc((share * PROGRESS_STEPS as f64).round() as u64);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.done.store(true, Ordering::Relaxed);
        self.bar.finish_and_clear();
    }
}
