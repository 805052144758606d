//! Checks that a parsed scene obeys the format's rules beyond its shape: finite numbers,
//! ordered and unique frames, an existing current frame with an ego state, unique ids and
//! references that resolve. All problems are collected, each with its field path.

use crate::error::Issue;
use crate::format::*;
use std::collections::{HashMap, HashSet};

/// Every problem of the scene, in document order; empty when the scene is valid.
pub fn validate(scene: &Scene) -> Vec<Issue> {
    let mut v = Validator::default();
    v.scene(scene);
    v.issues
}

#[derive(Default)]
struct Validator {
    issues: Vec<Issue>,
}

impl Validator {
    fn push(&mut self, path: impl Into<String>, problem: impl Into<String>) {
        self.issues.push(Issue {
            path: path.into(),
            problem: problem.into(),
        });
    }

    fn finite(&mut self, path: &str, x: f64) {
        if !x.is_finite() {
            self.push(path, format!("{x} is not a finite number"));
        }
    }

    fn positive(&mut self, path: &str, x: f64) {
        self.finite(path, x);
        if x.is_finite() && x <= 0.0 {
            self.push(path, format!("must be greater than 0, found {x}"));
        }
    }

    fn point(&mut self, path: &str, p: &Point) {
        self.finite(&format!("{path}[0]"), p[0]);
        self.finite(&format!("{path}[1]"), p[1]);
    }

    fn polyline(&mut self, path: &str, pts: &[Point], min: usize) {
        if pts.len() < min {
            self.push(
                path,
                format!("needs at least {min} points, found {}", pts.len()),
            );
        }
        for (i, p) in pts.iter().enumerate() {
            self.point(&format!("{path}[{i}]"), p);
        }
    }

