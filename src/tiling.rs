//! Adaptive tiling of a parameter box: a claim is proved on a tile for every parameter value
//! in it (parameters are interval inputs, never samples); a tile that is neither certified nor
//! refuted for all its parameters is split along its widest parameter and its halves are tried.
//!
//! The tiles are the leaves of a subdivision tree of the parameter box (`cover`: same split
//! rule and code; leaf letters `c`, `r`, `u`, and `s` for a tile proved by another shard), so
//! they exactly cover it. The first [`TOP_LEVELS`] levels are always split (where a parameter
//! is wide enough): their leaves are the *top tiles*, each tiled on its own with its share of
//! the budgets, so that a run split into shards (`--shard I/N`: the top tiles j with
//! j ≡ I − 1 mod N) tiles each top tile exactly as the whole run does, and the parts merge into
//! the whole run's certificate byte for byte. Levels are proved in parallel and kept in order:
//! the tiling is the same for any number of threads.

use crate::claim::{Run, Status, TileOutcome, TileProver};
use crate::cover::Boxd;

/// Forced levels above the top tiles (at most 2^TOP_LEVELS top tiles).
pub const TOP_LEVELS: u32 = 4;

/// One tile and what proving it produced (`None`: another shard's).
#[derive(Clone, Debug)]
pub struct Tile {
    /// The parameter box.
    pub bx: Boxd,
    /// Its top tile (the unit of `--shard`).
    pub top: usize,
    /// The outcome.
    pub outcome: TileOutcome,
}

/// A tiled claim.
#[derive(Clone, Debug)]
pub struct Tiling {
    /// The parameter box.
    pub root: Boxd,
    /// The tree code.
    pub code: String,
    /// The tiles proved here, in code order (the `s` leaves have none).
    pub tiles: Vec<Tile>,
}

/// Limits of the tiling.
#[derive(Clone, Copy, Debug)]
pub struct TileBudget {
    /// Most tiles.
    pub max_tiles: usize,
    /// Most cover leaves over all tiles.
    pub max_total_boxes: u64,
    /// No tile narrower than this along any parameter is split.
    pub min_width: f64,
}

impl TileBudget {
    /// The defaults of the command line (`--max-tiles`, `--max-total-boxes`,
    /// `--min-tile-width`).
    pub const DEFAULT: TileBudget = TileBudget {
        max_tiles: 65_536,
        max_total_boxes: 1 << 25,
        min_width: 1e-12,
    };
}

/// Progress of a tiling: tiles settled, cover leaves, and the fraction of the box settled.
pub type Progress<'a> = &'a (dyn Fn(usize, u64, f64) + Sync);

fn leaf_count(o: &TileOutcome) -> u64 {
    o.covers.iter().map(|c| c.tree.leaves).sum()
}

fn volume_fraction(b: &Boxd, root: &Boxd) -> f64 {
    (0..b.dims())
        .map(|d| {
            if root.width(d) > 0.0 {
                b.width(d) / root.width(d)
            } else {
                1.0
            }
        })
        .product()
}

/// The dimension a tile is split along, if any is wide enough: the widest relative to its
/// magnitude.
pub fn split_dim(b: &Boxd, min_width: f64) -> Option<usize> {
    (0..b.dims())
        .filter(|&d| b.width(d) > min_width.max(1e-15 * (1.0 + b.lo[d].abs())))
        .max_by(|&x, &y| {
            let s = |d: usize| b.width(d) / (1.0 + 0.5 * (b.lo[d].abs() + b.hi[d].abs()));
            s(x).total_cmp(&s(y)).then(y.cmp(&x))
        })
}

enum Node {
    Leaf(Option<usize>),
    Split(u8, usize),
}

/// A tile waiting for its proof: its box, its top tile, its depth below that.
struct Pending {
    bx: Boxd,
    top: usize,
    depth: u32,
}

/// The top tiles of `root`: the leaves of its forced levels, in code order.
pub fn top_tiles(root: &Boxd, min_width: f64) -> Vec<Boxd> {
    let mut level = vec![root.clone()];
    for _ in 0..TOP_LEVELS {
        let mut next = Vec::new();
        for b in level {
            match split_dim(&b, min_width).and_then(|d| b.split(d)) {
                Some((l, u)) => {
                    next.push(l);
                    next.push(u);
                }
                None => next.push(b),
            }
        }
        level = next;
    }
    level
}

