//! Synthetic scenes for benchmarks: `agents` participants plus the ego on a four-lane road,
//! over `frames` frames at 2 Hz, asserted as docs/scene-facts.md says (entities, states,
//! kinematics, Frenet coordinates, look-ahead measures with no stop line within the horizon,
//! `in_lane`, `ahead_of` and `left_of` with the ego and between others inside the interaction
//! neighbourhood, `kerb_side_of` with the ego, `directly_ahead_of` with `gap_to_lead` and, as
//! everything is visible, `nearest_visible_ahead_of` naming the same lead), in right-hand
//! traffic (`RightHandTrafficFrame`, kerb-side and offside measures). Seeded, so every engine
//! sees the same scene.
//!
//! Facts naming a predicate the rule base lacks are counted in [`Scene::skipped`] rather than
//! failing, so the generator survives ontology edits; benchmarks print that count.

use drkl_ir::closure::{encode_fact, Row, Symbols};
use drkl_ir::{Fact, PredId, RuleBase, Value};

/// A scene as name-based facts, plus the same facts encoded for a given symbol table.
#[derive(Debug, Clone)]
pub struct Scene {
    pub facts: Vec<Fact>,
    /// Predicate names used by the generator but absent from the rule base.
    pub skipped: Vec<String>,
}

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f()
    }
}

struct Builder<'a> {
    rb: &'a RuleBase,
    facts: Vec<Fact>,
    skipped: Vec<String>,
}

impl Builder<'_> {
    fn add(&mut self, pred: &str, args: Vec<Value>) {
        match self.rb.pred_by_name(pred) {
            Some(p) => self.facts.push(Fact { pred: p, args }),
            None => {
                if !self.skipped.iter().any(|s| s == pred) {
                    self.skipped.push(pred.to_string());
                }
            }
        }
    }
    fn class(&mut self, c: &str, x: &str) {
        self.add(c, vec![ind(x)]);
    }
    fn obj(&mut self, p: &str, x: &str, y: &str) {
        self.add(p, vec![ind(x), ind(y)]);
    }
    fn data(&mut self, p: &str, x: &str, v: f64) {
        // Rounded to centimetres: realistic, and keeps values readable in dumps.
        self.add(p, vec![ind(x), Value::Num((v * 100.0).round() / 100.0)]);
    }
}

fn ind(s: &str) -> Value {
    Value::Ind(s.to_string())
}

/// The interaction neighbourhood of docs/scene-facts.md §4, as the scene adapter
/// (drkl_scene::adapter) applies it: longitudinal gap bound (m), its speed term (s), lateral
/// gap bound (m).
const INTERACTION_GAP_S: f64 = 50.0;
const INTERACTION_TIME_S: f64 = 4.0;
const INTERACTION_GAP_D: f64 = 7.5;

struct Agent {
    name: String,
    class: &'static str,
    vehicle: bool,
    lane: usize,
    s0: f64,
    d0: f64,
    v: f64,
    a: f64,
    length: f64,
    width: f64,
}