    fn scene(&mut self, s: &Scene) {
        if s.version != FORMAT_VERSION {
            self.push(
                "version",
                format!(
                    "unsupported format version {}; this drkl reads version {FORMAT_VERSION}",
                    s.version
                ),
            );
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
        self.size("ego.size", &s.ego.size);
        self.states("ego.states", &s.ego.states, &frames);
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
        for (i, p) in s.ego.future.iter().enumerate() {
            let path = format!("ego.future[{i}]");
            self.finite(&format!("{path}.t"), p.t);
            self.point(&format!("{path}.position"), &p.position);
            self.finite(&format!("{path}.heading"), p.heading);
            if let Some(v) = &p.velocity {
                self.point(&format!("{path}.velocity"), v);
            }
            if let Some(prev) = last_t {
                if p.t.is_finite() && prev.is_finite() && p.t <= prev {
                    self.push(
                        format!("{path}.t"),
                        format!("timestamp {} is not after the previous one ({prev})", p.t),
                    );
                }
            }
            last_t = Some(p.t);
        }
        let mut ids: HashMap<u64, usize> = HashMap::new();
        for (i, a) in s.agents.iter().enumerate() {
            let path = format!("agents[{i}]");
            if let Some(first) = ids.insert(a.id, i) {
                self.push(
                    format!("{path}.id"),
                    format!("duplicate agent id {} (also agents[{first}])", a.id),
                );
            }
            self.size(&format!("{path}.size"), &a.size);
            if a.states.is_empty() {
                self.push(
                    format!("{path}.states"),
                    "an agent needs at least one state",
                );
            }
            self.states(&format!("{path}.states"), &a.states, &frames);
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
        for (i, f) in s.frames.iter().enumerate() {
            self.finite(&format!("frames[{i}].t"), f.t);
            if !seen.insert(f.id) {
                self.push(
                    format!("frames[{i}].id"),
                    format!("duplicate frame id {}", f.id),
                );
            }
            if i > 0 {
                let prev = s.frames[i - 1].t;
                if f.t.is_finite() && prev.is_finite() && f.t <= prev {
                    self.push(
                        format!("frames[{i}].t"),
                        format!(
                            "timestamps out of order: {} is not after frames[{}].t = {prev}",
                            f.t,
                            i - 1
                        ),
                    );
                }
            }
        }
        seen
    }

    fn size(&mut self, path: &str, s: &Size) {
        self.positive(&format!("{path}.length"), s.length);
        self.positive(&format!("{path}.width"), s.width);
        if let Some(h) = s.height {
            self.positive(&format!("{path}.height"), h);
        }
    }

    fn states(&mut self, path: &str, states: &[State], frames: &HashSet<i64>) {
        let mut seen = HashSet::new();
        let mut prev: Option<i64> = None;
        for (i, st) in states.iter().enumerate() {
            let p = format!("{path}[{i}]");
            if !frames.contains(&st.frame) {
                self.push(
                    format!("{p}.frame"),
                    format!("frame {} is not among `frames`", st.frame),
                );
            }
            if !seen.insert(st.frame) {
                self.push(
                    format!("{p}.frame"),
                    format!("second state for frame {}", st.frame),
                );
            } else if let Some(prev) = prev {
                if st.frame < prev {
                    self.push(
                        format!("{p}.frame"),
                        format!("states out of order: frame {} after frame {prev}", st.frame),
                    );
                }
            }
            prev = Some(st.frame);
            self.point(&format!("{p}.position"), &st.position);
            self.finite(&format!("{p}.heading"), st.heading);
            self.point(&format!("{p}.velocity"), &st.velocity);
            if let Some(a) = &st.acceleration {
                self.point(&format!("{p}.acceleration"), a);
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
        let known = |id: &str| lane_ids.contains_key(id);
        let mut refs: Vec<(String, String)> = Vec::new();
        for (i, l) in m.lanes.iter().enumerate() {
            let p = format!("map.lanes[{i}]");
            self.polyline(&format!("{p}.centerline"), &l.centerline, 2);
            self.positive(&format!("{p}.width"), l.width);
            if let Some(b) = &l.left_boundary {
                self.polyline(&format!("{p}.left_boundary"), b, 2);
            }
            if let Some(b) = &l.right_boundary {
                self.polyline(&format!("{p}.right_boundary"), b, 2);
            }
            if let Some(v) = l.speed_limit {
                self.positive(&format!("{p}.speed_limit"), v);
            }
            for (j, s) in l.successors.iter().enumerate() {
                refs.push((format!("{p}.successors[{j}]"), s.clone()));
            }
            for (j, s) in l.predecessors.iter().enumerate() {
                refs.push((format!("{p}.predecessors[{j}]"), s.clone()));
            }
            if let Some(m) = &l.merges_into {
                refs.push((format!("{p}.merges_into"), m.clone()));
            }
            for (j, y) in l.yields_to.iter().enumerate() {
                refs.push((format!("{p}.yields_to[{j}]"), y.clone()));
            }
            if let Some(x) = &l.intersection {
                if m.intersections.iter().all(|i| &i.id != x) {
                    self.push(
                        format!("{p}.intersection"),
                        format!("unknown intersection `{x}`"),
                    );
                }
            }
            if let Some(n) = &l.left {
                refs.push((format!("{p}.left.lane"), n.lane.clone()));
            }
            if let Some(n) = &l.right {
                refs.push((format!("{p}.right.lane"), n.lane.clone()));
            }
        }
        let mut ids = HashSet::new();
        for (i, c) in m.crosswalks.iter().enumerate() {
            let p = format!("map.crosswalks[{i}]");
            if !ids.insert(("crosswalk", c.id.as_str())) {
                self.push(
                    format!("{p}.id"),
                    format!("duplicate crosswalk id `{}`", c.id),
                );
            }
            self.polyline(&format!("{p}.polygon"), &c.polygon, 3);
        }
        for (i, x) in m.intersections.iter().enumerate() {
            let p = format!("map.intersections[{i}]");
            if !ids.insert(("intersection", x.id.as_str())) {
                self.push(
                    format!("{p}.id"),
                    format!("duplicate intersection id `{}`", x.id),
                );
            }
            for (j, l) in x.lanes.iter().enumerate() {
                refs.push((format!("{p}.lanes[{j}]"), l.clone()));
            }
            if let Some(poly) = &x.polygon {
                self.polyline(&format!("{p}.polygon"), poly, 3);
            }
        }
        for (i, s) in m.stop_lines.iter().enumerate() {
            let p = format!("map.stop_lines[{i}]");
            if !ids.insert(("stop_line", s.id.as_str())) {
                self.push(
                    format!("{p}.id"),
                    format!("duplicate stop line id `{}`", s.id),
                );
            }
            refs.push((format!("{p}.lane"), s.lane.clone()));
            self.polyline(&format!("{p}.points"), &s.points, 2);
        }
        for (i, t) in m.traffic_lights.iter().enumerate() {
            let p = format!("map.traffic_lights[{i}]");
            if !ids.insert(("traffic_light", t.id.as_str())) {
                self.push(
                    format!("{p}.id"),
                    format!("duplicate traffic light id `{}`", t.id),
                );
            }
            for (j, l) in t.lanes.iter().enumerate() {
                refs.push((format!("{p}.lanes[{j}]"), l.clone()));
            }
            if let Some(pos) = &t.position {
                self.point(&format!("{p}.position"), pos);
            }
            let mut seen = HashSet::new();
            for (j, st) in t.states.iter().enumerate() {
                if !frames.contains(&st.frame) {
                    self.push(
                        format!("{p}.states[{j}].frame"),
                        format!("frame {} is not among `frames`", st.frame),
                    );
                }
                if !seen.insert(st.frame) {
                    self.push(
                        format!("{p}.states[{j}].frame"),
                        format!("second light state for frame {}", st.frame),
                    );
                }
            }
        }
        for (i, t) in m.traffic_signs.iter().enumerate() {
            let p = format!("map.traffic_signs[{i}]");
            if !ids.insert(("traffic_sign", t.id.as_str())) {
                self.push(
                    format!("{p}.id"),
                    format!("duplicate traffic sign id `{}`", t.id),
                );
            }
            if let Some(v) = t.value {
                self.finite(&format!("{p}.value"), v);
            }
            for (j, l) in t.lanes.iter().enumerate() {
                refs.push((format!("{p}.lanes[{j}]"), l.clone()));
            }
            if let Some(pos) = &t.position {
                self.point(&format!("{p}.position"), pos);
            }
        }
        for (path, id) in refs {
            if !known(&id) {
                self.push(path, format!("unknown lane `{id}`"));
            }
        }
    }
}
