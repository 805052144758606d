//! Map relations the adapter measures from the map when the map does not state them:
//! `merges_into` (lane drops and converging lanes) and `yields_to` (priority signs at
//! intersections and merges). docs/scene-facts.md §2 documents the criteria; they read lane
//! topology, lane geometry and traffic signs only, never traffic, so every importer (and a
//! hand-made map) gets the same relations from the same map.
//!
//! A lane whose `merges_into` the scene states keeps exactly that target (nothing is derived
//! for it); `yields_to` the scene states is asserted besides the derived ones.

use super::geometry::{cross, v, wrap, Polyline, V2};
use crate::format::{Lane, LaneKind, Map, SignKind};
use std::collections::{BTreeSet, HashMap};

/// Converging lanes: the point of each lane's centreline this far before its end (or its
/// start, when the lane is shorter) is compared with the shared successor's line (through its
/// start along its mean direction over its first `MERGE_PROBE`) extended backwards, m.
pub const MERGE_PROBE: f64 = 30.0;
/// Converging lanes: the merging lane's probe point lies at least this much farther from the
/// successor's extended centreline than the through lane's, m (a quarter of a 4 m lane: a
/// clear side step, well above the drift of digitised centrelines).
pub const MERGE_OFFSET_MIN: f64 = 1.0;
/// Converging lanes: a lane's direction over its last `MERGE_PROBE` differs from the
/// successor's over its first `MERGE_PROBE` by less than this, rad (30°): lanes that run side by side into one, not a turn that joins a
/// road.
pub const MERGE_MAX_ANGLE: f64 = std::f64::consts::PI / 6.0;
/// Lane drop: the neighbour (with its successors) goes on at least this far beyond the point
/// beside the dropped lane's end, m; lanes that end together (the map's edge) do not merge.
pub const LANE_DROP_CONTINUE: f64 = 20.0;

/// Priority signs: a sign on a lane up to this far before an approach lane (along its
/// predecessors, not through another intersection) still applies on the approach, m: maps
/// place priority-road signs where the road begins, not at each junction.
pub const SIGN_REACH: f64 = 100.0;

/// Approach sides at unsigned junctions: another approach lane whose direction at its end
/// differs from a lane's by more than this and less than `π - APPROACH_SIDE_MIN_ANGLE` enters
/// from one side of it, rad (45°: halfway between straight on and square; nearer straight on
/// it runs the same way or comes towards the lane, and neither is a side).
pub const APPROACH_SIDE_MIN_ANGLE: f64 = std::f64::consts::FRAC_PI_4;

/// Lane pairs by index: `(l1, l2)`.
type LanePairs = Vec<(usize, usize)>;

/// Lane pairs by id: `(l1, l2)`.
pub type IdPairs<'m> = Vec<(&'m str, &'m str)>;

/// The merge and priority relations of a map, by lane index (`map.lanes` order), sorted and
/// without repeats: the scene's stated ones and the measured ones.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MapRelations {
    /// `(l1, l2)`: lane l1 ends by merging into lane l2.
    pub merges_into: Vec<(usize, usize)>,
    /// `(l1, l2)`: traffic on l1 gives way to traffic on l2.
    pub yields_to: Vec<(usize, usize)>,
    /// `(l1, l2)`: approach lanes of one intersection without traffic lights and without
    /// priority signs (stop, yield, priority road) on its approaches; l1 enters it from the
    /// right of l2 (by their directions at their ends). `approaches_from_left_of` is the
    /// reverse pair.
    pub approaches_from_right_of: Vec<(usize, usize)>,
}

impl MapRelations {
    /// `merges_into` and `yields_to` as lane ids, for tests and reports.
    pub fn ids<'m>(&self, map: &'m Map) -> (IdPairs<'m>, IdPairs<'m>) {
        let id = |&(a, b): &(usize, usize)| (map.lanes[a].id.as_str(), map.lanes[b].id.as_str());
        (
            self.merges_into.iter().map(id).collect(),
            self.yields_to.iter().map(id).collect(),
        )
    }
}

