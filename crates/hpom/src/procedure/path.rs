//! The path planner: A* (Hart, Nilsson & Raphael 1968) over the job's terrain.
//!
//! With the terrain team's DEM (`map.terrain`), the path is the [`::terrain`] crate's: a
//! search over the DEM for the rover's footprint and limits, with its 3-D length, climb,
//! steepest slope and the rover's mean pitch and roll along it. Otherwise two kinds of map:
//! a waypoint graph (traversable edges with a cost factor; with no edges
//! and no grid, the straight line) searched with the Euclidean heuristic, or a grid with
//! elevation and obstacle cells, 8-connected, where a step steeper than the rover's
//! `max_slope_deg` is not traversable and a step costs its 3-D length; the octile distance is
//! the heuristic. Both heuristics never overestimate, so the path is shortest.
//!
//! From the path: its length, the heading of every leg, the turns (the first from the
//! rover's current heading), and the drive time `length / speed + turns / turn_rate`. The
//! energy is the net balance of the drive mode over that time ([`super::power`]).

use super::power::energy_balance;
use super::{Job, Outputs, Procedure, ProcedureError, ProcedureRequest, outputs};
use crate::scenario::{Grid, Map};
use crate::value::{Point, Value};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// Most nodes A* may expand before giving up.
pub const MAX_EXPANSIONS: usize = 2_000_000;

/// A planned path.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPath {
    /// The points, start and goal included.
    pub points: Vec<Point>,
    /// Its length, metres (3-D on a grid or a DEM).
    pub length_m: f64,
    /// Sum of the elevation gains, metres (0 off a DEM).
    pub climb_m: f64,
    /// Steepest footprint slope along it, degrees (0 off a DEM).
    pub max_slope_deg: f64,
    /// The rover's mean pitch and roll along it, degrees (0 off a DEM).
    pub mean_attitude_deg: (f64, f64),
}

impl PlannedPath {
    /// A path over flat ground (graph and straight-line maps).
    fn flat(points: Vec<Point>, length_m: f64) -> PlannedPath {
        PlannedPath {
            points,
            length_m,
            climb_m: 0.0,
            max_slope_deg: 0.0,
            mean_attitude_deg: (0.0, 0.0),
        }
    }
}

/// The path over a DEM between two points (`from_name`, `to_name` for the finding when
/// there is none).
pub fn plan_on_terrain(
    model: &::terrain::TerrainModel,
    from: Point,
    to: Point,
    names: (&str, &str),
) -> Result<PlannedPath, String> {
    let limits = ::terrain::SearchLimits {
        max_expansions: MAX_EXPANSIONS,
    };
    let p = ::terrain::plan_path(model, (from.x, from.y), (to.x, to.y), &limits)
        .map_err(|e| e.labelled(names.0, names.1).to_string())?;
    Ok(PlannedPath {
        points: p.points.iter().map(|q| Point { x: q.x, y: q.y }).collect(),
        length_m: p.length_m,
        climb_m: p.climb_m,
        max_slope_deg: p.max_slope_deg,
        mean_attitude_deg: (p.mean_pitch_deg, p.mean_roll_deg),
    })
}

#[derive(PartialEq)]
struct Open(f64, usize);
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f, ties by node index for determinism.
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// A* over nodes `0..n`: `neighbours(u)` lists `(v, cost)`, `h(u)` never overestimates.
fn astar(
    n: usize,
    start: usize,
    goal: usize,
    neighbours: impl Fn(usize, &mut Vec<(usize, f64)>),
    h: impl Fn(usize) -> f64,
) -> Result<Option<(Vec<usize>, f64)>, String> {
    let mut g: HashMap<usize, f64> = HashMap::new();
    let mut parent: HashMap<usize, usize> = HashMap::new();
    let mut heap = BinaryHeap::new();
    let mut buf = Vec::new();
    g.insert(start, 0.0);
    heap.push(Open(h(start), start));
    let mut expanded = 0usize;
    while let Some(Open(_, u)) = heap.pop() {
        if u == goal {
            let mut path = vec![goal];
            let mut c = goal;
            while let Some(&p) = parent.get(&c) {
                path.push(p);
                c = p;
            }
            path.reverse();
            return Ok(Some((path, g.get(&goal).copied().unwrap_or(0.0))));
        }
        expanded += 1;
        if expanded > MAX_EXPANSIONS.min(n.saturating_mul(8).max(16)) {
            return Err(format!("search gave up after {expanded} nodes"));
        }
        let gu = g.get(&u).copied().unwrap_or(f64::INFINITY);
        buf.clear();
        neighbours(u, &mut buf);
        for &(v, c) in &buf {
            let cand = gu + c;
            if cand < g.get(&v).copied().unwrap_or(f64::INFINITY) - 1e-12 {
                g.insert(v, cand);
                parent.insert(v, u);
                heap.push(Open(cand + h(v), v));
            }
        }
    }
    Ok(None)
}

