//! Checks that a parsed scene obeys the format's rules beyond its shape: finite numbers of
//! plausible magnitude, ordered and unique frames, an existing current frame with an ego
//! state, unique ids and references that resolve. All problems are collected, each with its
//! field path.

use crate::error::Issue;
use crate::format::*;
use std::collections::{HashMap, HashSet};
use std::fmt;

/// A field path (`agents[2].states[0].velocity[1]`), written out only for an issue: a scene
/// holds thousands of numbers, and formatting each one's path cost more than checking it.
#[derive(Clone, Copy)]
enum Path<'a> {
    Root(&'a str),
    Field(&'a Path<'a>, &'a str),
    Index(&'a Path<'a>, usize),
}

impl<'a> Path<'a> {
    fn field(&'a self, name: &'a str) -> Path<'a> {
        Path::Field(self, name)
    }

    fn index(&'a self, i: usize) -> Path<'a> {
        Path::Index(self, i)
    }
}

impl fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Path::Root(name) => f.write_str(name),
            Path::Field(parent, name) => write!(f, "{parent}.{name}"),
            Path::Index(parent, i) => write!(f, "{parent}[{i}]"),
        }
    }
}

/// Every problem of the scene, in document order; empty when the scene is valid.
pub fn validate(scene: &Scene) -> Vec<Issue> {
    let mut v = Validator::default();
    v.scene(scene);
    v.issues
}

/// How large a number of each kind may be. A finite value past these cannot be a measurement
/// of a road scene, only damage, and the adapter squares, sums and divides these numbers: a
/// finite 1e300 would overflow there into inf or NaN, and the facts made from it would be
/// lost. The limits are loose on purpose: a UTM northing is ~1e7 m, a Unix time ~2e9 s, and
/// an unwrapped heading grows by 2π each turn.
#[derive(Clone, Copy)]
enum Limit {
    /// Positions and map points.
    Coordinate,
    /// Velocity components and speed limits.
    Speed,
    /// Acceleration components.
    Acceleration,
    /// Sizes and lane widths.
    Extent,
    /// Timestamps.
    Time,
    /// Headings.
    Angle,
    /// A traffic sign's value, whose unit depends on the sign.
    Value,
}

impl Limit {
    /// The largest magnitude allowed, and what the number is (for the message).
    fn bound(self) -> (f64, &'static str) {
        match self {
            Limit::Coordinate => (1e8, "a coordinate in m"),
            Limit::Speed => (1e3, "a speed in m/s"),
            Limit::Acceleration => (1e3, "an acceleration in m/s²"),
            Limit::Extent => (1e4, "a length in m"),
            Limit::Time => (1e11, "a time in s"),
            Limit::Angle => (1e6, "an angle in rad"),
            Limit::Value => (1e9, "a sign's value"),
        }
    }
}

/// The least time between two frames (or two future points): the adapter differentiates
/// velocity over frames, and a step of 5e-324 s made an acceleration inf. 0.1 ms is ten
/// times finer than any driving sensor's rate.
const MIN_TIME_STEP_S: f64 = 1e-4;

#[derive(Default)]
struct Validator {
    issues: Vec<Issue>,
}

impl Validator {
    fn push(&mut self, path: impl fmt::Display, problem: impl Into<String>) {
        self.issues.push(Issue {
            path: path.to_string(),
            problem: problem.into(),
        });
    }

    /// `x` is finite and no larger in magnitude than `limit` allows.
    fn within(&mut self, path: Path, x: f64, limit: Limit) {
        let (bound, what) = limit.bound();
        // One comparison: it is false for NaN and the infinities too.
        if x.abs() <= bound {
            return;
        }
        if x.is_finite() {
            self.push(
                path,
                format!(
                    "{x:e} is out of range for {what} (at most {bound:e} in magnitude): \
                     damaged data, not a measurement"
                ),
            );
        } else {
            self.push(path, format!("{x} is not a finite number"));
        }
    }

    /// A timestamp `t` later than `prev` but by less than the adapter can divide by.
    fn too_close(&mut self, path: Path, t: f64, prev: f64) {
        self.push(
            path,
            format!(
                "timestamp {t} is only {:e} s after the previous one ({prev}); \
                 timestamps must be at least {MIN_TIME_STEP_S:e} s apart",
                t - prev
            ),
        );
    }