/// The scene: `agents` participants besides the ego, `frames` frames (`f0` current).
pub fn scene(rb: &RuleBase, agents: usize, frames: usize, seed: u64) -> Scene {
    let mut r = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut b = Builder {
        rb,
        facts: Vec::new(),
        skipped: Vec::new(),
    };
    const LANE_W: f64 = 3.5;
    for l in 0..4 {
        let lane = format!("lane_{l}");
        b.class("Lane", &lane);
        b.data("speed_limit", &lane, 27.78);
        b.data("lane_width", &lane, LANE_W);
        if l > 0 {
            b.obj("left_neighbour_lane", &format!("lane_{}", l - 1), &lane);
        }
    }
    let frame = |k: usize| {
        if k == 0 {
            "f0".to_string()
        } else {
            format!("f_{k}")
        }
    };
    for k in 0..frames {
        b.class("Frame", &frame(k));
        // Right-hand traffic, the scene format's default driving side.
        b.class("RightHandTrafficFrame", &frame(k));
        b.data("time_offset", &frame(k), -0.5 * k as f64);
        if k > 0 {
            b.obj("next_frame", &frame(k), &frame(k - 1));
        }
    }
    b.class("CurrentFrame", "f0");
    const KINDS: [(&str, bool, f64, f64); 8] = [
        ("Car", true, 4.5, 1.8),
        ("Car", true, 4.5, 1.8),
        ("Car", true, 4.6, 1.9),
        ("Truck", true, 12.0, 2.5),
        ("Van", true, 5.5, 2.0),
        ("Motorcycle", true, 2.2, 0.8),
        ("Pedestrian", false, 0.5, 0.5),
        ("Cyclist", false, 1.8, 0.6),
    ];
    let mut all = vec![Agent {
        name: "ego".into(),
        class: "EgoVehicle",
        vehicle: true,
        lane: 1,
        s0: 0.0,
        d0: 0.0,
        v: 12.0,
        a: 0.0,
        length: 4.6,
        width: 1.9,
    }];
    for i in 0..agents {
        let (class, vehicle, length, width) =
            KINDS[(r.f() * KINDS.len() as f64) as usize % KINDS.len()];
        let lane = (r.f() * 4.0) as usize % 4;
        let (v, d0) = if vehicle {
            (
                r.range(0.0, 30.0),
                (lane as f64 - 1.0) * LANE_W + r.range(-0.6, 0.6),
            )
        } else {
            (r.range(0.0, 2.0), r.range(-4.0, 12.0))
        };
        all.push(Agent {
            name: format!("{}_{i}", class.to_lowercase()),
            class,
            vehicle,
            lane,
            s0: r.range(-60.0, 120.0),
            d0,
            v,
            a: r.range(-6.0, 2.0),
            length,
            width,
        });
    }
    for ag in &all {
        b.class(ag.class, &ag.name);
        b.data("length", &ag.name, ag.length);
        b.data("width", &ag.name, ag.width);
    }
    for k in 0..frames {
        let t = -0.5 * k as f64;
        let f = frame(k);
        // Kinematics at time t (constant acceleration, speed kept ≥ 0).
        let states: Vec<(String, f64, f64, f64)> = all
            .iter()
            .map(|ag| {
                let v = (ag.v + ag.a * t).max(0.0);
                let s = ag.s0 + ag.v * t + 0.5 * ag.a * t * t;
                (format!("{}_at_{f}", ag.name), s, ag.d0 + 0.1 * t, v)
            })
            .collect();
        for (ag, (st, s, d, v)) in all.iter().zip(&states) {
            b.obj("has_state", &ag.name, st);
            b.obj("at_frame", st, &f);
            if ag.class != "EgoVehicle" {
                b.class("VisibleFromEgo", st);
            }
            b.data("speed", st, *v);
            b.data("longitudinal_velocity", st, *v);
            b.data("acceleration", st, ag.a);
            b.data("lateral_velocity", st, 0.1);
            // Right-hand traffic: the offside is the left.
            b.data("offside_lateral_velocity", st, 0.1);
            b.data("yaw_rate", st, 0.0);
            b.data("heading", st, 0.0);
            b.data("heading_to_lane", st, 0.0);
            b.data("position_x", st, *s);
            b.data("position_y", st, *d);
            b.data("route_s", st, *s);
            b.data("route_d", st, *d);
            let offset = d - (ag.lane as f64 - 1.0) * LANE_W;
            b.data("lane_offset", st, offset);
            b.data(
                "distance_to_left_lane_boundary",
                st,
                LANE_W / 2.0 - offset - ag.width / 2.0,
            );
            b.data(
                "distance_to_right_lane_boundary",
                st,
                LANE_W / 2.0 + offset - ag.width / 2.0,
            );
            b.data(
                "distance_to_left_road_edge",
                st,
                2.5 * LANE_W - d - ag.width / 2.0,
            );
            b.data(
                "distance_to_right_road_edge",
                st,
                1.5 * LANE_W + d - ag.width / 2.0,
            );
            // Right-hand traffic: the kerb side is the right, the offside the left.
            b.data(
                "distance_to_kerb_side_road_edge",
                st,
                1.5 * LANE_W + d - ag.width / 2.0,
            );
            b.data(
                "distance_to_offside_road_edge",
                st,
                2.5 * LANE_W - d - ag.width / 2.0,
            );
            b.data(
                "distance_to_drivable_area",
                st,
                if ag.vehicle { 0.0 } else { (d - 10.5).max(0.0) },
            );
            if ag.vehicle {
                b.obj("in_lane", st, &format!("lane_{}", ag.lane));
                for (p, v) in [
                    ("distance_to_stop_line", 150.0),
                    ("distance_to_controlling_stop_line", 150.0),
                    ("distance_to_intersection", 150.0),
                    ("distance_to_crosswalk", 150.0),
                    ("distance_to_lane_end", 150.0),
                    ("distance_to_dead_end", 150.0),
                ] {
                    b.data(p, st, v);
                }
                // The shape ahead as look-ahead points: the own lane's width, and one gentle
                // curve (radius 500 m) 120 m ahead.
                let w = format!("{st}_width_1");
                b.class("LaneWidthPoint", &w);
                b.obj("look_ahead_point_of", &w, st);
                b.data("point_distance", &w, 0.0);
                b.data("point_lane_width", &w, LANE_W);
                let k = format!("{st}_curve_1");
                b.class("CurvaturePoint", &k);
                b.obj("look_ahead_point_of", &k, st);
                b.data("point_distance", &k, 120.0);
                b.data("point_curvature", &k, 0.002);
            } else {
                b.data("distance_to_nearest_crosswalk", st, 40.0);
            }
        }
        // Geometric relations between the states of the frame: `ahead_of` / `left_of` with the
        // ego always, between others inside the interaction neighbourhood (scene-facts.md §4).
        let ego_speed = states[0].3;
        for (i, ai) in all.iter().enumerate() {
            let mut lead: Option<(usize, f64)> = None;
            // visible_vru_distance_ahead: the nearest pedestrian or cyclist (all visible here)
            // ahead within the 2 m near-path band, as the adapter measures it.
            let mut vru = 150.0f64;
            for (j, aj) in all.iter().enumerate() {
                if i == j {
                    continue;
                }
                let (si, sj) = (&states[i], &states[j]);
                let (half_l, half_w) = ((ai.length + aj.length) / 2.0, (ai.width + aj.width) / 2.0);
                let side_by_side = ai.vehicle && aj.vehicle && ai.lane.abs_diff(aj.lane) <= 1;
                let near = i == 0
                    || j == 0
                    || ((sj.1 - si.1).abs() - half_l
                        <= INTERACTION_GAP_S
                            .max(INTERACTION_TIME_S * si.3.max(sj.3).max(ego_speed))
                        && ((sj.2 - si.2).abs() - half_w <= INTERACTION_GAP_D || side_by_side));
                if sj.1 - si.1 > half_l {
                    if !aj.vehicle
                        && (sj.2 - si.2).abs() - ai.width / 2.0 < 2.0
                        && sj.1 - si.1 < vru
                    {
                        vru = sj.1 - si.1;
                    }
                    if near {
                        b.obj("ahead_of", &sj.0, &si.0);
                    }
                    let gap = sj.1 - si.1 - half_l;
                    if ai.vehicle
                        && aj.lane == ai.lane
                        && aj.vehicle
                        && lead.is_none_or(|(_, g)| gap < g)
                    {
                        lead = Some((j, gap));
                    }
                }
                if near && sj.2 - si.2 > half_w {
                    b.obj("left_of", &sj.0, &si.0);
                    // Right-hand traffic: the state on the right is on the kerb side (measured
                    // against the ego only, as the adapter does).
                    if i == 0 || j == 0 {
                        b.obj("kerb_side_of", &si.0, &sj.0);
                    }
                }
            }
            if ai.vehicle {
                let free = lead.map(|(_, g)| g.min(150.0)).unwrap_or(150.0);
                b.data("free_distance_ahead", &states[i].0, free);
                // Nothing is hidden here, so the clear distance is the free one.
                b.data("clear_distance_ahead", &states[i].0, free);
                b.data("visible_vru_distance_ahead", &states[i].0, vru);
                if let Some((j, gap)) = lead.filter(|(_, g)| *g <= 150.0) {
                    b.obj("directly_ahead_of", &states[j].0, &states[i].0);
                    // Everything is visible, so the lead is also the nearest visible entity.
                    b.obj("nearest_visible_ahead_of", &states[j].0, &states[i].0);
                    b.data("gap_to_lead", &states[i].0, gap);
                }
            }
        }
    }
    Scene {
        facts: b.facts,
        skipped: b.skipped,
    }
}

impl Scene {
    /// The facts encoded against `symbols` (interning the scene's names), for engines fed raw
    /// rows (the benchmarks, the Ascent comparison).
    pub fn encode(&self, rb: &RuleBase, symbols: &mut Symbols) -> Vec<(PredId, Row)> {
        self.facts
            .iter()
            .map(|f| {
                (
                    f.pred,
                    encode_fact(rb, symbols, f.pred, &f.args).expect("generated facts fit"),
                )
            })
            .collect()
    }
}