/// Shortest path between two waypoints of a graph map (or the straight line when the map
/// has no edges).
pub fn plan_on_graph(map: &Map, from: &str, to: &str) -> Result<PlannedPath, String> {
    plan_on(&Graph::of(map), from, to)
}

/// A waypoint graph's index, adjacency and heuristic factor, built once per job
/// ([`GraphCache`]): every move of every stage plans on it, and building it again for each
/// (a map of 500 waypoints) was a tenth of a long traverse's stage 4.
#[derive(Debug)]
pub struct Graph {
    index: HashMap<String, usize>,
    pts: Vec<Point>,
    /// The adjacency, or the fault of an edge naming no waypoint.
    adj: Result<Vec<Vec<(usize, f64)>>, String>,
    has_edges: bool,
    /// The least cost factor (clamped to [0, 1]): the heuristic's, so that it never
    /// overestimates.
    factor: f64,
}

impl Graph {
    /// The graph of `map`'s waypoints and edges.
    pub fn of(map: &Map) -> Graph {
        let index: HashMap<String, usize> = (map.waypoints.iter().enumerate())
            .map(|(i, w)| (w.name.clone(), i))
            .collect();
        let pts: Vec<Point> = map.waypoints.iter().map(|w| w.point()).collect();
        let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); pts.len()];
        let mut min_factor = f64::INFINITY;
        let mut fault = None;
        for e in &map.edges {
            let (Some(&a), Some(&b)) = (index.get(&e.from), index.get(&e.to)) else {
                let missing = if index.contains_key(&e.from) {
                    &e.to
                } else {
                    &e.from
                };
                fault = Some(format!("no waypoint '{missing}' on the map"));
                break;
            };
            let c = pts[a].distance(pts[b]) * e.cost;
            min_factor = min_factor.min(e.cost);
            adj[a].push((b, c));
            adj[b].push((a, c));
        }
        Graph {
            index,
            pts,
            adj: fault.map_or(Ok(adj), Err),
            has_edges: !map.edges.is_empty(),
            factor: min_factor.clamp(0.0, 1.0),
        }
    }
}

/// A job's [`Graph`], built on first use and shared by the job's clones. A job's map does
/// not change once the job is made ([`crate::expand::job_of`]); the cache compares equal
/// to any other, as it only mirrors the map.
#[derive(Clone, Default)]
pub struct GraphCache(std::sync::Arc<std::sync::OnceLock<Graph>>);

impl GraphCache {
    /// The graph of `map`, which must be the job's map.
    pub fn get(&self, map: &Map) -> &Graph {
        self.0.get_or_init(|| Graph::of(map))
    }
}

impl PartialEq for GraphCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for GraphCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("GraphCache")
    }
}

/// Shortest path between two waypoints of `graph` (the straight line without edges).
fn plan_on(graph: &Graph, from: &str, to: &str) -> Result<PlannedPath, String> {
    let idx = |name: &str| {
        (graph.index.get(name).copied()).ok_or_else(|| format!("no waypoint '{name}' on the map"))
    };
    let (s, t) = (idx(from)?, idx(to)?);
    let pts = &graph.pts;
    if !graph.has_edges {
        return Ok(PlannedPath::flat(
            vec![pts[s], pts[t]],
            pts[s].distance(pts[t]),
        ));
    }
    let adj = graph.adj.as_ref().map_err(Clone::clone)?;
    let k = graph.factor;
    let found = astar(
        pts.len(),
        s,
        t,
        |u, out| out.extend_from_slice(&adj[u]),
        |u| pts[u].distance(pts[t]) * k,
    )?;
    let Some((nodes, _)) = found else {
        return Err(format!("no traversable path from '{from}' to '{to}'"));
    };
    let points: Vec<Point> = nodes.iter().map(|&i| pts[i]).collect();
    let length_m = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    Ok(PlannedPath::flat(points, length_m))
}

