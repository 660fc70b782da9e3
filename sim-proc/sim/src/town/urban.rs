//! Urban generator, after CARLA's Town01 and Town02: a grid of straight
//! two-lane streets meeting at T junctions (X junctions too in generated
//! towns), a rounded corner where the outer loop turns, blocks of
//! buildings, sidewalks with curbs, poles and trees. The figures it is
//! matched to are in docs/sim.md ("Urban towns against Town01").

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::junction::{curbs, AXES};
use super::props::{clear_of_carriageways, clear_of_roads, rect_clear_of_roads};
use super::urban_segments::{pick, RoadEnds};
use super::{GenerationError, Junction, Prop, PropKind, Road, SegmentPlan, Sidewalk, Style, Town};
use crate::geometry::route::{dist, offset_along_normals, Polyline, Turtle};

/// Parameters of one urban layout.
#[derive(Debug, Clone)]
pub struct UrbanParams {
    /// Grid nodes along x and y (at least 3 each).
    pub cols: usize,
    pub rows: usize,
    /// Range of the distance between neighbouring grid lines (metres).
    pub spacing: (f32, f32),
    /// Probability of removing an interior street (creates interior corners).
    pub remove_prob: f32,
    /// Whether a node where four streets meet loses one of them, so that
    /// every junction is a T junction (Town01 and Town02 have no other).
    pub t_junctions_only: bool,
    pub lane_width: f32,
    /// Paved strip between the edge line and the curb (metres).
    pub shoulder: f32,
    pub sidewalk: Sidewalk,
    /// Half the side of a junction's square: a right turn's lane radius is
    /// this less half a lane, a left turn's this plus half a lane.
    pub junction_half: f32,
    /// Centre-line radius of a corner of one street (not a junction).
    pub corner_radius: f32,
}

impl UrbanParams {
    /// Training town (like CARLA Town01).
    pub fn town1() -> Self {
        Self { cols: 5, rows: 4, spacing: (48.0, 92.0), remove_prob: 0.15, ..Self::base() }
    }

    /// Test town, smaller than town1 (like CARLA Town02).
    pub fn town2() -> Self {
        Self { cols: 4, rows: 3, spacing: (45.0, 75.0), remove_prob: 0.1, ..Self::base() }
    }

    /// A random layout for `urban:SEED`.
    pub fn random(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x75_72_62_61_6e);
        let lo = rng.random_range(42.0..60.0);
        Self {
            cols: rng.random_range(3..=5),
            rows: rng.random_range(3..=4),
            spacing: (lo, lo + rng.random_range(20.0..50.0)),
            remove_prob: rng.random_range(0.0..0.35),
            t_junctions_only: rng.random::<bool>(),
            junction_half: rng.random_range(9.3..10.3),
            corner_radius: rng.random_range(9.0..11.0),
            ..Self::base()
        }
    }

    fn base() -> Self {
        Self {
            cols: 4,
            rows: 3,
            spacing: (60.0, 80.0),
            remove_prob: 0.0,
            t_junctions_only: true,
            lane_width: 4.0,
            shoulder: 0.3,
            sidewalk: Sidewalk { width: 4.0, curb_height: 0.15 },
            junction_half: 9.5,
            corner_radius: 10.0,
        }
    }
}

/// Grid edge between node indices.
#[derive(Debug, Clone, Copy)]
struct Edge {
    a: usize,
    b: usize,
    alive: bool,
}