    fn positive(&mut self, path: Path, x: f64, limit: Limit) {
        self.within(path, x, limit);
        if x.is_finite() && x <= 0.0 {
            self.push(path, format!("must be greater than 0, found {x}"));
        }
    }

    fn vector(&mut self, path: Path, p: &Point, limit: Limit) {
        self.within(path.index(0), p[0], limit);
        self.within(path.index(1), p[1], limit);
    }

    fn point(&mut self, path: Path, p: &Point) {
        self.vector(path, p, Limit::Coordinate);
    }

    fn polyline(&mut self, path: Path, pts: &[Point], min: usize) {
        if pts.len() < min {
            self.push(
                path,
                format!("needs at least {min} points, found {}", pts.len()),
            );
        }
        for (i, p) in pts.iter().enumerate() {
            self.point(path.index(i), p);
        }
    }

    fn scene(&mut self, s: &Scene) {
        if !(MIN_FORMAT_VERSION..=FORMAT_VERSION).contains(&s.version) {
            self.push(
                "version",
                format!(
                    "unsupported format version {}; this drkl reads versions {MIN_FORMAT_VERSION} to {FORMAT_VERSION}",
                    s.version
                ),
            );
        } else if s.version < DRIVING_SIDE_VERSION {
            if let Some(side) = s.driving_side {
                self.push(
                    "driving_side",
                    format!(
                        "`driving_side` is a field of format version {DRIVING_SIDE_VERSION}, but this scene is version {}: set \"version\": {DRIVING_SIDE_VERSION} to state `{side}` (a version {} scene is right-hand traffic)",
                        s.version, s.version
                    ),
                );
            }
        }
        if s.id.trim().is_empty() {
            self.push("id", "scene id is empty");
        }
        let frames = self.frames(s);
        if s.frames.iter().all(|f| f.id != s.current_frame) {
            self.push(
                "current_frame",
                format!("frame {} is not among `frames`", s.current_frame),
            );
        }
        let ego = Path::Root("ego");
        self.size(ego.field("size"), &s.ego.size);
        self.states(ego.field("states"), &s.ego.states, &frames);
        if frames.contains(&s.current_frame)
            && s.ego.states.iter().all(|st| st.frame != s.current_frame)
        {
            self.push(
                "ego.states",
                format!(
                    "the ego has no state at the current frame {}",
                    s.current_frame
                ),
            );
        }
        let current_t = s.frame(s.current_frame).map(|f| f.t);
        let mut last_t = current_t;
        let future = ego.field("future");
        for (i, p) in s.ego.future.iter().enumerate() {
            let path = future.index(i);
            self.within(path.field("t"), p.t, Limit::Time);
            self.point(path.field("position"), &p.position);
            self.within(path.field("heading"), p.heading, Limit::Angle);
            if let Some(v) = &p.velocity {
                self.vector(path.field("velocity"), v, Limit::Speed);
            }
            if let Some(prev) = last_t {
                if p.t.is_finite() && prev.is_finite() {
                    if p.t <= prev {
                        self.push(
                            path.field("t"),
                            format!("timestamp {} is not after the previous one ({prev})", p.t),
                        );
                    } else if p.t - prev < MIN_TIME_STEP_S {
                        self.too_close(path.field("t"), p.t, prev);
                    }
                }
            }
            last_t = Some(p.t);
        }
        let mut ids: HashMap<u64, usize> = HashMap::new();
        let agents = Path::Root("agents");
        for (i, a) in s.agents.iter().enumerate() {
            let path = agents.index(i);
            if let Some(first) = ids.insert(a.id, i) {
                self.push(
                    path.field("id"),
                    format!("duplicate agent id {} (also agents[{first}])", a.id),
                );
            }
            self.size(path.field("size"), &a.size);
            if a.states.is_empty() {
                self.push(path.field("states"), "an agent needs at least one state");
            }
            self.states(path.field("states"), &a.states, &frames);
        }
        self.map(&s.map, &frames);
        if let Some(r) = &s.route {
            let lanes: HashSet<&str> = s.map.lanes.iter().map(|l| l.id.as_str()).collect();
            for (i, l) in r.lanes.iter().enumerate() {
                if !lanes.contains(l.as_str()) {
                    self.push(format!("route.lanes[{i}]"), format!("unknown lane `{l}`"));
                }
            }
        }
    }