/// Shortest traversable path over a grid between two points.
pub fn plan_on_grid(
    grid: &Grid,
    from: Point,
    to: Point,
    max_slope_deg: f64,
) -> Result<PlannedPath, String> {
    let (w, h) = (grid.width, grid.height);
    if w == 0 || h == 0 || grid.cell_m <= 0.0 {
        return Err("the grid is empty".into());
    }
    let cell_of = |p: Point| -> Result<usize, String> {
        let c = ((p.x - grid.origin.x) / grid.cell_m).floor();
        let r = ((p.y - grid.origin.y) / grid.cell_m).floor();
        if c < 0.0 || r < 0.0 || c >= w as f64 || r >= h as f64 {
            return Err(format!("({}, {}) is outside the grid", p.x, p.y));
        }
        Ok(r as usize * w + c as usize)
    };
    let (s, t) = (cell_of(from)?, cell_of(to)?);
    let mut blocked = vec![false; w * h];
    for &(c, r) in &grid.obstacles {
        if c < w && r < h {
            blocked[r * w + c] = true;
        }
    }
    for (cell, what) in [(s, "start"), (t, "goal")] {
        if blocked[cell] {
            return Err(format!("the {what} cell is an obstacle"));
        }
    }
    let elev = |i: usize| grid.elevation.get(i).copied().unwrap_or(0.0);
    let tan_max = max_slope_deg.to_radians().tan();
    let cm = grid.cell_m;
    let centre = |i: usize| Point {
        x: grid.origin.x + ((i % w) as f64 + 0.5) * cm,
        y: grid.origin.y + ((i / w) as f64 + 0.5) * cm,
    };
    let goal = centre(t);
    let found = astar(
        w * h,
        s,
        t,
        |u, out| {
            let (c, r) = ((u % w) as i64, (u / w) as i64);
            for (dc, dr) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= w as i64 || nr >= h as i64 {
                    continue;
                }
                let v = nr as usize * w + nc as usize;
                if blocked[v] {
                    continue;
                }
                let flat = cm * ((dc * dc + dr * dr) as f64).sqrt();
                let rise = elev(v) - elev(u);
                if rise.abs() > flat * tan_max {
                    continue;
                }
                out.push((v, flat.hypot(rise)));
            }
        },
        |u| {
            let p = centre(u);
            let (dx, dy) = ((p.x - goal.x).abs(), (p.y - goal.y).abs());
            dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
        },
    )?;
    let Some((cells, _)) = found else {
        return Err("no traversable path across the grid".into());
    };
    let mut points = vec![from];
    for &c in &cells[1..cells.len().saturating_sub(1)] {
        points.push(centre(c));
    }
    points.push(to);
    // Drop points on a straight line.
    let mut simple: Vec<Point> = Vec::with_capacity(points.len());
    for p in points {
        if simple.len() >= 2 {
            let a = simple[simple.len() - 2];
            let b = simple[simple.len() - 1];
            let cross = (b.x - a.x) * (p.y - b.y) - (b.y - a.y) * (p.x - b.x);
            if cross.abs() < 1e-9 {
                simple.pop();
            }
        }
        simple.push(p);
    }
    let length_m = cells
        .windows(2)
        .map(|c| {
            let (a, b) = (centre(c[0]), centre(c[1]));
            a.distance(b).hypot(elev(c[1]) - elev(c[0]))
        })
        .sum::<f64>()
        .max(from.distance(to).min(cm));
    Ok(PlannedPath::flat(simple, length_m))
}

/// Headings of the legs and the total turning (degrees), the first turn from `initial`.
pub fn headings_and_turns(points: &[Point], initial: f64) -> (Vec<f64>, f64) {
    let headings: Vec<f64> = points
        .windows(2)
        .filter(|w| w[0].distance(w[1]) > 1e-9)
        .map(|w| w[0].heading_to(w[1]))
        .collect();
    let mut turn = 0.0;
    let mut prev = initial;
    for &hd in &headings {
        turn += ((hd - prev + 540.0).rem_euclid(360.0) - 180.0).abs();
        prev = hd;
    }
    (headings, turn)
}