/// Generates an urban town; `plan` says which segments it drives (the
/// roads and props are the same for every plan).
pub fn generate(name: &str, p: &UrbanParams, seed: u64, plan: SegmentPlan) -> Result<Town, GenerationError> {
    if p.cols < 3 || p.rows < 3 {
        return Err(GenerationError::GridTooSmall { cols: p.cols, rows: p.rows });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let line = |n: usize, rng: &mut ChaCha8Rng| {
        let mut v = vec![0.0f32];
        for _ in 1..n {
            let d: f32 = rng.random_range(p.spacing.0..=p.spacing.1);
            v.push(v[v.len() - 1] + d.round());
        }
        v
    };
    let xs = line(p.cols, &mut rng);
    let ys = line(p.rows, &mut rng);
    let node = |i: usize, j: usize| j * p.cols + i;
    let pos = |n: usize| [xs[n % p.cols], ys[n / p.cols]];
    let n_nodes = p.cols * p.rows;

    let mut edges = Vec::new();
    for j in 0..p.rows {
        for i in 0..p.cols {
            if i + 1 < p.cols {
                edges.push(Edge { a: node(i, j), b: node(i + 1, j), alive: true });
            }
            if j + 1 < p.rows {
                edges.push(Edge { a: node(i, j), b: node(i, j + 1), alive: true });
            }
        }
    }
    let on_border = |n: usize| {
        let (i, j) = (n % p.cols, n / p.cols);
        i == 0 || j == 0 || i == p.cols - 1 || j == p.rows - 1
    };
    // Remove some interior streets, keeping every node at degree >= 2 and
    // the grid connected.
    let remove_if_allowed = |edges: &mut Vec<Edge>, e: usize| {
        let Edge { a, b, .. } = edges[e];
        edges[e].alive = false;
        let ok = degree(edges, a) >= 2 && degree(edges, b) >= 2 && connected(edges, n_nodes);
        edges[e].alive = !ok;
        ok
    };
    for e in 0..edges.len() {
        let Edge { a, b, .. } = edges[e];
        if on_border(a) && on_border(b) {
            continue;
        }
        if rng.random::<f32>() < p.remove_prob {
            remove_if_allowed(&mut edges, e);
        }
    }
    if p.t_junctions_only {
        for n in 0..n_nodes {
            if degree(&edges, n) < 4 {
                continue;
            }
            let mut incident: Vec<usize> = (0..edges.len()).filter(|&k| edges[k].alive && (edges[k].a == n || edges[k].b == n)).collect();
            incident.shuffle(&mut rng);
            if !incident.into_iter().any(|e| remove_if_allowed(&mut edges, e)) {
                return Err(GenerationError::FourWayNode(pos(n)));
            }
        }
    }

    let edge = p.lane_width + p.shoulder;
    let is_junction = |n: usize| degree(&edges, n) >= 3;
    let junction_nodes: Vec<usize> = (0..n_nodes).filter(|&n| is_junction(n)).collect();
    let junction_of = |n: usize| junction_nodes.iter().position(|&m| m == n);

    // Trace roads: chains of edges between junctions.
    let mut used = vec![false; edges.len()];
    let mut roads = Vec::new();
    let mut ends = Vec::new();
    for e0 in 0..edges.len() {
        if used[e0] || !edges[e0].alive {
            continue;
        }
        // Walk backwards to a junction (or around a loop) to find the start.
        let (mut start, mut first) = (edges[e0].a, e0);
        let mut guard = 0;
        while !is_junction(start) && guard < edges.len() {
            let Some(prev) = (0..edges.len()).find(|&k| k != first && edges[k].alive && (edges[k].a == start || edges[k].b == start)) else {
                break;
            };
            start = other(&edges[prev], start);
            first = prev;
            guard += 1;
            if first == e0 {
                break;
            }
        }
        let mut chain = vec![start];
        let mut cur_edge = first;
        let mut cur = start;
        loop {
            used[cur_edge] = true;
            cur = other(&edges[cur_edge], cur);
            chain.push(cur);
            if is_junction(cur) || cur == start {
                break;
            }
            let Some(next) = (0..edges.len()).find(|&k| k != cur_edge && edges[k].alive && !used[k] && (edges[k].a == cur || edges[k].b == cur)) else {
                break;
            };
            cur_edge = next;
        }
        let pts: Vec<[f32; 2]> = chain.iter().map(|&n| pos(n)).collect();
        let closed = chain.first() == chain.last() && !is_junction(chain[0]);
        let last = *chain.last().unwrap_or(&0);
        let trim0 = if is_junction(chain[0]) { p.junction_half } else { 0.0 };
        let trim1 = if is_junction(last) { p.junction_half } else { 0.0 };
        let centerline = fillet(&pts, p.corner_radius, trim0, trim1);
        ends.push(RoadEnds { start: junction_of(chain[0]), end: junction_of(last) });
        roads.push(Road {
            id: roads.len(),
            centerline,
            closed,
            lanes_per_direction: 1,
            lane_width: p.lane_width,
            shoulder: p.shoulder,
            sidewalk: Some(p.sidewalk),
            dashed_center: true,
        });
    }

    let junctions: Vec<Junction> = junction_nodes
        .iter()
        .map(|&n| {
            let c = pos(n);
            let h = p.junction_half;
            let arms: Vec<[f32; 2]> = AXES
                .iter()
                .copied()
                .filter(|d| {
                    edges.iter().any(|e| {
                        e.alive && (e.a == n || e.b == n) && {
                            let q = pos(other(e, n));
                            (q[0] - c[0]) * d[0] + (q[1] - c[1]) * d[1] > 0.0
                        }
                    })
                })
                .collect();
            Junction {
                center: c,
                outline: vec![[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h], [c[0] - h, c[1] + h]],
                curbs: curbs(c, &arms, h, edge),
                arms,
                sidewalk: Some(p.sidewalk),
            }
        })
        .collect();

    let props = place_props(&mut rng, &xs, &ys, &roads, p);
    let segments = pick(&roads, &ends, &junctions, 10, plan, &mut rng)?;
    let bounds = Town::compute_bounds(&roads, &props, 10.0);
    Ok(Town { name: name.to_string(), style: Style::Urban, roads, junctions, props, segments, bounds })
}

fn other(e: &Edge, n: usize) -> usize {
    if e.a == n {
        e.b
    } else {
        e.a
    }
}

fn degree(edges: &[Edge], n: usize) -> usize {
    edges.iter().filter(|e| e.alive && (e.a == n || e.b == n)).count()
}

fn connected(edges: &[Edge], n_nodes: usize) -> bool {
    let mut seen = vec![false; n_nodes];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(n) = stack.pop() {
        for e in edges.iter().filter(|e| e.alive && (e.a == n || e.b == n)) {
            let m = other(e, n);
            if !seen[m] {
                seen[m] = true;
                stack.push(m);
            }
        }
    }
    seen.iter().all(|&s| s)
}

/// Rounds every turn of a corner polyline with circular arcs of `radius`,
/// trims `trim0`/`trim1` metres off the ends, samples at most 1 m apart.
fn fillet(pts: &[[f32; 2]], radius: f32, trim0: f32, trim1: f32) -> Vec<[f32; 2]> {
    let heading = |a: [f32; 2], b: [f32; 2]| (b[1] - a[1]).atan2(b[0] - a[0]);
    let n = pts.len();
    let h0 = heading(pts[0], pts[1]);
    let start = [pts[0][0] + h0.cos() * trim0, pts[0][1] + h0.sin() * trim0];
    let mut t = Turtle::new(start, h0, 1.0);
    let mut consumed_at_start = trim0;
    for k in 0..n - 1 {
        let leg = dist(pts[k], pts[k + 1]);
        let (turn, tangent) = if k + 2 < n {
            let turn = crate::geometry::route::wrap_angle(heading(pts[k + 1], pts[k + 2]) - heading(pts[k], pts[k + 1]));
            (turn, radius * (turn.abs() / 2.0).tan())
        } else {
            (0.0, trim1)
        };
        t.straight((leg - consumed_at_start - tangent).max(0.1));
        if turn.abs() > 1e-3 {
            t.arc(radius, turn);
        }
        consumed_at_start = tangent;
    }
    t.points
}

/// Buildings in the blocks, poles and trees on the sidewalks, a few trees
/// in courtyards; everything kept clear of the roads.
fn place_props(rng: &mut ChaCha8Rng, xs: &[f32], ys: &[f32], roads: &[Road], p: &UrbanParams) -> Vec<Prop> {
    let mut props = Vec::new();
    let street = p.lane_width + p.shoulder + p.sidewalk.width;
    let clearance = (street + 1.0).max(p.junction_half + 1.0);
    for i in 0..xs.len() - 1 {
        for j in 0..ys.len() - 1 {
            let (x0, x1) = (xs[i] + clearance, xs[i + 1] - clearance);
            let (y0, y1) = (ys[j] + clearance, ys[j + 1] - clearance);
            // Rows of buildings along the four sides of the block.
            for side in 0..4 {
                let (len, along_x) = if side < 2 { (x1 - x0, true) } else { (y1 - y0, false) };
                let mut s = 0.0;
                while s < len - 6.0 {
                    let w = rng.random_range(8.0..22.0f32).min(len - s);
                    let depth = rng.random_range(8.0..16.0f32).min(0.45 * if along_x { y1 - y0 } else { x1 - x0 });
                    let h = rng.random_range(6.0..28.0f32);
                    let c = s + 0.5 * w;
                    let (pos, kind) = match side {
                        0 => ([x0 + c, y0 + 0.5 * depth], PropKind::Building { w, d: depth, h }),
                        1 => ([x0 + c, y1 - 0.5 * depth], PropKind::Building { w, d: depth, h }),
                        2 => ([x0 + 0.5 * depth, y0 + c], PropKind::Building { w: depth, d: w, h }),
                        _ => ([x1 - 0.5 * depth, y0 + c], PropKind::Building { w: depth, d: w, h }),
                    };
                    s += w + rng.random_range(1.0..4.0f32);
                    let PropKind::Building { w: bw, d: bd, .. } = kind else { continue };
                    let overlaps = props.iter().any(|q: &Prop| match q.kind {
                        PropKind::Building { w: qw, d: qd, .. } => {
                            (q.position[0] - pos[0]).abs() < 0.5 * (qw + bw) + 0.5 && (q.position[1] - pos[1]).abs() < 0.5 * (qd + bd) + 0.5
                        }
                        _ => false,
                    });
                    if !overlaps && rect_clear_of_roads(pos, bw, bd, 0.0, roads, 1.0) {
                        props.push(Prop { kind, position: pos, yaw: 0.0 });
                    }
                }
            }
            // A tree or two in the courtyard.
            for _ in 0..2 {
                let pos = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
                let kind = PropKind::Tree { height: rng.random_range(5.0..9.0), crown_radius: rng.random_range(1.5..3.0) };
                let free = props.iter().all(|q: &Prop| dist(q.position, pos) > super::prop_radius(&q.kind) + 3.0);
                if free && clear_of_roads(pos, roads, 4.0) {
                    props.push(Prop { kind, position: pos, yaw: 0.0 });
                }
            }
        }
    }
    // Poles and street trees on the sidewalks, both sides of every road.
    for road in roads {
        let offset = road.paved_half_width() + p.sidewalk.width - 0.6;
        for side in [1.0f32, -1.0] {
            let line = offset_along_normals(&road.centerline, side * offset);
            let poly = Polyline::new(line);
            let mut s = rng.random_range(5.0..15.0f32);
            while s < poly.length() - 5.0 {
                let pos = poly.point_at(s);
                // Keep the sidewalk objects off the roads and junctions.
                if clear_of_carriageways(pos, roads, 0.8) {
                    let kind = if rng.random::<f32>() < 0.6 {
                        PropKind::Pole { height: 7.0 }
                    } else {
                        PropKind::Tree { height: rng.random_range(4.0..7.0), crown_radius: rng.random_range(1.2..2.0) }
                    };
                    props.push(Prop { kind, position: pos, yaw: poly.heading_at(s) });
                }
                s += rng.random_range(18.0..35.0f32);
            }
        }
    }
    props
}