    /// Checks the frame list; returns the set of frame ids.
    fn frames(&mut self, s: &Scene) -> HashSet<i64> {
        if s.frames.is_empty() {
            self.push("frames", "a scene needs at least one frame");
        }
        let mut seen = HashSet::new();
        let frames = Path::Root("frames");
        for (i, f) in s.frames.iter().enumerate() {
            self.within(frames.index(i).field("t"), f.t, Limit::Time);
            if !seen.insert(f.id) {
                self.push(
                    format!("frames[{i}].id"),
                    format!("duplicate frame id {}", f.id),
                );
            }
            if i > 0 {
                let prev = s.frames[i - 1].t;
                if f.t.is_finite() && prev.is_finite() {
                    if f.t <= prev {
                        self.push(
                            format!("frames[{i}].t"),
                            format!(
                                "timestamps out of order: {} is not after frames[{}].t = {prev}",
                                f.t,
                                i - 1
                            ),
                        );
                    } else if f.t - prev < MIN_TIME_STEP_S {
                        self.too_close(frames.index(i).field("t"), f.t, prev);
                    }
                }
            }
        }
        seen
    }

    fn size(&mut self, path: Path, s: &Size) {
        self.positive(path.field("length"), s.length, Limit::Extent);
        self.positive(path.field("width"), s.width, Limit::Extent);
        if let Some(h) = s.height {
            self.positive(path.field("height"), h, Limit::Extent);
        }
    }

    fn states(&mut self, path: Path, states: &[State], frames: &HashSet<i64>) {
        let mut seen = HashSet::new();
        let mut prev: Option<i64> = None;
        for (i, st) in states.iter().enumerate() {
            let p = path.index(i);
            if !frames.contains(&st.frame) {
                self.push(
                    p.field("frame"),
                    format!("frame {} is not among `frames`", st.frame),
                );
            }
            if !seen.insert(st.frame) {
                self.push(
                    p.field("frame"),
                    format!("second state for frame {}", st.frame),
                );
            } else if let Some(prev) = prev {
                if st.frame < prev {
                    self.push(
                        p.field("frame"),
                        format!("states out of order: frame {} after frame {prev}", st.frame),
                    );
                }
            }
            prev = Some(st.frame);
            self.point(p.field("position"), &st.position);
            self.within(p.field("heading"), st.heading, Limit::Angle);
            self.vector(p.field("velocity"), &st.velocity, Limit::Speed);
            if let Some(a) = &st.acceleration {
                self.vector(p.field("acceleration"), a, Limit::Acceleration);
            }
        }
    }