/// Tiles `root` for `prover` (module doc); `shard` = (i, n) proves only top tiles j ≡ i − 1
/// (mod n).
pub fn tile(
    prover: &dyn TileProver,
    run: &Run<'_>,
    root: Boxd,
    budget: TileBudget,
    shard: Option<(usize, usize)>,
    progress: Progress<'_>,
) -> Tiling {
    use rayon::prelude::*;
    let tops = top_tiles(&root, budget.min_width);
    let share = |x: u64| x.div_ceil(tops.len() as u64).max(1);
    let (tile_share, box_share) = (
        share(budget.max_tiles as u64) as usize,
        share(budget.max_total_boxes),
    );
    let mine = |j: usize| shard.is_none_or(|(i, n)| j % n == i - 1);
    let mut levels: Vec<Vec<Node>> = Vec::new();
    let mut outcomes: Vec<Tile> = Vec::new();
    let mut used: Vec<(usize, u64)> = vec![(0, 0); tops.len()];
    // The forced levels, then the adaptive ones.
    let mut current = vec![Pending {
        bx: root.clone(),
        top: usize::MAX,
        depth: 0,
    }];
    let mut forced = 0;
    let mut top_counter = 0;
    while forced < TOP_LEVELS {
        let mut nodes = Vec::new();
        let mut next = Vec::new();
        for p in current {
            match split_dim(&p.bx, budget.min_width).and_then(|d| p.bx.split(d).map(|s| (d, s))) {
                Some((d, (l, u))) => {
                    nodes.push(Node::Split(d as u8, next.len()));
                    next.push(Pending {
                        bx: l,
                        top: usize::MAX,
                        depth: 0,
                    });
                    next.push(Pending {
                        bx: u,
                        top: usize::MAX,
                        depth: 0,
                    });
                }
                None => {
                    // A box that cannot be split keeps its place as the only child of itself:
                    // it is written as a leaf once the forced levels end.
                    nodes.push(Node::Split(u8::MAX, next.len()));
                    next.push(p);
                }
            }
        }
        levels.push(nodes);
        current = next;
        forced += 1;
    }
    for p in current.iter_mut() {
        p.top = top_counter;
        top_counter += 1;
    }
    let (mut tiles_done, mut boxes, mut settled) = (0usize, 0u64, 0.0f64);
    let mut generation = 0u32;
    while !current.is_empty() {
        // A tile that can still be split gets a small cover budget that grows with each level
        // (splitting it is cheaper than a deep cover when the parameter width is what fails);
        // one at the minimum width gets the full budget.
        let limits = run.limits;
        let grown = 1u64 << (12 + 2 * generation).min(62);
        let results: Vec<Option<TileOutcome>> = current
            .par_iter()
            .map(|p| {
                if !mine(p.top) {
                    return None;
                }
                let mut level_run = run.clone();
                level_run.splittable = split_dim(&p.bx, budget.min_width).is_some();
                if level_run.splittable {
                    level_run.limits.max_boxes = limits.max_boxes.min(grown);
                }
                Some(prover.prove(&level_run, &p.bx).settle())
            })
            .collect();
        generation += 1;
        let mut nodes = Vec::new();
        let mut next = Vec::new();
        let pending_per_top = {
            let mut c = vec![0usize; tops.len()];
            for p in &current {
                c[p.top] += 1;
            }
            c
        };
        for (p, o) in current.into_iter().zip(results) {
            let Some(mut o) = o else {
                nodes.push(Node::Leaf(None));
                continue;
            };
            boxes += leaf_count(&o);
            let u = &mut used[p.top];
            u.1 += leaf_count(&o);
            let want = match o.status {
                Status::Certified => false,
                Status::Refuted | Status::Undecided(_) => o.split_may_help,
            };
            let room_tiles = u.0 + pending_per_top[p.top] + 2 <= tile_share;
            let room_boxes = u.1 < box_share;
            let dim = split_dim(&p.bx, budget.min_width);
            match (want && room_tiles && room_boxes)
                .then_some(dim)
                .flatten()
                .and_then(|d| p.bx.split(d).map(|s| (d, s)))
            {
                Some((d, (l, up))) => {
                    nodes.push(Node::Split(d as u8, next.len()));
                    next.push(Pending {
                        bx: l,
                        top: p.top,
                        depth: p.depth + 1,
                    });
                    next.push(Pending {
                        bx: up,
                        top: p.top,
                        depth: p.depth + 1,
                    });
                }
                None => {
                    if want {
                        if let Status::Undecided(reason) = &mut o.status {
                            // A tile at the resolution of binary64 (a point) has no limit to raise.
                            let point = split_dim(&p.bx, 0.0).is_none();
                            let limit = if point {
                                ""
                            } else if dim.is_none() {
                                "min-tile-width: the tile is not split further"
                            } else if !room_tiles {
                                "max-tiles: no more tiles for this part of the parameter box"
                            } else {
                                "max-total-boxes: no more boxes for this part of the parameter box"
                            };
                            if !limit.is_empty() {
                                *reason = format!("{reason}; {limit}");
                            }
                        }
                    }
                    u.0 += 1;
                    settled += volume_fraction(&p.bx, &root);
                    tiles_done += 1;
                    nodes.push(Node::Leaf(Some(outcomes.len())));
                    outcomes.push(Tile {
                        bx: p.bx,
                        top: p.top,
                        outcome: o,
                    });
                }
            }
        }
        progress(tiles_done, boxes, settled);
        levels.push(nodes);
        current = next;
    }
    // Pre-order code and tile order.
    let mut code = String::new();
    let mut order = Vec::new();
    let mut stack = vec![(0usize, 0usize)];
    while let Some((level, i)) = stack.pop() {
        match levels[level][i] {
            Node::Leaf(None) => code.push('s'),
            Node::Leaf(Some(k)) => {
                code.push(match outcomes[k].outcome.status {
                    Status::Certified => 'c',
                    Status::Refuted => 'r',
                    Status::Undecided(_) => 'u',
                });
                order.push(k);
            }
            Node::Split(u8::MAX, child) => stack.push((level + 1, child)),
            Node::Split(d, child) => {
                code.push(char::from(b'0' + d));
                stack.push((level + 1, child + 1));
                stack.push((level + 1, child));
            }
        }
    }
    let mut slots: Vec<Option<Tile>> = outcomes.into_iter().map(Some).collect();
    let tiles = order.into_iter().filter_map(|k| slots[k].take()).collect();
    Tiling { root, code, tiles }
}