/// A lane that carries traffic that can merge or give way (not a sidewalk or parking row).
fn is_road(l: &Lane) -> bool {
    !matches!(l.kind, LaneKind::Sidewalk | LaneKind::Parking)
}

fn centre(l: &Lane) -> Polyline {
    Polyline::new(l.centerline.iter().map(|&p| v(p)).collect())
}

/// Direction from the first to the last centreline point, rad.
fn chord_heading(l: &Lane) -> f64 {
    let (a, b) = (
        v(l.centerline[0]),
        v(*l.centerline.last().expect("two points")),
    );
    let t = b - a;
    t.y.atan2(t.x)
}

/// Direction of a lane's last `MERGE_PROBE` of centreline (its whole length when shorter),
/// from the point there to its end, rad.
fn end_heading(l: &Lane) -> f64 {
    let line = centre(l);
    let (a, _) = line.at((line.length() - MERGE_PROBE).max(0.0));
    let b = v(*l.centerline.last().expect("two points"));
    let t = b - a;
    if t.norm() < 1e-9 {
        return chord_heading(l);
    }
    t.y.atan2(t.x)
}

/// The stated and the measured `merges_into` and `yields_to` of `map`.
pub fn map_relations(map: &Map) -> MapRelations {
    let index: HashMap<&str, usize> = map
        .lanes
        .iter()
        .enumerate()
        .map(|(i, l)| (l.id.as_str(), i))
        .collect();
    let idx = |id: &str| index.get(id).copied();
    let mut merges: BTreeSet<(usize, usize)> = BTreeSet::new();
    let mut yields: BTreeSet<(usize, usize)> = BTreeSet::new();
    for (i, l) in map.lanes.iter().enumerate() {
        if let Some(j) = l.merges_into.as_deref().and_then(idx) {
            merges.insert((i, j));
        }
        for y in &l.yields_to {
            if let Some(j) = idx(y) {
                yields.insert((i, j));
            }
        }
    }
    let stated: Vec<bool> = map.lanes.iter().map(|l| l.merges_into.is_some()).collect();
    for (a, b) in derived_merges(map, &idx) {
        if !stated[a] && a != b {
            merges.insert((a, b));
        }
    }
    let merges_now: Vec<(usize, usize)> = merges.iter().copied().collect();
    let (derived, sides) = derived_yields_and_sides(map, &idx, &merges_now);
    for (a, b) in derived {
        if a != b {
            yields.insert((a, b));
        }
    }
    // Sorted and once each: a lane can approach two intersections with the same other lane.
    let sides: BTreeSet<(usize, usize)> = sides.into_iter().collect();
    MapRelations {
        merges_into: merges.into_iter().collect(),
        yields_to: yields.into_iter().collect(),
        approaches_from_right_of: sides.into_iter().collect(),
    }
}

