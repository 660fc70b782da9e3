//! Towns: the static world a car drives in (roads, junction areas, props) and
//! the ordered list of driving segments (thesis appendix A).
//!
//! Conventions (also in docs/sim.md): metres; x east, y north, z up; yaw in
//! radians from +x, counter-clockwise; right-hand traffic. The ground is the
//! plane z = 0. Everything here is plain data with public fields so that the
//! renderer, the map writer and the physics build their own representation.

mod junction;
mod props;
mod rural;
mod segments;
mod spec;
mod urban;
mod urban_segments;

pub use crate::geometry::route::{resample, wrap_angle, Polyline, Projection};
pub use spec::{Canonical, GenerationError, Place, SegmentPlan, TownError, TownSpec, HELP as TOWN_HELP, VALID as VALID_TOWNS};

/// Visual and generative style of a town.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Like CARLA Town01/02: a street grid, 90° corners, buildings, sidewalks.
    Urban,
    /// Like CARLA Town04/07: winding roads, 1-3 lanes per direction, fields.
    Rural,
}

/// Axis-aligned bounding box of everything in a town (roads and props).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: [f32; 2],
    pub max: [f32; 2],
}

impl Bounds {
    /// Width and height in metres.
    pub fn size(&self) -> [f32; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }
}

/// A sidewalk raised by a curb on both sides of a road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sidewalk {
    /// Width of the walkway beyond the road edge (metres).
    pub width: f32,
    /// Curb / walkway height above the road (metres).
    pub curb_height: f32,
}

/// One road between two junctions (or open ends at the town border, or a
/// closed loop). Corners inside a road are rounded and are *not* junctions.
#[derive(Debug, Clone, PartialEq)]
pub struct Road {
    /// Index in `Town::roads`.
    pub id: usize,
    /// Road centre (the line between the two directions), sampled at most
    /// 2 m apart. For a closed road the last point equals the first.
    pub centerline: Vec<[f32; 2]>,
    /// Whether the road is a loop (no ends).
    pub closed: bool,
    /// Lanes in each direction. "Forward" lanes run along the centreline
    /// order on its right-hand side; "backward" lanes on its left.
    pub lanes_per_direction: u8,
    /// Width of one lane (metres).
    pub lane_width: f32,
    /// Paved shoulder beyond the outer edge line (metres, rural roads).
    pub shoulder: f32,
    /// Raised sidewalk with curb (urban roads), `None` for none.
    pub sidewalk: Option<Sidewalk>,
    /// Whether the centre line is dashed (may be crossed) or solid.
    pub dashed_center: bool,
}

impl Road {
    /// Distance from the centreline to the outer edge of the carriageway
    /// (where the solid edge line is painted), metres.
    pub fn half_width(&self) -> f32 {
        self.lane_width * f32::from(self.lanes_per_direction)
    }

    /// Half width including shoulder (the asphalt extent).
    pub fn paved_half_width(&self) -> f32 {
        self.half_width() + self.shoulder
    }

    /// Signed lateral offsets (left of the centreline positive) of the lines
    /// between lanes of the same direction (dashed lane dividers).
    pub fn lane_divider_offsets(&self) -> Vec<f32> {
        (1..self.lanes_per_direction)
            .flat_map(|k| {
                let o = self.lane_width * f32::from(k);
                [o, -o]
            })
            .collect()
    }

    /// Signed lateral offset (left positive) of the centre of lane `lane`
    /// (0 = next to the centre line) in the given direction.
    pub fn lane_center_offset(&self, lane: u8, forward: bool) -> f32 {
        let o = self.lane_width * (f32::from(lane) + 0.5);
        if forward {
            -o
        } else {
            o
        }
    }

    /// Length of the centreline (metres).
    pub fn length(&self) -> f32 {
        crate::geometry::route::length(&self.centerline)
    }
}

/// A paved junction area where three or four streets meet, as in CARLA's
/// Town01 and Town02: plain asphalt with no markings, roads end at its
/// border, and turn segments drive through it along a 90° arc.
#[derive(Debug, Clone, PartialEq)]
pub struct Junction {
    /// Centre of the junction.
    pub center: [f32; 2],
    /// Convex outline of the paved area (a square), counter-clockwise.
    pub outline: Vec<[f32; 2]>,
    /// Unit directions (east, north, west or south) of the streets that
    /// meet here: three for a T junction, four for an X junction.
    pub arms: Vec<[f32; 2]>,
    /// The carriageway's edge inside the junction, each line with its
    /// sidewalk on the left: a rounded corner between two neighbouring
    /// arms, a straight edge across the mouth of a missing arm.
    pub curbs: Vec<Vec<[f32; 2]>>,
    /// Sidewalk behind the curbs (urban), if any.
    pub sidewalk: Option<Sidewalk>,
}

impl Junction {
    /// Half the side of the paved square (centre to where the roads end).
    pub fn half_size(&self) -> f32 {
        self.outline.iter().map(|p| (p[0] - self.center[0]).abs()).fold(0.0, f32::max)
    }

    /// Whether `p` lies inside the paved square.
    pub fn contains(&self, p: [f32; 2]) -> bool {
        let h = self.half_size();
        (p[0] - self.center[0]).abs() < h && (p[1] - self.center[1]).abs() < h
    }
}