/// `path_planner`: plans from the rover's position to input `to` (a waypoint name or a
/// point). Outputs `path`, `length_m`, `climb_m`, `max_slope_deg`, `mean_pitch_deg`,
/// `mean_roll_deg`, `headings_deg`, `final_heading_deg`, `turn_deg`, `duration` (s) and
/// `energy` (net percent in the drive mode, with the wings at the path's mean attitude).
pub struct PathPlanner;

impl Procedure for PathPlanner {
    fn name(&self) -> &str {
        "path_planner"
    }

    fn outputs(&self) -> Vec<String> {
        [
            "path",
            "length_m",
            "climb_m",
            "max_slope_deg",
            "mean_pitch_deg",
            "mean_roll_deg",
            "headings_deg",
            "final_heading_deg",
            "turn_deg",
            "duration",
            "energy",
        ]
        .map(String::from)
        .to_vec()
    }

    fn call(&self, job: &Job, req: &ProcedureRequest) -> Result<Outputs, ProcedureError> {
        let bad = |m: String| ProcedureError::BadInput {
            procedure: req.procedure.clone(),
            input: "to".into(),
            message: m,
        };
        let (to_point, to_name) = match req.input("to")? {
            Value::Str(name) => (
                job.map
                    .waypoint(name)
                    .map(|w| w.point())
                    .ok_or_else(|| bad(format!("no waypoint '{name}' on the map")))?,
                Some(name.clone()),
            ),
            Value::Point(p) => (*p, None),
            v => return Err(bad(format!("expected a waypoint or a point, found '{v}'"))),
        };
        let path = plan(job, req, to_point, to_name.as_deref()).map_err(|m| req.failed(m))?;
        let (headings, turn) = headings_and_turns(&path.points, req.state.heading_deg);
        let d = &job.rover.drive;
        if d.speed_m_s <= 0.0 || d.turn_rate_deg_s <= 0.0 {
            return Err(req.failed("the drive model needs a positive speed and turn rate"));
        }
        let duration = path.length_m / d.speed_m_s + turn / d.turn_rate_deg_s;
        let mut driving = req.state.clone();
        (driving.pitch_deg, driving.roll_deg) = path.mean_attitude_deg;
        let energy = energy_balance(job, &driving, &d.mode, duration).map_err(|m| req.failed(m))?;
        let final_heading = headings.last().copied().unwrap_or(req.state.heading_deg);
        Ok(outputs([
            (
                "path",
                Value::List(path.points.into_iter().map(Value::Point).collect()),
            ),
            ("length_m", Value::Float(path.length_m)),
            ("climb_m", Value::Float(path.climb_m)),
            ("max_slope_deg", Value::Float(path.max_slope_deg)),
            ("mean_pitch_deg", Value::Float(path.mean_attitude_deg.0)),
            ("mean_roll_deg", Value::Float(path.mean_attitude_deg.1)),
            (
                "headings_deg",
                Value::List(headings.into_iter().map(Value::Float).collect()),
            ),
            ("final_heading_deg", Value::Float(final_heading)),
            ("turn_deg", Value::Float(turn)),
            ("duration", Value::Float(duration)),
            ("energy", Value::Float(energy)),
        ]))
    }
}