    fn map(&mut self, m: &Map, frames: &HashSet<i64>) {
        let mut lane_ids: HashMap<&str, usize> = HashMap::new();
        for (i, l) in m.lanes.iter().enumerate() {
            if let Some(first) = lane_ids.insert(l.id.as_str(), i) {
                self.push(
                    format!("map.lanes[{i}].id"),
                    format!("duplicate lane id `{}` (also map.lanes[{first}])", l.id),
                );
            }
        }
        // Lane references are checked where they are met; their issues come after the map's
        // others.
        let mut unknown: Vec<Issue> = Vec::new();
        let map = Path::Root("map");
        let lanes = map.field("lanes");
        for (i, l) in m.lanes.iter().enumerate() {
            let p = lanes.index(i);
            self.polyline(p.field("centerline"), &l.centerline, 2);
            self.positive(p.field("width"), l.width, Limit::Extent);
            if let Some(b) = &l.left_boundary {
                self.polyline(p.field("left_boundary"), b, 2);
            }
            if let Some(b) = &l.right_boundary {
                self.polyline(p.field("right_boundary"), b, 2);
            }
            if let Some(v) = l.speed_limit {
                self.positive(p.field("speed_limit"), v, Limit::Speed);
            }
            for (j, s) in l.successors.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("successors").index(j), s);
            }
            for (j, s) in l.predecessors.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("predecessors").index(j), s);
            }
            if let Some(m) = &l.merges_into {
                lane_ref(&mut unknown, &lane_ids, p.field("merges_into"), m);
            }
            for (j, y) in l.yields_to.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("yields_to").index(j), y);
            }
            if let Some(x) = &l.intersection {
                if m.intersections.iter().all(|i| &i.id != x) {
                    self.push(
                        p.field("intersection"),
                        format!("unknown intersection `{x}`"),
                    );
                }
            }
            if let Some(n) = &l.left {
                lane_ref(
                    &mut unknown,
                    &lane_ids,
                    p.field("left").field("lane"),
                    &n.lane,
                );
            }
            if let Some(n) = &l.right {
                lane_ref(
                    &mut unknown,
                    &lane_ids,
                    p.field("right").field("lane"),
                    &n.lane,
                );
            }
        }
        let mut ids = HashSet::new();
        let crosswalks = map.field("crosswalks");
        for (i, c) in m.crosswalks.iter().enumerate() {
            let p = crosswalks.index(i);
            if !ids.insert(("crosswalk", c.id.as_str())) {
                self.push(p.field("id"), format!("duplicate crosswalk id `{}`", c.id));
            }
            self.polyline(p.field("polygon"), &c.polygon, 3);
        }
        let intersections = map.field("intersections");
        for (i, x) in m.intersections.iter().enumerate() {
            let p = intersections.index(i);
            if !ids.insert(("intersection", x.id.as_str())) {
                self.push(
                    p.field("id"),
                    format!("duplicate intersection id `{}`", x.id),
                );
            }
            for (j, l) in x.lanes.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("lanes").index(j), l);
            }
            if let Some(poly) = &x.polygon {
                self.polyline(p.field("polygon"), poly, 3);
            }
        }
        let stop_lines = map.field("stop_lines");
        for (i, s) in m.stop_lines.iter().enumerate() {
            let p = stop_lines.index(i);
            if !ids.insert(("stop_line", s.id.as_str())) {
                self.push(p.field("id"), format!("duplicate stop line id `{}`", s.id));
            }
            lane_ref(&mut unknown, &lane_ids, p.field("lane"), &s.lane);
            self.polyline(p.field("points"), &s.points, 2);
        }
        let traffic_lights = map.field("traffic_lights");
        for (i, t) in m.traffic_lights.iter().enumerate() {
            let p = traffic_lights.index(i);
            if !ids.insert(("traffic_light", t.id.as_str())) {
                self.push(
                    p.field("id"),
                    format!("duplicate traffic light id `{}`", t.id),
                );
            }
            for (j, l) in t.lanes.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("lanes").index(j), l);
            }
            if let Some(pos) = &t.position {
                self.point(p.field("position"), pos);
            }
            let mut seen = HashSet::new();
            for (j, st) in t.states.iter().enumerate() {
                if !frames.contains(&st.frame) {
                    self.push(
                        p.field("states").index(j).field("frame"),
                        format!("frame {} is not among `frames`", st.frame),
                    );
                }
                if !seen.insert(st.frame) {
                    self.push(
                        p.field("states").index(j).field("frame"),
                        format!("second light state for frame {}", st.frame),
                    );
                }
            }
        }
        let traffic_signs = map.field("traffic_signs");
        for (i, t) in m.traffic_signs.iter().enumerate() {
            let p = traffic_signs.index(i);
            if !ids.insert(("traffic_sign", t.id.as_str())) {
                self.push(
                    p.field("id"),
                    format!("duplicate traffic sign id `{}`", t.id),
                );
            }
            if let Some(v) = t.value {
                self.within(p.field("value"), v, Limit::Value);
            }
            for (j, l) in t.lanes.iter().enumerate() {
                lane_ref(&mut unknown, &lane_ids, p.field("lanes").index(j), l);
            }
            if let Some(pos) = &t.position {
                self.point(p.field("position"), pos);
            }
        }
        self.issues.extend(unknown);
    }
}

/// Checks a lane reference; an unknown lane's issue goes to `unknown`.
fn lane_ref(unknown: &mut Vec<Issue>, lanes: &HashMap<&str, usize>, path: Path, id: &str) {
    if !lanes.contains_key(id) {
        unknown.push(Issue {
            path: path.to_string(),
            problem: format!("unknown lane `{id}`"),
        });
    }
}