/// What a prop is, with its dimensions (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PropKind {
    /// Box building: footprint `w` (along local x) by `d` (local y), height `h`.
    Building { w: f32, d: f32, h: f32 },
    /// Tree: trunk height and crown radius.
    Tree { height: f32, crown_radius: f32 },
    /// Street-light or utility pole.
    Pole { height: f32 },
    /// Barn: footprint `w` by `d`, wall height `h` (a roof goes on top).
    Barn { w: f32, d: f32, h: f32 },
    /// Straight fence piece of length `length` along local x.
    Fence { length: f32, height: f32 },
    /// Crop field: a flat coloured rectangle `w` by `d` (no collider).
    Field { w: f32, d: f32 },
}

impl PropKind {
    /// Whether a car hitting it is stopped (gets a collider).
    pub fn is_solid(&self) -> bool {
        !matches!(self, PropKind::Field { .. })
    }
}

/// A static object next to the roads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prop {
    pub kind: PropKind,
    /// Centre of the footprint on the ground.
    pub position: [f32; 2],
    /// Rotation of the local x axis from +x, counter-clockwise (radians).
    pub yaw: f32,
}

/// A planar pose: position and yaw (radians, CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    pub x: f32,
    pub y: f32,
    pub yaw: f32,
}

/// The shape of a segment, for ordering and reporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    Straight,
    /// Net turn to the left (counter-clockwise).
    Left,
    /// Net turn to the right (clockwise).
    Right,
    /// Turns both ways with little net heading change.
    SBend,
}

impl SegmentKind {
    /// Short lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            SegmentKind::Straight => "straight",
            SegmentKind::Left => "left",
            SegmentKind::Right => "right",
            SegmentKind::SBend => "s-bend",
        }
    }
}

/// One driving task: start pose, the auto-pilot's route along one lane
/// (with `+junctions`, urban turns through a junction onto the next
/// street), and the end.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Road the segment starts on.
    pub road: usize,
    /// Lane index (0 = next to the centre line) at the start.
    pub lane: u8,
    /// Whether it starts along the centreline order.
    pub forward: bool,
    /// The junction the route drives through (index in `Town::junctions`),
    /// if any.
    pub junction: Option<usize>,
    /// Start pose: the first waypoint, heading along the route.
    pub start: Pose2,
    /// Waypoints along the lane centre, at most 2 m apart, first = start.
    pub route: Vec<[f32; 2]>,
    /// End pose: the last waypoint.
    pub end: Pose2,
    /// Net heading change, end minus start, radians (left positive).
    pub heading_change: f32,
    pub kind: SegmentKind,
}

impl Segment {
    /// Route length (metres).
    pub fn length(&self) -> f32 {
        crate::geometry::route::length(&self.route)
    }

    /// One line for reports: kind, net turn, the junction it goes through,
    /// length and the lane driven (lane 1 is next to the centre line), e.g.
    /// `left 122°, 170 m, lane 1 of 2` or `right 90° through junction 3, 52 m, lane 1 of 1`.
    pub fn summary(&self, roads: &[Road]) -> String {
        let lanes = roads.get(self.road).map_or(1, |r| r.lanes_per_direction);
        let through = self.junction.map(|j| format!(" through junction {j}")).unwrap_or_default();
        format!("{} {:.0}°{through}, {:.0} m, lane {} of {}", self.kind.name(), self.heading_change.to_degrees().abs(), self.length(), self.lane + 1, lanes)
    }
}

/// A complete town.
#[derive(Debug, Clone, PartialEq)]
pub struct Town {
    /// The spec it was made from (`town1`, `urban:42`, ...).
    pub name: String,
    pub style: Style,
    pub roads: Vec<Road>,
    pub junctions: Vec<Junction>,
    pub props: Vec<Prop>,
    /// Ordered driving segments (at least 8).
    pub segments: Vec<Segment>,
    pub bounds: Bounds,
}

impl Town {
    /// Builds a town from a spec: `town1`, `town2`, `town4`, `town7`,
    /// `urban:SEED`, `rural:SEED` or a canonical kind with another seed
    /// (`town7:701`), an urban one optionally with
    /// `+junctions`. The same spec always gives the same town.
    pub fn from_spec(spec: &str) -> Result<Town, TownError> {
        let parsed: TownSpec = spec.parse()?;
        parsed.build()
    }

    /// Segment `index`, or an error naming the valid range.
    pub fn segment(&self, index: usize) -> Result<&Segment, TownError> {
        self.segments.get(index).ok_or_else(|| TownError::SegmentOutOfRange { town: self.name.clone(), index, count: self.segments.len() })
    }

    /// Computes `bounds` from roads and props, with a margin.
    pub(crate) fn compute_bounds(roads: &[Road], props: &[Prop], margin: f32) -> Bounds {
        let mut min = [f32::INFINITY; 2];
        let mut max = [f32::NEG_INFINITY; 2];
        let mut add = |p: [f32; 2], r: f32| {
            for k in 0..2 {
                min[k] = min[k].min(p[k] - r);
                max[k] = max[k].max(p[k] + r);
            }
        };
        for road in roads {
            for &p in &road.centerline {
                add(p, road.paved_half_width() + 5.0);
            }
        }
        for prop in props {
            add(prop.position, prop_radius(&prop.kind));
        }
        Bounds { min: [min[0] - margin, min[1] - margin], max: [max[0] + margin, max[1] + margin] }
    }
}

/// Radius of a circle containing a prop's footprint.
pub fn prop_radius(kind: &PropKind) -> f32 {
    match *kind {
        PropKind::Building { w, d, .. } | PropKind::Barn { w, d, .. } | PropKind::Field { w, d } => 0.5 * (w * w + d * d).sqrt(),
        PropKind::Tree { crown_radius, .. } => crown_radius,
        PropKind::Pole { .. } => 0.2,
        PropKind::Fence { length, .. } => 0.5 * length,
    }
}