/// The path on the job's map: over the DEM, the grid, the waypoint graph, or straight.
fn plan(
    job: &Job,
    req: &ProcedureRequest,
    to: Point,
    to_name: Option<&str>,
) -> Result<PlannedPath, String> {
    let from = req.state.position;
    if let Some(model) = job.map.terrain_model() {
        let label = |name: Option<&str>, p: Point| {
            name.map_or_else(|| format!("({:.1}, {:.1})", p.x, p.y), String::from)
        };
        let names = (
            label(req.state.waypoint.as_deref(), from),
            label(to_name, to),
        );
        return plan_on_terrain(model, from, to, (&names.0, &names.1));
    }
    if let Some(grid) = &job.map.grid {
        return plan_on_grid(grid, from, to, job.rover.drive.max_slope_deg);
    }
    match (&req.state.waypoint, to_name) {
        (Some(a), Some(b)) => plan_on(job.graph.get(&job.map), a, b),
        _ => Ok(PlannedPath::flat(vec![from, to], from.distance(to))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedure::tests::{job, request};
    use crate::scenario::{Edge, Waypoint};

    fn wp(name: &str, x: f64, y: f64) -> Waypoint {
        Waypoint {
            name: name.into(),
            x,
            y,
        }
    }

    fn edge(a: &str, b: &str, cost: f64) -> Edge {
        Edge {
            from: a.into(),
            to: b.into(),
            cost,
        }
    }

    #[test]
    fn graph_paths_are_shortest_by_cost() {
        // A square A(0,0) B(10,0) C(10,10) D(0,10) with a costly diagonal A–C.
        let map = Map {
            waypoints: vec![
                wp("A", 0.0, 0.0),
                wp("B", 10.0, 0.0),
                wp("C", 10.0, 10.0),
                wp("D", 0.0, 10.0),
            ],
            edges: vec![
                edge("A", "B", 1.0),
                edge("B", "C", 1.0),
                edge("A", "C", 1.5),
                edge("C", "D", 1.0),
            ],
            grid: None,
            terrain: None,
        };
        // Diagonal costs 14.142 · 1.5 = 21.2 > 20 via B.
        let p = plan_on_graph(&map, "A", "C").unwrap();
        assert_eq!(p.points.len(), 3);
        assert!((p.length_m - 20.0).abs() < 1e-9);
        let p = plan_on_graph(&map, "D", "B").unwrap();
        assert_eq!(
            p.points,
            vec![
                map.waypoints[3].point(),
                map.waypoints[2].point(),
                map.waypoints[1].point()
            ]
        );
        let mut cut = map.clone();
        cut.edges.retain(|e| e.to != "D");
        assert!(plan_on_graph(&cut, "A", "D").is_err());
    }

    #[test]
    fn grid_paths_avoid_obstacles_and_steep_steps() {
        // 5×3 grid of 1 m cells; a wall at column 2, rows 0–1: the path goes over row 2.
        let grid = Grid {
            origin: Point { x: 0.0, y: 0.0 },
            cell_m: 1.0,
            width: 5,
            height: 3,
            elevation: vec![],
            obstacles: vec![(2, 0), (2, 1)],
        };
        let from = Point { x: 0.5, y: 0.5 };
        let to = Point { x: 4.5, y: 0.5 };
        let p = plan_on_grid(&grid, from, to, 20.0).unwrap();
        // Cells (0,0)→(1,1)→(2,2)→(3,1)→(4,0): four diagonals, 4·√2.
        assert!((p.length_m - 4.0 * 2f64.sqrt()).abs() < 1e-9, "{p:?}");
        assert!(p.points.iter().any(|q| q.y > 2.0));
        // Make row 2 a 1 m cliff: 45° steps exceed 20°, no path.
        let mut steep = grid.clone();
        steep.elevation = vec![0.0; 15];
        for c in 0..5 {
            steep.elevation[2 * 5 + c] = 1.0;
        }
        assert!(plan_on_grid(&steep, from, to, 20.0).is_err());
        // A 40° limit lets it climb diagonally (1 m over 1.414 m is 35.3°).
        assert!(plan_on_grid(&steep, from, to, 40.0).is_ok());
    }

    #[test]
    fn drive_time_from_length_speed_and_turns() {
        let mut j = job();
        j.map.waypoints = vec![wp("S1", -26.7, -1.2), wp("S2", -32.5, -0.9)];
        let mut r = request("path_planner", &[("to", Value::Str("S2".into()))]);
        r.state.position = Point { x: -26.7, y: -1.2 };
        r.state.waypoint = Some("S1".into());
        r.state.heading_deg = 0.0;
        let out = PathPlanner.call(&j, &r).unwrap();
        let len = (5.8f64 * 5.8 + 0.3 * 0.3).sqrt();
        assert!((out["length_m"].as_f64().unwrap() - len).abs() < 1e-9);
        // Heading from S1 to S2: atan2(-5.8, 0.3) = 272.961°; the turn from north is 87.039°.
        let hd = out["final_heading_deg"].as_f64().unwrap();
        assert!((hd - 272.960_936_13).abs() < 1e-6, "{hd}");
        let turn = out["turn_deg"].as_f64().unwrap();
        assert!((turn - (360.0 - hd)).abs() < 1e-9);
        // 0.05 m/s and 1°/s.
        let dur = out["duration"].as_f64().unwrap();
        assert!((dur - (len / 0.05 + turn)).abs() < 1e-9, "{dur}");
        assert!(out["energy"].as_f64().is_some());
    }
}
