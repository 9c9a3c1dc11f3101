//! Path search: 8-connected A* over the lazily evaluated cells, then string pulling.
//!
//! A* moves between cell centres; a diagonal move also needs both cells beside it
//! traversable (the same rule the supercover applies at a grid corner). Move cost is the
//! horizontal length times the mean cost factor of the two cells; the heuristic is the octile
//! distance × 1 (the minimum cost factor), so it is admissible. The cell path is then pulled
//! taut: from each anchor the farthest later vertex whose straight segment crosses only
//! traversable cells (checked cell by cell) and costs no more than the grid path is kept.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::grid::Cell;
use crate::model::{Blocker, TerrainModel};
use crate::path::{TerrainPath, summarize};
use crate::traverse::supercover;
use crate::{NoPath, NoPathReason};

/// Caps on one search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SearchLimits {
    /// Cells expanded before the search gives up.
    pub max_expansions: usize,
}

impl Default for SearchLimits {
    /// 8 million expansions (twice the cells of a 2000 × 2000 DEM).
    fn default() -> Self {
        Self {
            max_expansions: 8_000_000,
        }
    }
}

/// Plans a path from `start` to `goal` (local frame, metres) over `model`.
///
/// The path's points are the start, the kept cell centres and the goal; every segment
/// between consecutive points was checked cell by cell. Fails with a [`NoPath`] saying what
/// blocked (label the endpoints with [`NoPath::labelled`]).
pub fn plan_path(
    model: &TerrainModel,
    start: (f64, f64),
    goal: (f64, f64),
    limits: &SearchLimits,
) -> Result<TerrainPath, NoPath> {
    let no_path = |reason| NoPath::new(reason, *model.limits());
    let start_cell =
        endpoint_cell(model, start).map_err(|b| no_path(NoPathReason::StartBlocked(b)))?;
    let goal_cell =
        endpoint_cell(model, goal).map_err(|b| no_path(NoPathReason::GoalBlocked(b)))?;
    let (cells, expansions) = match astar(model, start_cell, goal_cell, limits) {
        Ok(found) => found,
        Err(failure) => return Err(explain_failure(model, goal, failure)),
    };
    let mut points: Vec<(f64, f64)> = cells.iter().map(|&c| model.dem().cell_center(c)).collect();
    if points.len() < 2 {
        points = vec![start, goal];
    }
    let last = points.len() - 1;
    points[0] = start;
    points[last] = goal;
    let points = string_pull(model, &points);
    Ok(summarize(model, &points, expansions))
}

fn endpoint_cell(model: &TerrainModel, (x, y): (f64, f64)) -> Result<Cell, Blocker> {
    let cell = model.dem().cell_at(x, y).ok_or(Blocker::OutsideDem)?;
    model.cell_cost(cell).map(|_| cell)
}

/// Cost of the straight segment `p0 → p1`: Σ length in cell × cost factor over every cell
/// it crosses, or the first blocked cell met.
pub(crate) fn segment_cost(
    model: &TerrainModel,
    p0: (f64, f64),
    p1: (f64, f64),
) -> Result<f64, (Blocker, (f64, f64))> {
    let dem = model.dem();
    let geo = dem.georef();
    let (w, h) = (dem.width() as i64, dem.height() as i64);
    let length = (p1.0 - p0.0).hypot(p1.1 - p0.1);
    let mut cost = 0.0;
    supercover(
        geo.to_grid(p0.0, p0.1),
        geo.to_grid(p1.0, p1.1),
        |(c, r), frac| {
            let at = || geo.cell_center((c.max(0) as usize, r.max(0) as usize));
            if c < 0 || r < 0 || c >= w || r >= h {
                return Err((Blocker::OutsideDem, at()));
            }
            let f = model
                .cell_cost((c as usize, r as usize))
                .map_err(|b| (b, at()))?;
            cost += frac * length * f64::from(f);
            Ok(())
        },
    )?;
    Ok(cost)
}