/// `merges_into` measured from the map: converging lanes and lane drops (docs/scene-facts.md
/// §2). Connectors inside intersections are left to `conflicts_with`.
fn derived_merges(map: &Map, idx: &dyn Fn(&str) -> Option<usize>) -> Vec<(usize, usize)> {
    let lanes = &map.lanes;
    let eligible = |l: &Lane| is_road(l) && l.intersection.is_none();
    let mut out = Vec::new();
    // 1. Converging lanes: two or more lanes that run side by side into one successor. The
    //    through lane is the one whose centreline, MERGE_PROBE before its end, lies nearest
    //    the successor's centreline extended backwards; each lane at least MERGE_OFFSET_MIN
    //    farther out merges into it.
    let mut feeders: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, l) in lanes.iter().enumerate() {
        if !eligible(l) {
            continue;
        }
        for s in &l.successors {
            if let Some(c) = idx(s) {
                if eligible(&lanes[c]) {
                    let f = feeders.entry(c).or_default();
                    if !f.contains(&i) {
                        f.push(i);
                    }
                }
            }
        }
    }
    let mut joints: Vec<(usize, Vec<usize>)> = feeders.into_iter().collect();
    joints.sort();
    for (c, feed) in joints {
        // The successor's line: through its start along its mean direction over its first
        // MERGE_PROBE (one short first segment of a digitised centreline tilts too much).
        let next = centre(&lanes[c]);
        let (o, _) = next.at(0.0);
        let (p, _) = next.at(MERGE_PROBE.min(next.length()));
        let h0 = chord_heading(&lanes[c]);
        let t = (p - o)
            .try_normalize(1e-9)
            .unwrap_or(V2::new(h0.cos(), h0.sin()));
        let h = t.y.atan2(t.x);
        // Converging lanes only: lanes that meet the successor at an angle are turns.
        let feed: Vec<usize> = feed
            .into_iter()
            .filter(|&i| wrap(end_heading(&lanes[i]) - h).abs() < MERGE_MAX_ANGLE)
            .collect();
        if feed.len() < 2 {
            continue;
        }
        let offsets: Vec<(usize, f64)> = feed
            .iter()
            .map(|&i| {
                let line = centre(&lanes[i]);
                let (p, _) = line.at((line.length() - MERGE_PROBE).max(0.0));
                (i, cross(t, p - o).abs())
            })
            .collect();
        let Some(&(through, best)) = offsets.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
            continue;
        };
        let aside: Vec<usize> = offsets
            .iter()
            .filter(|&&(_, off)| off >= best + MERGE_OFFSET_MIN)
            .map(|&(i, _)| i)
            .collect();
        if aside.is_empty() {
            // No feeder is the through lane (a symmetric zip merge): each ends by merging
            // into the others.
            for &a in &feed {
                for &b in &feed {
                    if a != b {
                        out.push((a, b));
                    }
                }
            }
        } else {
            out.extend(aside.into_iter().map(|i| (i, through)));
        }
    }
    // 2. Lane drops: a lane that ends without successor beside a same-direction neighbour
    //    that goes on at least LANE_DROP_CONTINUE beyond that point merges into the lane of
    //    the neighbour's path beside its end.
    for (i, l) in lanes.iter().enumerate() {
        if !eligible(l) || !l.successors.is_empty() {
            continue;
        }
        let end = v(*l.centerline.last().expect("two points"));
        for j in same_direction_neighbours(map, i, idx) {
            if !eligible(&lanes[j]) {
                continue;
            }
            // The neighbour's path forward: it and its first successors, long enough to see
            // whether it goes on.
            let mut path = vec![j];
            let mut pts: Vec<V2> = lanes[j].centerline.iter().map(|&p| v(p)).collect();
            let mut starts = vec![0.0];
            let mut len = centre(&lanes[j]).length();
            while len < centre(&lanes[j]).project(end).s + LANE_DROP_CONTINUE + 1.0 {
                let last = *path.last().expect("non-empty");
                let Some(n) = lanes[last]
                    .successors
                    .iter()
                    .filter_map(|s| idx(s))
                    .find(|n| !path.contains(n) && *n != i)
                else {
                    break;
                };
                starts.push(len);
                len += centre(&lanes[n]).length();
                pts.extend(lanes[n].centerline.iter().map(|&p| v(p)));
                path.push(n);
            }
            let line = Polyline::new(pts);
            let at = line.project(end).s;
            if at < 0.0 || line.length() - at < LANE_DROP_CONTINUE {
                continue;
            }
            let k = starts.partition_point(|&s| s <= at).saturating_sub(1);
            out.push((i, path[k]));
        }
    }
    out
}

/// The same-direction neighbours of lane `i`, stated on either lane.
fn same_direction_neighbours(
    map: &Map,
    i: usize,
    idx: &dyn Fn(&str) -> Option<usize>,
) -> Vec<usize> {
    let l = &map.lanes[i];
    let mut out: Vec<usize> = [&l.left, &l.right]
        .into_iter()
        .flatten()
        .filter(|n| n.same_direction)
        .filter_map(|n| idx(&n.lane))
        .collect();
    for (j, m) in map.lanes.iter().enumerate() {
        let names_me = [&m.left, &m.right]
            .into_iter()
            .flatten()
            .any(|n| n.same_direction && n.lane == l.id);
        if names_me && !out.contains(&j) {
            out.push(j);
        }
    }
    out.retain(|&j| j != i);
    out
}