/// Why the A* stopped without reaching the goal, and the expanded cell nearest to it.
struct Failure {
    nearest: Cell,
    expansions: usize,
    gave_up: bool,
}

#[derive(Clone, Copy, PartialEq)]
struct Open {
    f: f32,
    g: f32,
    idx: u32,
}

impl Eq for Open {}

impl Ord for Open {
    /// A max-heap order: lowest f first, then highest g (deeper nodes break ties).
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.total_cmp(&self.f).then(self.g.total_cmp(&other.g))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Per-search node words, zero-initialised (so pages the search never touches cost
/// nothing): `g` as f32 bits in the high half; parent index + 1 in the low 31 bits (0 = not
/// reached); bit 31 = closed.
struct State {
    width: usize,
    nodes: Vec<u64>,
    heap: BinaryHeap<Open>,
}

const CLOSED: u64 = 1 << 31;
const PARENT: u64 = CLOSED - 1;

impl State {
    fn g(&self, idx: usize) -> f32 {
        f32::from_bits((self.nodes[idx] >> 32) as u32)
    }

    fn set(&mut self, idx: usize, g: f32, parent: usize) {
        self.nodes[idx] = (u64::from(g.to_bits()) << 32) | (parent as u64 + 1);
    }

    fn reached(&self, idx: usize) -> bool {
        self.nodes[idx] & PARENT != 0
    }

    fn closed(&self, idx: usize) -> bool {
        self.nodes[idx] & CLOSED != 0
    }

    fn parent(&self, idx: usize) -> usize {
        (self.nodes[idx] & PARENT) as usize - 1
    }

    fn trace(&self, goal_idx: usize) -> Vec<Cell> {
        let mut cells = vec![(goal_idx % self.width, goal_idx / self.width)];
        let mut idx = goal_idx;
        while self.parent(idx) != idx {
            idx = self.parent(idx);
            cells.push((idx % self.width, idx / self.width));
        }
        cells.reverse();
        cells
    }
}

const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

fn octile(a: Cell, b: Cell, res: f64) -> f32 {
    let dx = a.0.abs_diff(b.0) as f64;
    let dy = a.1.abs_diff(b.1) as f64;
    (res * (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy))) as f32
}

/// A* from `start` to `goal` over traversable cells; the cell path, start first.
fn astar(
    model: &TerrainModel,
    start: Cell,
    goal: Cell,
    limits: &SearchLimits,
) -> Result<(Vec<Cell>, usize), Failure> {
    let dem = model.dem();
    let (w, h, res) = (dem.width(), dem.height(), dem.resolution());
    let mut st = State {
        width: w,
        nodes: vec![0; w * h],
        heap: BinaryHeap::new(),
    };
    let start_idx = start.1 * w + start.0;
    st.set(start_idx, 0.0, start_idx);
    st.heap.push(Open {
        f: octile(start, goal, res),
        g: 0.0,
        idx: start_idx as u32,
    });
    let mut nearest = (start, usize::MAX);
    let mut expansions = 0;
    while let Some(open) = st.heap.pop() {
        let idx = open.idx as usize;
        if st.closed(idx) || open.g > st.g(idx) {
            continue;
        }
        st.nodes[idx] |= CLOSED;
        let cell = (idx % w, idx / w);
        if cell == goal {
            return Ok((st.trace(idx), expansions));
        }
        let (dx, dy) = (cell.0.abs_diff(goal.0), cell.1.abs_diff(goal.1));
        if dx * dx + dy * dy < nearest.1 {
            nearest = (cell, dx * dx + dy * dy);
        }
        expansions += 1;
        if expansions > limits.max_expansions {
            return Err(Failure {
                nearest: nearest.0,
                expansions,
                gave_up: true,
            });
        }
        expand(model, &mut st, cell, goal, (w, h, res));
    }
    Err(Failure {
        nearest: nearest.0,
        expansions,
        gave_up: false,
    })
}

/// Relaxes the 8 moves out of `cell`.
fn expand(
    model: &TerrainModel,
    st: &mut State,
    cell: Cell,
    goal: Cell,
    (w, h, res): (usize, usize, f64),
) {
    let idx = cell.1 * w + cell.0;
    let Ok(f_here) = model.cell_cost(cell) else {
        return;
    };
    let g_here = st.g(idx);
    let inside = |c: isize, r: isize| c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h;
    let free =
        |c: isize, r: isize| inside(c, r) && model.cell_cost((c as usize, r as usize)).is_ok();
    let (c0, r0) = (cell.0 as isize, cell.1 as isize);
    let half_straight = (res * 0.5) as f32;
    let half_diagonal = (res * std::f64::consts::FRAC_1_SQRT_2) as f32;
    for (dc, dr) in NEIGHBOURS {
        let (c, r) = (c0 + dc, r0 + dr);
        if !inside(c, r) {
            continue;
        }
        let next = (c as usize, r as usize);
        let nidx = next.1 * w + next.0;
        if st.closed(nidx) {
            continue;
        }
        let Ok(f_next) = model.cell_cost(next) else {
            continue;
        };
        let diagonal = dc != 0 && dr != 0;
        if diagonal && !(free(c0 + dc, r0) && free(c0, r0 + dr)) {
            continue;
        }
        let half = if diagonal {
            half_diagonal
        } else {
            half_straight
        };
        let g = g_here + half * (f_here + f_next);
        if !st.reached(nidx) || g < st.g(nidx) {
            st.set(nidx, g, idx);
            st.heap.push(Open {
                f: g + octile(next, goal, res),
                g,
                idx: nidx as u32,
            });
        }
    }
}

/// Turns a failed search into a [`NoPath`]: what lies between the nearest reachable cell
/// and the goal, found by walking that straight line to the first blocked cell.
fn explain_failure(model: &TerrainModel, goal: (f64, f64), failure: Failure) -> NoPath {
    let near = model.dem().cell_center(failure.nearest);
    let distance = (goal.0 - near.0).hypot(goal.1 - near.1);
    let reason = if failure.gave_up {
        NoPathReason::ExpansionLimit(failure.expansions)
    } else {
        match segment_cost(model, near, goal) {
            Err((blocker, _)) => NoPathReason::Enclosed(blocker),
            Ok(_) => NoPathReason::Disconnected,
        }
    };
    let mut no_path = NoPath::new(reason, *model.limits());
    no_path.nearest = Some(crate::Nearest {
        x: near.0,
        y: near.1,
        distance_m: distance,
    });
    no_path
}

/// Keeps, from each anchor, the farthest vertex reachable by a checked straight segment that
/// costs no more than the path it replaces (exponential then binary search on the index).
fn string_pull(model: &TerrainModel, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut prefix = Vec::with_capacity(points.len());
    prefix.push(0.0);
    for pair in points.windows(2) {
        let c = segment_cost(model, pair[0], pair[1]).unwrap_or(f64::INFINITY);
        prefix.push(prefix.last().copied().unwrap_or(0.0) + c);
    }
    let last = points.len() - 1;
    let shortcut = |a: usize, b: usize| {
        segment_cost(model, points[a], points[b])
            .is_ok_and(|c| c <= prefix[b] - prefix[a] + 1e-9 * (1.0 + prefix[b]))
    };
    let mut out = vec![points[0]];
    let mut anchor = 0;
    while anchor < last {
        let mut good = anchor + 1;
        let mut stride = 1;
        let mut bad = None;
        while good < last {
            let probe = (good + stride).min(last);
            if shortcut(anchor, probe) {
                good = probe;
                stride *= 2;
            } else {
                bad = Some(probe);
                break;
            }
        }
        if let Some(mut bad) = bad {
            while bad - good > 1 {
                let mid = good + (bad - good) / 2;
                if shortcut(anchor, mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
        }
        out.push(points[good]);
        anchor = good;
    }
    out
}