/// Lane `a` and the lanes before it whose end lies within [`SIGN_REACH`] of `a`'s start,
/// through predecessors that are no intersection's connectors.
fn upstream(
    map: &Map,
    a: usize,
    idx: &dyn Fn(&str) -> Option<usize>,
    connectors: &BTreeSet<usize>,
) -> Vec<usize> {
    let mut seen = vec![a];
    let mut queue = vec![(a, 0.0)];
    while let Some((l, gap)) = queue.pop() {
        for p in map.lanes[l].predecessors.iter().filter_map(|p| idx(p)) {
            if seen.contains(&p) || connectors.contains(&p) || gap > SIGN_REACH {
                continue;
            }
            seen.push(p);
            queue.push((p, gap + centre(&map.lanes[p]).length()));
        }
    }
    seen
}

/// What the signs on a lane say about its priority.
#[derive(Debug, Clone, Copy, Default)]
struct Signs {
    give_way: bool,
    priority: bool,
}

/// `yields_to` measured from traffic signs (docs/scene-facts.md §2):
/// - at an intersection without traffic lights, an approach lane (a lane leading into one of
///   its connectors from outside) with a stop or yield sign, or without a priority-road sign
///   where another approach has one, gives way (signs count on the approach, on its
///   connectors here and on the lanes up to [`SIGN_REACH`] before it) to every other approach lane of that
///   intersection that is not so marked, except its own same-direction neighbours;
/// - a lane with a stop or yield sign that merges into another gives way to it.
///
/// Second, at each intersection without traffic lights whose approaches carry no stop, yield
/// or priority-road sign, the pairs `(a, b)` of approach lanes where a enters from the right of
/// b: a's direction over its last [`MERGE_PROBE`] is b's turned to the left by more than
/// [`APPROACH_SIDE_MIN_ANGLE`] and less than its supplement (seen from b, traffic from the
/// right drives leftwards). A measurement, not a priority: who gives way there is traffic law.
fn derived_yields_and_sides(
    map: &Map,
    idx: &dyn Fn(&str) -> Option<usize>,
    merges: &[(usize, usize)],
) -> (LanePairs, LanePairs) {
    let lanes = &map.lanes;
    let mut signs = vec![Signs::default(); lanes.len()];
    for s in &map.traffic_signs {
        for l in s.lanes.iter().filter_map(|l| idx(l)) {
            match s.kind {
                SignKind::Stop | SignKind::Yield => signs[l].give_way = true,
                SignKind::PriorityRoad => signs[l].priority = true,
                _ => {}
            }
        }
    }
    let lit: BTreeSet<usize> = map
        .traffic_lights
        .iter()
        .flat_map(|t| t.lanes.iter().filter_map(|l| idx(l)))
        .collect();
    // Intersections by id: those of the map's list and those its lanes name.
    let mut connectors: std::collections::BTreeMap<&str, BTreeSet<usize>> = Default::default();
    for x in &map.intersections {
        let e = connectors.entry(x.id.as_str()).or_default();
        e.extend(x.lanes.iter().filter_map(|l| idx(l)));
    }
    for (i, l) in lanes.iter().enumerate() {
        if let Some(x) = &l.intersection {
            connectors.entry(x.as_str()).or_default().insert(i);
        }
    }
    let in_some_intersection: BTreeSet<usize> = connectors.values().flatten().copied().collect();
    let mut out = Vec::new();
    let mut sides = Vec::new();
    for members in connectors.values() {
        // Approach lanes, each with the signs on it and on its connectors into here.
        let mut approach: std::collections::BTreeMap<usize, Signs> = Default::default();
        for &c in members {
            for p in lanes[c].predecessors.iter().filter_map(|p| idx(p)) {
                if members.contains(&p) || !is_road(&lanes[p]) {
                    continue;
                }
                let mut found = signs[c];
                for u in upstream(map, p, idx, &in_some_intersection) {
                    found.give_way |= signs[u].give_way;
                    found.priority |= signs[u].priority;
                }
                let e = approach.entry(p).or_default();
                e.give_way |= found.give_way;
                e.priority |= found.priority;
            }
        }
        let signalised = members
            .iter()
            .chain(approach.keys())
            .any(|l| lit.contains(l));
        if signalised || approach.len() < 2 {
            continue;
        }
        if approach.values().all(|s| !s.give_way && !s.priority) {
            let heading: Vec<(usize, f64)> = approach
                .keys()
                .map(|&a| (a, end_heading(&lanes[a])))
                .collect();
            for &(a, ha) in &heading {
                for &(b, hb) in &heading {
                    let turn = wrap(ha - hb);
                    if a != b
                        && turn > APPROACH_SIDE_MIN_ANGLE
                        && turn < std::f64::consts::PI - APPROACH_SIDE_MIN_ANGLE
                    {
                        sides.push((a, b));
                    }
                }
            }
            continue;
        }
        let any_priority = approach.values().any(|s| s.priority);
        let minor = |s: &Signs| s.give_way || (any_priority && !s.priority);
        for (&a, sa) in &approach {
            if !minor(sa) {
                continue;
            }
            let beside = same_direction_neighbours(map, a, idx);
            for (&b, sb) in &approach {
                if b != a && !minor(sb) && !beside.contains(&b) {
                    out.push((a, b));
                }
            }
        }
    }
    for &(a, b) in merges {
        if signs[a].give_way {
            out.push((a, b));
        }
    }
    (out, sides)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{Intersection, Neighbour, TrafficLight, TrafficSign};

    fn lane(id: &str, pts: &[[f64; 2]]) -> Lane {
        Lane::new(id, pts.to_vec(), 3.5)
    }

    fn succ(map: &mut Map, a: &str, b: &str) {
        let ia = map.lanes.iter().position(|l| l.id == a).unwrap();
        let ib = map.lanes.iter().position(|l| l.id == b).unwrap();
        map.lanes[ia].successors.push(b.into());
        map.lanes[ib].predecessors.push(a.into());
    }

    type Pairs = Vec<(String, String)>;

    fn ids(map: &Map) -> (Pairs, Pairs) {
        let (m, y) = map_relations(map).ids(map);
        let own = |v: Vec<(&str, &str)>| {
            v.into_iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        };
        (own(m), own(y))
    }

    fn pair(a: &str, b: &str) -> (String, String) {
        (a.into(), b.into())
    }

    /// A two-lane road whose right lane tapers into the left one (a zip merge): both lead
    /// into lane `c`, which continues the left lane's line.
    fn zip(side_step: f64) -> Map {
        let mut map = Map::default();
        map.lanes.push(lane("left", &[[0.0, 0.0], [100.0, 0.0]]));
        map.lanes.push(lane(
            "right",
            &[[0.0, -side_step], [60.0, -side_step], [100.0, 0.0]],
        ));
        map.lanes.push(lane("c", &[[100.0, 0.0], [200.0, 0.0]]));
        succ(&mut map, "left", "c");
        succ(&mut map, "right", "c");
        map
    }

    #[test]
    fn converging_lane_merges_into_the_through_lane() {
        let (m, y) = ids(&zip(3.5));
        assert_eq!(m, vec![pair("right", "left")]);
        assert!(y.is_empty());
    }

    #[test]
    fn converging_lanes_without_a_side_step_merge_into_one_another() {
        // 0.8 m apart 30 m before the joint: below MERGE_OFFSET_MIN, no lane is the through
        // one, and both end (a symmetric zip merge); 1.2 m apart, the right lane merges.
        let (m, _) = ids(&zip(0.8 * 40.0 / 30.0));
        assert_eq!(m, vec![pair("left", "right"), pair("right", "left")]);
        let (m, _) = ids(&zip(1.2 * 40.0 / 30.0));
        assert_eq!(m, vec![pair("right", "left")]);
    }

    #[test]
    fn a_turn_joining_a_road_is_no_merge() {
        let mut map = zip(3.5);
        // The right lane comes in from the south at right angles.
        map.lanes[1].centerline = vec![[100.0, -100.0], [100.0, 0.0]];
        let (m, _) = ids(&map);
        assert!(m.is_empty(), "{m:?}");
    }

    #[test]
    fn a_ramp_that_comes_in_at_an_angle_and_runs_alongside_merges() {
        // From 31° off the road at its start (start to end), alongside over its last 40 m.
        let mut map = zip(3.5);
        map.lanes[1].centerline = vec![[0.0, -60.0], [20.0, -4.0], [60.0, -4.0], [100.0, 0.0]];
        assert_eq!(ids(&map).0, vec![pair("right", "left")]);
    }

    #[test]
    fn connectors_are_left_to_conflicts() {
        let mut map = zip(3.5);
        map.lanes[1].intersection = Some("x".into());
        assert!(ids(&map).0.is_empty());
    }

    fn drop_map(right_len: f64, left_len: f64) -> Map {
        let mut map = Map::default();
        let mut r = lane("r", &[[0.0, 0.0], [right_len, 0.0]]);
        r.left = Some(Neighbour {
            lane: "l".into(),
            same_direction: true,
        });
        map.lanes.push(r);
        map.lanes.push(lane("l", &[[0.0, 3.5], [left_len, 3.5]]));
        map
    }

    #[test]
    fn a_lane_that_ends_beside_a_continuing_neighbour_drops() {
        let (m, _) = ids(&drop_map(80.0, 150.0));
        assert_eq!(m, vec![pair("r", "l")]);
        // The neighbour goes on through a successor: the dropped lane merges into the lane
        // beside its end.
        let mut map = drop_map(80.0, 70.0);
        map.lanes.push(lane("l2", &[[70.0, 3.5], [200.0, 3.5]]));
        succ(&mut map, "l", "l2");
        assert_eq!(ids(&map).0, vec![pair("r", "l2")]);
    }

    #[test]
    fn lanes_ending_together_do_not_drop() {
        // The neighbour goes on 19 m, 21 m beyond the end: LANE_DROP_CONTINUE is 20 m.
        assert!(ids(&drop_map(80.0, 99.0)).0.is_empty());
        assert_eq!(ids(&drop_map(80.0, 101.0)).0, vec![pair("r", "l")]);
        // An oncoming neighbour is no merge target.
        let mut map = drop_map(80.0, 150.0);
        map.lanes[0].left.as_mut().unwrap().same_direction = false;
        assert!(ids(&map).0.is_empty());
    }

    #[test]
    fn a_stated_merge_wins() {
        let mut map = zip(3.5);
        map.lanes[1].merges_into = Some("c".into());
        assert_eq!(ids(&map).0, vec![pair("right", "c")]);
    }

    /// A T junction: the main road `w` → `e` through connector `we`, the side road `s`
    /// joining through `se`; `sign` on the side road.
    fn tee(sign: Option<SignKind>, main_sign: Option<SignKind>) -> Map {
        let mut map = Map::default();
        map.lanes.push(lane("w", &[[-100.0, 0.0], [-5.0, 0.0]]));
        map.lanes.push(lane("e_in", &[[100.0, 3.5], [5.0, 3.5]]));
        map.lanes.push(lane("s", &[[0.0, -100.0], [0.0, -5.0]]));
        map.lanes.push(lane("we", &[[-5.0, 0.0], [5.0, 0.0]]));
        map.lanes.push(lane("se", &[[0.0, -5.0], [5.0, 0.0]]));
        map.lanes.push(lane("ew", &[[5.0, 3.5], [-5.0, 3.5]]));
        map.lanes.push(lane("e", &[[5.0, 0.0], [100.0, 0.0]]));
        for (a, b) in [
            ("w", "we"),
            ("s", "se"),
            ("e_in", "ew"),
            ("we", "e"),
            ("se", "e"),
        ] {
            succ(&mut map, a, b);
        }
        for c in ["we", "se", "ew"] {
            let i = map.lanes.iter().position(|l| l.id == c).unwrap();
            map.lanes[i].intersection = Some("x".into());
        }
        map.intersections.push(Intersection {
            id: "x".into(),
            lanes: vec!["we".into(), "se".into(), "ew".into()],
            polygon: None,
        });
        let mut add = |id: &str, kind: SignKind, lanes: Vec<String>| {
            map.traffic_signs.push(TrafficSign {
                id: id.into(),
                kind,
                value: None,
                lanes,
                position: None,
            })
        };
        if let Some(k) = sign {
            add("side", k, vec!["s".into()]);
        }
        if let Some(k) = main_sign {
            add("main", k, vec!["w".into(), "e_in".into()]);
        }
        map
    }

    #[test]
    fn a_yield_sign_gives_way_to_the_other_approaches() {
        for k in [SignKind::Yield, SignKind::Stop] {
            let (m, y) = ids(&tee(Some(k), None));
            assert!(m.is_empty(), "{m:?}");
            assert_eq!(y, vec![pair("s", "w"), pair("s", "e_in")], "{k:?}");
        }
    }

    #[test]
    fn a_priority_road_sign_makes_the_others_give_way() {
        let (_, y) = ids(&tee(None, Some(SignKind::PriorityRoad)));
        assert_eq!(y, vec![pair("s", "w"), pair("s", "e_in")]);
    }

    #[test]
    fn a_priority_sign_upstream_still_applies() {
        // The priority-road sign stands on the lanes before the main approaches: 90 m before
        // `w` it still applies, 110 m before it no longer does.
        for (gap, applies) in [(90.0, true), (110.0, false)] {
            let mut map = tee(Some(SignKind::Yield), None);
            map.lanes
                .push(lane("w0", &[[-95.0 - gap - 10.0, 0.0], [-95.0 - gap, 0.0]]));
            map.lanes
                .push(lane("w1", &[[-95.0 - gap, 0.0], [-100.0, 0.0]]));
            succ(&mut map, "w0", "w1");
            succ(&mut map, "w1", "w");
            map.traffic_signs.push(TrafficSign {
                id: "p".into(),
                kind: SignKind::PriorityRoad,
                value: None,
                lanes: vec!["w0".into(), "e_in".into()],
                position: None,
            });
            // Where it no longer reaches `w`, `w` is a minor approach beside the marked
            // `e_in` too; the yield sign on the side road changes nothing then.
            let want = if applies {
                vec![pair("s", "w"), pair("s", "e_in")]
            } else {
                vec![pair("w", "e_in"), pair("s", "e_in")]
            };
            assert_eq!(ids(&map).1, want, "{gap}");
            map.traffic_signs.retain(|t| t.id != "side");
            let (_, y) = ids(&map);
            assert_eq!(y, want, "{gap}");
        }
    }

    #[test]
    fn no_signs_no_priority() {
        assert!(ids(&tee(None, None)).1.is_empty());
        // Other signs say nothing about priority.
        assert!(ids(&tee(Some(SignKind::SpeedLimit), None)).1.is_empty());
        // Everyone gives way (an all-way stop): no lane has priority over another.
        assert!(ids(&tee(Some(SignKind::Stop), Some(SignKind::Stop)))
            .1
            .is_empty());
    }

    #[test]
    fn traffic_lights_decide_instead_of_signs() {
        let mut map = tee(Some(SignKind::Yield), None);
        map.traffic_lights.push(TrafficLight {
            id: "t".into(),
            lanes: vec!["w".into()],
            position: None,
            states: vec![],
        });
        assert!(ids(&map).1.is_empty());
    }

    #[test]
    fn a_yield_sign_on_a_merging_lane_gives_way_to_its_target() {
        let mut map = zip(3.5);
        map.traffic_signs.push(TrafficSign {
            id: "y".into(),
            kind: SignKind::Yield,
            value: None,
            lanes: vec!["right".into()],
            position: None,
        });
        assert_eq!(ids(&map).1, vec![pair("right", "left")]);
    }
}
