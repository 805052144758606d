#!/usr/bin/env python3
"""Writes the example scenes of examples/scenes/ (docs/scene-format.md, version 1; the
left-hand-traffic scenes version 2).

One scene per risk type of RISK_CATALOGUE §4.4 (27), plus the paper's qualitative case and a
few near misses. Each scene `<id>.json` has a sidecar `<id>.expect.json`:

    {"scene": "<id>", "rule": "<risk rule the scene is built for>",
     "expected": [risk types that must be derived, as poses_risk_to(x, ego)],
     "absent":   [risk types that must not be derived]}

Every scene is synthetic: straight roads along +x (right-hand traffic, lanes 3.5 m wide), the
current frame at t = 2 s and four history frames at 2 Hz. Agents move with constant
acceleration, so their history is computed backwards from the current state. The `*_lht` scenes
are left-hand traffic (`"driving_side": "left"`): `mirrored` reflects a right-hand scene across
the road axis, so each means the same risk with the sides swapped, and the `n4`/`n5` near misses
keep a right-hand scene's geometry but state left-hand traffic, where its hazard does not apply.

Run from the repository root: `python3 examples/scenes/generate.py`. The test
`tests/examples_scenes.rs` runs every scene through the adapter and the rule base.
"""

import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
FRAMES = [{"id": i, "t": i * 0.5} for i in range(5)]
NOW = 4
ALL_TYPES = [
    "lead_vehicle_stopped_risk", "lead_vehicle_braking_risk", "slower_lead_closing_risk",
    "insufficient_headway_risk", "cut_in_risk", "cut_out_revealed_obstacle_risk",
    "lane_change_conflict_risk", "junction_crossing_conflict_risk",
    "pedestrian_crossing_risk", "vru_longitudinal_risk", "cyclist_conflict_risk",
    "turning_into_vru_risk",
    "overspeed_risk", "curve_speed_risk", "traffic_signal_risk", "stop_yield_control_risk",
    "merge_conflict_risk", "lane_narrowing_risk", "work_zone_obstacle_risk", "blocked_lane_risk",
    "queue_tail_risk", "road_edge_departure_risk", "oncoming_encroachment_risk",
    "occluded_crosswalk_risk", "blind_spot_risk", "occluded_junction_risk",
    "inferred_hidden_hazard_risk",
]

CAR = {"length": 4.5, "width": 1.8}
EGO = {"length": 4.6, "width": 1.9}


def track(x, y, v, a=0.0, vy=0.0, heading=0.0, frames=range(5), stop_at=None):
    """States of a point moving with speed v and longitudinal acceleration a along `heading`
    (lateral speed vy to its left) whose current state (t = 2 s) is at (x, y).
    `stop_at`: the speed never goes below 0 (a stopped vehicle stays stopped)."""
    c, s = math.cos(heading), math.sin(heading)
    out = []
    for f in frames:
        t = f * 0.5 - 2.0
        vt = v + a * t
        lon = v * t + 0.5 * a * t * t
        if vt < 0.0:
            # Came to rest at time t0 = -v / a (a < 0 going back never happens; a > 0 would).
            vt = 0.0
        lat = vy * t
        px, py = x + c * lon - s * lat, y + s * lon + c * lat
        vx_, vy_ = c * vt - s * vy, s * vt + c * vy
        st = {"frame": f, "position": [round(px, 4), round(py, 4)], "heading": heading,
              "velocity": [round(vx_, 4), round(vy_, 4)]}
        if a != 0.0:
            st["acceleration"] = [round(c * a, 4), round(s * a, 4)]
        out.append(st)
    return out


def swerve(states, vy):
    """The same track with a sudden lateral speed vy (left positive) at the current frame."""
    states[-1]["velocity"][1] = vy
    return states


def stopped(x, y, heading=0.0, frames=range(5)):
    return [{"frame": f, "position": [x, y], "heading": heading, "velocity": [0.0, 0.0]}
            for f in frames]


def lane(id_, y, x0=-100.0, x1=300.0, width=3.5, **kw):
    """A straight lane along +x at lateral position y (or along -x when x0 > x1)."""
    out = {"id": id_, "centerline": [[x0, y], [x1, y]], "width": width}
    out.update(kw)
    return out


def left(id_, same=True):
    return {"lane": id_, "same_direction": same}


def agent(id_, category, states, size=CAR):
    return {"id": id_, "category": category, "size": size, "states": states}


def scene(id_, ego_states, agents, lanes, route_lanes, command="follow_lane", **map_extra):
    m = {"lanes": lanes}
    m.update(map_extra)
    return {
        "version": 1,
        "id": id_,
        "source": {"dataset": "synthetic", "note": "examples/scenes/generate.py"},
        "frames": FRAMES,
        "current_frame": NOW,
        "ego": {"size": EGO, "states": ego_states},
        "agents": agents,
        "map": m,
        "route": {"command": command, "lanes": route_lanes},
    }


def two_lanes(limit=None):
    """lane 1 (ego, y = 0) and its left neighbour lane 2 (y = 3.5), same direction."""
    extra = {"speed_limit": limit} if limit else {}
    return [lane("1", 0.0, left=left("2"), **extra), lane("2", 3.5, right=left("1"), **extra)]


def with_oncoming():
    """lane 1 (ego, y = 0) and the oncoming lane 9 (y = 3.5, driving -x)."""
    return [lane("1", 0.0, left=left("9", False)),
            lane("9", 3.5, x0=300.0, x1=-100.0, left=left("1", False))]


def mirrored(body, id_):
    """`body` reflected across the x axis as a left-hand-traffic scene named `id_`: every y,
    heading and lateral velocity negated, left and right swapped (lane neighbours, turns,
    route commands)."""
    swap = {"turn_left": "turn_right", "turn_right": "turn_left",
            "change_lane_left": "change_lane_right", "change_lane_right": "change_lane_left",
            "left": "right", "right": "left"}

    def point(p):
        return [p[0], -p[1] if p[1] != 0.0 else 0.0]

    def walk(x):
        if isinstance(x, list):
            return [walk(v) for v in x]
        if not isinstance(x, dict):
            return x
        out = {}
        for k, v in x.items():
            if k in ("position", "velocity", "acceleration"):
                out[k] = point(v)
            elif k == "heading":
                out[k] = -v if v != 0.0 else 0.0
            elif k in ("centerline", "left_boundary", "right_boundary", "polygon", "points"):
                out[{"left_boundary": "right_boundary",
                     "right_boundary": "left_boundary"}.get(k, k)] = [point(p) for p in v]
            elif k in ("left", "right"):
                out[swap[k]] = walk(v)
            elif k in ("turn", "command"):
                out[k] = swap.get(v, v)
            else:
                out[k] = walk(v)
        return out

    m = walk(body)
    m["version"] = 2
    m["id"] = id_
    m["driving_side"] = "left"
    return m


def left_hand(body, id_):
    """`body` as it is, but stated as left-hand traffic."""
    m = dict(body, version=2, id=id_, driving_side="left")
    return m


SCENES = []


def add(id_, rule, expected, doc, body):
    SCENES.append((id_, rule, expected, doc, body))


# ---- A. vehicle interaction --------------------------------------------------------------

add("a1_lead_stopped_at_red", "lead_vehicle_stopped_ahead",
    ["lead_vehicle_stopped_risk", "traffic_signal_risk"],
    "A car waits at a red light 25 m ahead in the ego lane; the ego still drives 12 m/s "
    "(and, 2.8 s from the red light's line, does not brake for it).",
    scene("a1_lead_stopped_at_red", track(0.0, 0.0, 12.0),
          [agent(1, "car", stopped(30.0, 0.0))],
          two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[36.0, -1.75], [36.0, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))

add("a2_lead_hard_braking", "lead_vehicle_hard_braking",
    ["lead_vehicle_braking_risk", "inferred_hidden_hazard_risk"],
    "The car 20 m ahead brakes hard at -5 m/s^2 for a slowing truck that it hides from the ego; "
    "the ego follows at 15 m/s. The braking has no cause the ego sees, so the hidden-hazard rule "
    "fires too.",
    scene("a2_lead_hard_braking", track(0.0, 0.0, 15.0),
          [agent(1, "car", track(24.55, 0.0, 10.0, a=-5.0)),
           agent(2, "truck", track(45.0, 0.0, 6.0, a=-3.0), {"length": 10.0, "width": 2.5})],
          two_lanes(), ["1"]))

add("a3_slower_truck_ahead", "slower_lead_closing", ["slower_lead_closing_risk"],
    "A truck at a constant 13 m/s is 40 m ahead of the ego at 25 m/s.",
    scene("a3_slower_truck_ahead", track(0.0, 0.0, 25.0),
          [agent(1, "truck", track(47.3, 0.0, 13.0), {"length": 10.0, "width": 2.5})],
          two_lanes(), ["1"]))

add("a4_tailgating", "ego_tailgating_lead", ["insufficient_headway_risk"],
    "The ego follows a car at 20 m/s with a 12 m gap (0.6 s).",
    scene("a4_tailgating", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(16.55, 0.0, 20.0))],
          two_lanes(), ["1"]))

add("a5_cut_in", "cut_in_short_ttc",
    ["cut_in_risk", "insufficient_headway_risk", "slower_lead_closing_risk"],
    "A car moving 15 m/s has just cut in from the left lane 12 m ahead of the ego at 20 m/s "
    "(also a 0.6 s headway to a lead 5 m/s slower).",
    scene("a5_cut_in", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(16.55, 1.0, 15.0, vy=-2.0))],
          two_lanes(), ["1"]))

def cut_out_reveals(id_, revealed):
    """The A6 layout: the ego at 16 m/s behind a lead at 15 m/s that swerves into the left
    lane, revealing `revealed` (agent 2) standing in the ego lane."""
    return scene(id_, track(0.0, 0.0, 16.0),
                 [agent(1, "car", track(20.0, 2.6, 15.0, vy=2.0)), revealed],
                 two_lanes(), ["1"])


add("a6_cut_out_reveals_stopped", "cut_out_reveals_stopped_vehicle",
    ["cut_out_revealed_obstacle_risk", "lead_vehicle_stopped_risk", "blocked_lane_risk"],
    "The lead swerves into the left lane and reveals a car stopped 40 m ahead of the ego "
    "(a stopped lead 2.5 s away that blocks the lane, too).",
    cut_out_reveals("a6_cut_out_reveals_stopped", agent(2, "car", stopped(44.55, 0.0))))

add("a7_lane_change_into_fast_car", "ego_lane_change_rear_conflict",
    ["lane_change_conflict_risk"],
    "The ego is told to change left while a car closes at 22 m/s 16 m behind in that lane.",
    scene("a7_lane_change_into_fast_car", track(0.0, 0.0, 15.0),
          [agent(1, "car", track(-16.0, 3.5, 22.0))],
          two_lanes(), ["1", "2"], command="change_lane_left"))


def crossroads(signal=False, ego_yields=False):
    """A four-way junction at x = 40: ego road along +x (lanes 1 → 3 → 5), crossing road along
    +y at x = 40 (lanes 11 → 13 → 15). Connectors 3 and 13 lie in intersection 1. With
    `ego_yields`, a yield sign stands on lane 1."""
    lanes = [
        lane("1", 0.0, x0=-100.0, x1=30.0, successors=["3"]),
        lane("3", 0.0, x0=30.0, x1=50.0, predecessors=["1"], successors=["5"],
             intersection="1", turn="straight"),
        lane("5", 0.0, x0=50.0, x1=300.0, predecessors=["3"]),
        {"id": "11", "centerline": [[40.0, -45.0], [40.0, -10.0]], "width": 3.5,
         "successors": ["13"]},
        {"id": "13", "centerline": [[40.0, -10.0], [40.0, 10.0]], "width": 3.5,
         "predecessors": ["11"], "successors": ["15"], "intersection": "1", "turn": "straight"},
        {"id": "15", "centerline": [[40.0, 10.0], [40.0, 200.0]], "width": 3.5,
         "predecessors": ["13"]},
    ]
    extra = {"intersections": [{"id": "1", "lanes": ["3", "13"]}]}
    if ego_yields:
        # A yield sign on the ego's approach: the adapter measures yields_to(1, 11) from it.
        extra["traffic_signs"] = [{"id": "1", "kind": "yield", "lanes": ["1"]}]
    if signal:
        extra["traffic_lights"] = [{"id": "1", "lanes": ["1"],
                                    "states": [{"frame": f, "state": "green"} for f in range(5)]}]
    return lanes, extra


lanes_x, extra_x = crossroads()
add("a8_straight_crossing_path", "straight_crossing_path_conflict",
    ["junction_crossing_conflict_risk"],
    "A car crosses the junction ahead from the right at 10 m/s; both reach the crossing point within 0.2 s.",
    scene("a8_straight_crossing_path", track(0.0, 0.0, 12.0),
          [agent(1, "car", track(40.0, -35.0, 10.0, heading=math.pi / 2))],
          lanes_x, ["1", "3", "5"], **extra_x))

# ---- B. vulnerable road users ------------------------------------------------------------

CROSSWALK = {"id": "1", "polygon": [[40.0, -3.0], [44.0, -3.0], [44.0, 6.0], [40.0, 6.0]]}
PED = {"length": 0.5, "width": 0.5}
BIKE = {"length": 1.8, "width": 0.6}

add("b1_pedestrian_on_crosswalk", "pedestrian_on_crosswalk_in_path",
    ["pedestrian_crossing_risk"],
    "A pedestrian walks across a crosswalk 30 m ahead while the ego keeps 10 m/s.",
    scene("b1_pedestrian_on_crosswalk", track(10.0, 0.0, 10.0),
          [agent(1, "pedestrian", track(42.0, -1.5, 1.4, heading=math.pi / 2), PED)],
          two_lanes(), ["1"], crosswalks=[CROSSWALK]))

# A 5.5 m kerb lane: the cyclist at its edge is in the ego lane but 1.05 m clear of the ego's
# path, vru_ahead_in_lane_closing's case (within 1 m it is vru_beside_ego_path_closing's).
add("b2_cyclist_ahead_in_lane", "vru_ahead_in_lane_closing", ["vru_longitudinal_risk"],
    "A cyclist rides at 5 m/s 25 m ahead at the kerb edge of the ego's wide lane, 1.05 m clear "
    "of its path; the ego drives 14 m/s.",
    scene("b2_cyclist_ahead_in_lane", track(0.0, 0.0, 14.0),
          [agent(1, "bicycle", track(28.2, -2.3, 5.0), BIKE)],
          [lane("1", 0.0, width=5.5, left=left("2")), lane("2", 4.5, right=left("1"))],
          ["1"]))

add("b3_cyclist_crossing", "cyclist_crossing_ego_path", ["cyclist_conflict_risk"],
    "A cyclist crosses the road 30 m ahead at 5 m/s, outside any crosswalk.",
    scene("b3_cyclist_crossing", track(12.0, 0.0, 10.0),
          [agent(1, "bicycle", track(32.0, -2.5, 5.0, heading=math.pi / 2), BIKE)],
          two_lanes(), ["1"]))


def right_turn():
    """Ego approach lane 1 along +x to x = 30, right-turn connector 3 (quarter circle of
    radius 12 m into lane 5, which runs along -y at x = 42), crosswalk 2 over lane 5."""
    arc = [[round(30.0 + 12.0 * math.sin(t), 3), round(-12.0 + 12.0 * math.cos(t), 3)]
           for t in [i * math.pi / 16 for i in range(9)]]
    lanes = [
        lane("1", 0.0, x0=-100.0, x1=30.0, successors=["3"]),
        {"id": "3", "centerline": arc, "width": 3.5, "predecessors": ["1"], "successors": ["5"],
         "intersection": "1", "turn": "right"},
        {"id": "5", "centerline": [[42.0, -12.0], [42.0, -200.0]], "width": 3.5,
         "predecessors": ["3"]},
    ]
    extra = {"intersections": [{"id": "1", "lanes": ["3"]}],
             "crosswalks": [{"id": "2", "polygon": [[38.0, -16.0], [46.0, -16.0],
                                                    [46.0, -20.0], [38.0, -20.0]]}]}
    return lanes, extra, arc


lanes_r, extra_r, arc_r = right_turn()
# The ego on the connector, 3 of 8 segments in (heading -3pi/16), turning at 5 m/s.
t_ego = 3 * math.pi / 16
ego_turn = [{"frame": f,
             "position": [round(30.0 + 12.0 * math.sin(t_ego - (4 - f) * 0.2), 3),
                          round(-12.0 + 12.0 * math.cos(t_ego - (4 - f) * 0.2), 3)],
             "heading": -(t_ego - (4 - f) * 0.2),
             "velocity": [round(5.0 * math.cos(t_ego - (4 - f) * 0.2), 3),
                          round(-5.0 * math.sin(t_ego - (4 - f) * 0.2), 3)]}
            for f in range(5)]
add("b4_turning_into_pedestrian", "turning_into_crosswalk_pedestrian",
    ["turning_into_vru_risk", "pedestrian_crossing_risk"],
    "The ego turns right at 5 m/s into a street whose crosswalk a pedestrian is crossing.",
    scene("b4_turning_into_pedestrian", ego_turn,
          [agent(1, "pedestrian", track(40.0, -18.0, 1.2, heading=0.0), PED)],
          lanes_r, ["1", "3", "5"], command="turn_right", **extra_r))

add("b1c_pedestrian_entering_roadway", "pedestrian_entering_roadway_near_ego_path",
    ["pedestrian_crossing_risk"],
    "A pedestrian walks at 1 m/s towards the road 20 m ahead, 1 m from its edge, outside any "
    "crosswalk; the ego drives 10 m/s.",
    scene("b1c_pedestrian_entering_roadway", track(0.0, 0.0, 10.0),
          [agent(1, "pedestrian", track(20.0, -2.75, 1.0, heading=math.pi / 2), PED)],
          two_lanes(), ["1"]))


def with_bike_lane():
    """two_lanes() with a 2 m bike lane along the ego lane's right edge (y = -2.75)."""
    return two_lanes() + [{"id": "9", "centerline": [[-100.0, -2.75], [300.0, -2.75]],
                           "width": 2.0, "kind": "bike"}]


add("b2b_cyclist_beside_path", "vru_beside_ego_path_closing", ["vru_longitudinal_risk"],
    "A cyclist rides at 5 m/s on the bike lane 25 m ahead, 0.75 m beside the ego's path; the "
    "ego drives 15 m/s.",
    scene("b2b_cyclist_beside_path", track(0.0, 0.0, 15.0),
          [agent(1, "bicycle", track(25.0, -2.0, 5.0), BIKE)],
          with_bike_lane(), ["1"]))

add("b2c_close_pass", "vru_close_pass", ["vru_longitudinal_risk"],
    "The ego at 10 m/s passes a cyclist riding 5 m/s on the bike lane with 1.25 m of lateral "
    "clearance.",
    scene("b2c_close_pass", track(0.0, 0.0, 10.0),
          [agent(1, "bicycle", track(1.0, -2.5, 5.0), BIKE)],
          with_bike_lane(), ["1"]))

# b4's turn, with a crosswalk as wide as the road over lane 5 (x 40..44) and the pedestrian
# at the kerb beside it, 0.25 m off it, walking onto it.
lanes_e, extra_e, _ = right_turn()
extra_e["crosswalks"] = [{"id": "2", "polygon": [[40.0, -16.0], [44.0, -16.0],
                                                 [44.0, -20.0], [40.0, -20.0]]}]
add("b4b_pedestrian_entering_crosswalk", "turning_into_pedestrian_entering_crosswalk",
    ["turning_into_vru_risk"],
    "The ego turns right at 5 m/s into a street while a pedestrian steps off the kerb onto "
    "its crosswalk.",
    scene("b4b_pedestrian_entering_crosswalk", ego_turn,
          [agent(1, "pedestrian", track(39.5, -18.0, 1.2, heading=0.0), PED)],
          lanes_e, ["1", "3", "5"], command="turn_right", **extra_e))

# ---- C. road geometry and traffic conditions ---------------------------------------------

add("c1_overspeed", "overspeed_in_lane", ["overspeed_risk"],
    "The ego drives 17 m/s where the limit is 50 km/h.",
    scene("c1_overspeed", track(0.0, 0.0, 17.0), [], two_lanes(limit=13.89), ["1"]))


def curve_lane():
    """Lane 1 straight to x = 15, a left arc of 45 deg and radius 40 m (curvature 0.025 1/m),
    then straight on for 200 m."""
    pts = [[-100.0, 0.0], [15.0, 0.0]]
    r = 40.0
    for i in range(1, 13):
        t = i * (math.pi / 4) / 12
        pts.append([round(15.0 + r * math.sin(t), 3), round(r - r * math.cos(t), 3)])
    end = pts[-1]
    pts.append([round(end[0] + 200.0 * math.cos(math.pi / 4), 3),
                round(end[1] + 200.0 * math.sin(math.pi / 4), 3)])
    return [{"id": "1", "centerline": pts, "width": 3.5}]


add("c2_curve_too_fast", "curve_too_fast", ["curve_speed_risk"],
    "A curve of radius 40 m begins 13 m ahead; the ego drives 18 m/s (8.1 m/s^2 lateral).",
    scene("c2_curve_too_fast", track(0.0, 0.0, 18.0), [], curve_lane(), ["1"]))

add("c3_red_light_hard_stop", "red_light_hard_stop", ["traffic_signal_risk"],
    "The light 30 m ahead shows red; the ego drives 15 m/s (3.75 m/s^2 to stop).",
    scene("c3_red_light_hard_stop", track(0.0, 0.0, 15.0), [], two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[32.3, -1.75], [32.3, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))

add("c3c_red_light_not_braking", "red_light_not_braking", ["traffic_signal_risk"],
    "The light 30 m ahead shows red; the ego keeps 12 m/s, 2.5 s from the line (2.4 m/s^2 "
    "would still stop it, but it does not brake).",
    scene("c3c_red_light_not_braking", track(0.0, 0.0, 12.0), [], two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[32.3, -1.75], [32.3, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))

add("c4_stop_sign_too_fast", "stop_sign_approach_too_fast", ["stop_yield_control_risk"],
    "A stop sign 25 m ahead; the ego keeps 12 m/s (2.9 m/s^2 to stop).",
    scene("c4_stop_sign_too_fast", track(0.0, 0.0, 12.0), [], two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[27.3, -1.75], [27.3, 1.75]]}],
          traffic_signs=[{"id": "1", "kind": "stop", "lanes": ["1"]}]))

add("c4c_yield_line_too_fast", "yield_line_approach_too_fast", ["stop_yield_control_risk"],
    "A give-way line 70 m ahead; the ego keeps 20 m/s (2.9 m/s^2 to stop), still 3.5 s from "
    "the line.",
    scene("c4c_yield_line_too_fast", track(0.0, 0.0, 20.0), [], two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[72.3, -1.75], [72.3, 1.75]]}],
          traffic_signs=[{"id": "1", "kind": "yield", "lanes": ["1"]}]))


def on_ramp():
    """Main lane 1 (x < 80) → lane 3; on-ramp 7 from (-40, -9) converging on lane 1, ending at
    x = 80 by merging into lane 1."""
    return [
        lane("1", 0.0, x0=-100.0, x1=80.0, successors=["3"], right=left("7")),
        lane("3", 0.0, x0=80.0, x1=300.0, predecessors=["1", "7"]),
        {"id": "7", "centerline": [[-40.0, -9.0], [40.0, -3.5], [82.0, 0.3]], "width": 3.5,
         "successors": ["3"], "merges_into": "1", "left": left("1")},
    ]


add("c5_merging_vehicle", "merging_vehicle_conflict", ["merge_conflict_risk"],
    "A car on the on-ramp converges with the ego lane; both reach the merge within 1 s.",
    scene("c5_merging_vehicle", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(20.0, -4.9, 18.0, heading=math.atan2(5.5, 80.0)))],
          on_ramp(), ["1", "3"]))

add("c6_lane_narrows", "lane_narrows_ahead", ["lane_narrowing_risk"],
    "The ego lane narrows to 2.4 m 30 m ahead; the ego drives 12 m/s.",
    scene("c6_lane_narrows", track(0.0, 0.0, 12.0), [],
          [lane("1", 0.0, x0=-100.0, x1=32.3, successors=["3"]),
           lane("3", 0.0, x0=32.3, x1=300.0, width=2.4, predecessors=["1"])], ["1", "3"]))

add("c6b_lane_ends", "lane_ends_ahead_of_ego", ["lane_narrowing_risk"],
    "The ego lane ends 30 m ahead without a successor or a lane beside it; the ego drives "
    "10 m/s.",
    scene("c6b_lane_ends", track(0.0, 0.0, 10.0), [],
          [lane("1", 0.0, x0=-100.0, x1=32.3)], ["1"]))

add("c7_cone_in_path", "work_zone_object_in_path", ["work_zone_obstacle_risk"],
    "A traffic cone stands 30 m ahead at the edge of the ego corridor; the ego drives 10 m/s.",
    scene("c7_cone_in_path", track(0.0, 0.0, 10.0),
          [agent(1, "traffic_cone", stopped(30.0, 1.3), {"length": 0.4, "width": 0.4})],
          two_lanes(), ["1"]))

add("c8_double_parked_van", "double_parked_vehicle_blocks_lane", ["blocked_lane_risk"],
    "A van has stood in the middle of the ego lane for 2 s, 45 m ahead, with nothing ahead of it.",
    scene("c8_double_parked_van", track(0.0, 0.0, 9.0),
          [agent(1, "car", stopped(45.0, 0.0))],
          two_lanes(), ["1"]))

add("c9_queue_tail", "queue_tail_approach", ["queue_tail_risk", "slower_lead_closing_risk"],
    "Three cars crawl at 1 m/s in the ego lane; the ego closes on the tail at 18 m/s from 50 m.",
    scene("c9_queue_tail", track(0.0, 0.0, 18.0),
          [agent(1, "car", track(54.55, 0.0, 1.0)),
           agent(2, "car", track(65.55, 0.0, 1.0)),
           agent(3, "car", track(76.55, 0.0, 1.0))],
          two_lanes(), ["1"]))

add("c9b_queue_tail_at_speed", "queue_tail_close_at_speed", ["queue_tail_risk"],
    "Three cars crawl at 1 m/s in the ego lane; the ego drives 11 m/s 45 m behind the tail "
    "(4.5 s to collision).",
    scene("c9b_queue_tail_at_speed", track(0.0, 0.0, 11.0),
          [agent(1, "car", track(49.55, 0.0, 1.0)),
           agent(2, "car", track(60.55, 0.0, 1.0)),
           agent(3, "car", track(71.55, 0.0, 1.0))],
          two_lanes(), ["1"]))

add("c10_road_edge", "road_edge_departure", ["road_edge_departure_risk"],
    "The ego drifts right at 0.4 m/s with 0.2 m left to the curb.",
    scene("c10_road_edge", track(0.0, -0.6, 15.0, vy=-0.4), [], two_lanes(), ["1"]))

add("c11_oncoming_encroaching", "oncoming_vehicle_encroaching",
    ["oncoming_encroachment_risk"],
    "An oncoming car 90 m ahead drifts towards the ego lane at 0.6 m/s; closing speed 30 m/s.",
    scene("c11_oncoming_encroaching", track(0.0, 0.0, 15.0),
          [agent(1, "car", track(90.0, 3.0, 15.0, vy=0.6, heading=math.pi))],
          with_oncoming(), ["1"]))

# ---- D. occlusion and blind spot ---------------------------------------------------------


def with_parking_lane():
    """Ego lane 1 and a parking lane 0 on its right (y = -3.5) at the curb."""
    return [lane("1", 0.0, right=left("0")), lane("0", -3.5, kind="parking", left=left("1"))]


add("d1_occluded_crosswalk", "occluded_crosswalk_ahead", ["occluded_crosswalk_risk"],
    "A car parked at the curb 18 m ahead hides the right end of a crosswalk; the ego drives 9 m/s.",
    scene("d1_occluded_crosswalk", track(0.0, 0.0, 9.0),
          [agent(1, "car", stopped(18.0, -4.1))],
          with_parking_lane(), ["1"],
          crosswalks=[{"id": "1", "polygon": [[25.0, -5.25], [29.0, -5.25], [29.0, 1.75],
                                              [25.0, 1.75]]}]))

add("d1d_parked_car_hides_sidewalk", "occluded_sidewalk_edge_ahead", ["occluded_crosswalk_risk"],
    "A car parked at the curb 15 m ahead hides the sidewalk behind it, with no crosswalk near; "
    "the ego drives 9 m/s.",
    scene("d1d_parked_car_hides_sidewalk", track(0.0, 0.0, 9.0),
          [agent(1, "car", stopped(15.0, -4.1))],
          with_parking_lane() + [lane("w", -6.75, width=3.0, kind="sidewalk")], ["1"]))

add("d2_blind_spot", "blind_spot_lane_change", ["blind_spot_risk"],
    "The ego is told to change left while a motorcycle rides in its left blind spot.",
    scene("d2_blind_spot", track(0.0, 0.0, 20.0),
          [agent(1, "motorcycle", track(-1.0, 3.5, 20.5), {"length": 2.0, "width": 0.8})],
          two_lanes(), ["1", "2"], command="change_lane_left"))

lanes_y, extra_y = crossroads(ego_yields=True)
add("d3_occluded_junction", "occluded_priority_approach", ["occluded_junction_risk"],
    "The ego must give way (a yield sign) at the junction ahead, but a truck parked at the corner hides the road from the right.",
    scene("d3_occluded_junction", track(0.0, 0.0, 8.0),
          [agent(1, "truck", stopped(20.0, -4.5), {"length": 10.0, "width": 2.5})],
          lanes_y, ["1", "3", "5"], **extra_y))

lanes_u, extra_u = crossroads()
add("d3b_occluded_unsigned_junction", "occluded_priority_approach", ["occluded_junction_risk"],
    "No sign and no light at the junction ahead: in right-hand traffic the ego gives way to the road from the right, which a truck parked at the corner hides.",
    scene("d3b_occluded_unsigned_junction", track(0.0, 0.0, 8.0),
          [agent(1, "truck", stopped(20.0, -4.5), {"length": 10.0, "width": 2.5})],
          lanes_u, ["1", "3", "5"], **extra_u))

add("c4b_priority_traffic_at_yield", "priority_traffic_at_give_way",
    ["stop_yield_control_risk"],
    "The ego at 8 m/s must give way (a yield sign) at the junction 28 m ahead, and a car on the "
    "road from the right, which has priority, is 13 m from the junction at 10 m/s.",
    scene("c4b_priority_traffic_at_yield", track(0.0, 0.0, 8.0),
          [agent(1, "car", track(40.0, -25.0, 10.0, heading=math.pi / 2))],
          lanes_y, ["1", "3", "5"], **extra_y))

add("d4_paper_hidden_pedestrian", "unexplained_braking_hidden_agent",
    ["inferred_hidden_hazard_risk"],
    "The paper's qualitative case: the car ahead in the left lane brakes hard with nothing visible "
    "ahead of it and no stop line; a pedestrian it brakes for is hidden from the ego behind it.",
    scene("d4_paper_hidden_pedestrian", track(0.0, 0.0, 11.0),
          [agent(7, "car", track(14.0, 3.2, 6.0, a=-5.5)),
           agent(2, "pedestrian", track(19.0, 4.5, 0.9, heading=-math.pi / 2), PED)],
          two_lanes(), ["1"]))

add("d4c_unexplained_stop", "unexplained_stop_hidden_agent", ["inferred_hidden_hazard_risk"],
    "As d4, but the car ahead in the left lane has come to a stop from 1 m/s, away from the "
    "curb, with nothing visible ahead of it and no stop line: a pedestrian it stopped for is "
    "hidden from the ego behind it.",
    scene("d4c_unexplained_stop", track(0.0, 0.0, 11.0),
          [agent(7, "car", [dict(st, position=[13.75, 3.2], velocity=[1.0, 0.0]) if st["frame"] == 0
                            else st for st in stopped(14.0, 3.2)]),
           agent(2, "pedestrian", track(19.0, 4.5, 0.9, heading=-math.pi / 2), PED)],
          two_lanes(), ["1"]))

# ---- second rules of the risk types (at least one scene for each risk rule) -------------

add("a2b_closing_on_braking_lead", "lead_vehicle_braking_drac",
    ["lead_vehicle_braking_risk", "insufficient_headway_risk", "slower_lead_closing_risk"],
    "The ego at 20 m/s closes on a lead braking moderately (-2 m/s^2) at 12 m/s, 15 m ahead: "
    "avoiding it needs 4.1 m/s^2 (and the headway is 0.75 s; 8 m/s slower, TTC 1.9 s).",
    scene("a2b_closing_on_braking_lead", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(19.55, 0.0, 12.0, a=-2.0)),
           agent(2, "car", track(40.0, 0.0, 10.0, a=-2.0))],
          two_lanes(), ["1"]))

def braking_onset(states, a):
    """The same track with a braking of `a` (m/s^2) measured at the current frame only: the
    vehicle has just begun to brake (its speed has not dropped yet)."""
    states[-1]["acceleration"] = [a, 0.0]
    return states


add("a2c_faster_lead_braking", "faster_lead_braking_drac", ["lead_vehicle_braking_risk"],
    "The ego at 20 m/s follows a lead 20.5 m ahead (1.03 s) that is 1 m/s faster and has just "
    "begun to brake at -6 m/s^2: at constant accelerations the gap closes within 3 s (24 m "
    "closed by then, before the lead stops), and stopping behind where the lead stops needs "
    "3.5 m/s^2. Not yet HardBraking (the braking is one frame old), and the lead is not slower "
    "than the ego: A2(a) and A2(b)'s closing rule take over later.",
    scene("a2c_faster_lead_braking", track(0.0, 0.0, 20.0),
          [agent(1, "car", braking_onset(track(25.05, 0.0, 21.0), -6.0))],
          two_lanes(), ["1"]))

add("a4b_follower_close_behind", "follower_tailgating_decelerating_ego",
    ["insufficient_headway_risk"],
    "The ego brakes at -2.5 m/s^2 while a car follows 9 m behind at 15 m/s (0.6 s).",
    scene("a4b_follower_close_behind", track(0.0, 0.0, 14.0, a=-2.5),
          [agent(1, "car", track(-13.55, 0.0, 15.0))],
          two_lanes(), ["1"]))

add("a5b_imminent_cut_in", "imminent_cut_in_short_headway", ["cut_in_risk"],
    "A car in the left lane 15 m ahead steers into the ego lane; the ego at 18 m/s would follow "
    "it at 0.6 s.",
    scene("a5b_imminent_cut_in", track(0.0, 0.0, 18.0),
          [agent(1, "car", track(15.0, 2.9, 16.0, heading=-0.08))],
          two_lanes(), ["1"]))

add("a7b_neighbour_drifting", "neighbour_drifting_towards_ego", ["lane_change_conflict_risk"],
    "A car alongside in the left lane drifts towards the ego at 0.7 m/s; 0.95 m apart now.",
    scene("a7b_neighbour_drifting", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(0.0, 2.8, 20.0, vy=-0.7))],
          two_lanes(), ["1"]))

add("a7c_lane_change_into_short_gap", "ego_lane_change_front_gap", ["lane_change_conflict_risk"],
    "The ego at 15 m/s is told to change left while a car drives at its speed 8 m ahead in that "
    "lane (a 0.53 s headway, under v * 1 s).",
    scene("a7c_lane_change_into_short_gap", track(0.0, 0.0, 15.0),
          [agent(1, "car", track(12.55, 3.5, 15.0))],
          two_lanes(), ["1", "2"], command="change_lane_left"))


def left_turn():
    """Ego approach lane 1 (y = 0) to x = 30, left-turn connector 3 (quarter circle of radius
    10 m) into lane 5 northwards at x = 40; the oncoming road 21 → 23 → 25 at y = 3.5 drives -x
    through the junction (x 30..50)."""
    arc = [[round(30.0 + 10.0 * math.sin(t), 3), round(10.0 - 10.0 * math.cos(t), 3)]
           for t in [i * math.pi / 16 for i in range(9)]]
    lanes = [
        lane("1", 0.0, x0=-100.0, x1=30.0, successors=["3"], left=left("21", False)),
        {"id": "3", "centerline": arc, "width": 3.5, "predecessors": ["1"], "successors": ["5"],
         "intersection": "1", "turn": "left"},
        {"id": "5", "centerline": [[40.0, 10.0], [40.0, 200.0]], "width": 3.5,
         "predecessors": ["3"]},
        lane("21", 3.5, x0=90.0, x1=50.0, successors=["23"], left=left("1", False)),
        lane("23", 3.5, x0=50.0, x1=30.0, predecessors=["21"], successors=["25"],
             intersection="1", turn="straight"),
        lane("25", 3.5, x0=30.0, x1=-100.0, predecessors=["23"]),
    ]
    return lanes, {"intersections": [{"id": "1", "lanes": ["3", "23"]}]}


lanes_l, extra_l = left_turn()
add("a8b_left_turn_across_oncoming", "left_turn_across_oncoming",
    ["junction_crossing_conflict_risk", "curve_speed_risk"],
    "The ego is about to turn left at 8 m/s while an oncoming car at 12 m/s reaches the "
    "crossing point at the same time (LTAP/OD); the turn's 10 m radius, 22 m ahead, is also "
    "too tight for 8 m/s (C2: 6.4 m/s² lateral).",
    scene("a8b_left_turn_across_oncoming", track(10.0, 0.0, 8.0),
          [agent(1, "car", track(80.0, 3.5, 12.0, heading=math.pi))],
          lanes_l, ["1", "3", "5"], command="turn_left", **extra_l))

add("b1b_jaywalker", "jaywalker_near_ego_path", ["pedestrian_crossing_risk"],
    "A pedestrian crosses the road outside any crosswalk 30 m ahead; the ego drives 12 m/s.",
    scene("b1b_jaywalker", track(0.0, 0.0, 12.0),
          [agent(1, "pedestrian", track(30.0, -1.0, 1.5, heading=math.pi / 2), PED)],
          two_lanes(), ["1"]))

lanes_h, extra_h, _ = right_turn()
lanes_h.append({"id": "9", "centerline": [[-100.0, -2.75], [30.0, -2.75]], "width": 2.0,
                "kind": "bike"})
add("b3b_right_hook", "right_hook_cyclist", ["cyclist_conflict_risk"],
    "The ego slows to turn right while a cyclist on the bike lane approaches 8 m behind on "
    "its right, 1 m/s faster.",
    scene("b3b_right_hook", track(10.0, 0.0, 6.0),
          [agent(1, "bicycle", track(2.0, -2.75, 7.0), BIKE)],
          lanes_h, ["1", "3", "5"], command="turn_right", **extra_h))

add("c3b_yellow_dilemma", "yellow_light_dilemma_zone", ["traffic_signal_risk"],
    "The light turns yellow 34 m ahead of the ego at 15 m/s, which keeps its speed.",
    scene("c3b_yellow_dilemma", track(0.0, 0.0, 15.0), [], two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[36.3, -1.75], [36.3, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "green" if f < 4 else "yellow"}
                                      for f in range(5)]}]))

add("d1c_bus_at_curb_stop", "stopped_large_vehicle_hides_sidewalk",
    ["occluded_crosswalk_risk"],
    "As d1b, but the bus stands at a curb stop outside every lane polygon (1.5 m beyond the "
    "lane's edge): its distance to the crosswalk is measured along the lane beside it.",
    scene("d1c_bus_at_curb_stop", track(0.0, 0.0, 10.0),
          [agent(1, "bus", stopped(15.0, -3.25), {"length": 12.0, "width": 2.5})],
          [lane("1", 0.0),
           lane("w", -6.0, width=3.0, kind="sidewalk")],
          ["1"],
          crosswalks=[{"id": "1", "polygon": [[24.0, -4.5], [28.0, -4.5], [28.0, 1.75],
                                              [24.0, 1.75]]}]))

add("c5b_lane_drop_no_gap", "lane_drop_without_gap",
    ["merge_conflict_risk", "lane_narrowing_risk"],
    "The ego lane ends 58 m ahead by merging left, but a car drives 8 m behind the ego in the "
    "lane it must merge into. The lane ends without successor 2.9 s ahead: C6 too.",
    scene("c5b_lane_drop_no_gap", track(0.0, -3.5, 20.0),
          [agent(1, "car", track(-8.0, 0.0, 22.0))],
          [lane("1", 0.0, right=left("7")),
           # Lane 7 ends beside lane 1: the adapter measures merges_into(7, 1) (lane drop).
           lane("7", -3.5, x0=-100.0, x1=60.0, left=left("1"))],
          ["7"]))

add("c11b_wrong_way_driver", "wrong_way_vehicle_in_ego_lane", ["oncoming_encroachment_risk"],
    "A car drives the wrong way in the ego lane 115 m ahead; closing speed 38 m/s.",
    scene("c11b_wrong_way_driver", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(120.0, 0.0, 18.0, heading=math.pi))],
          two_lanes(), ["1"]))

add("d1b_bus_hides_sidewalk", "stopped_large_vehicle_hides_sidewalk",
    ["occluded_crosswalk_risk"],
    "A bus stands at a stop on the right 15 m ahead, 3 m before a crosswalk, and hides the "
    "sidewalk behind it; the ego passes at 10 m/s.",
    scene("d1b_bus_hides_sidewalk", track(0.0, 0.0, 10.0),
          [agent(1, "bus", stopped(15.0, -3.25), {"length": 12.0, "width": 2.5})],
          [lane("1", 0.0, right=left("0")),
           lane("0", -3.25, width=3.0, kind="bus", left=left("1"), right=left("w")),
           lane("w", -6.25, width=3.0, kind="sidewalk")],
          ["1"],
          crosswalks=[{"id": "1", "polygon": [[24.0, -4.75], [28.0, -4.75], [28.0, 1.75],
                                              [24.0, 1.75]]}]))

add("d4b_collective_avoidance", "collective_avoidance_hidden_obstacle",
    ["inferred_hidden_hazard_risk"],
    "The car ahead swerves left while the car beside it in the left lane brakes hard, at the "
    "same point, with nothing visible to avoid.",
    scene("d4b_collective_avoidance", track(0.0, 0.0, 15.0),
          [agent(1, "car", swerve(track(25.0, 0.3, 12.0), 1.4)),
           agent(2, "car", track(24.0, 3.5, 10.0, a=-4.5))],
          two_lanes(), ["1"]))

# ---- branches added for the known gaps (docs/rule-base.md) ----------------------------

add("a1b_stopped_car_beyond_the_lead", "stopped_vehicle_ahead_in_lane",
    ["lead_vehicle_stopped_risk"],
    "Two cars wait at a red light in the ego lane, 25 m and 34.5 m ahead; the ego still drives "
    "12 m/s. The second car, beyond the ego's lead, is 2.9 s away too.",
    scene("a1b_stopped_car_beyond_the_lead", track(0.0, 0.0, 12.0),
          [agent(1, "car", stopped(29.55, 0.0)),
           agent(2, "car", stopped(39.05, 0.0))],
          two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[42.0, -1.75], [42.0, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))


add("a1c_stopped_car_beyond_the_lead_next_segment", "stopped_vehicle_ahead_in_lane",
    ["lead_vehicle_stopped_risk"],
    "a1b across lanelet boundaries: the ego lane is mapped as three segments (ending 20 m and "
    "32 m ahead). Two cars wait at a red light, the ego's lead 25 m ahead on the second segment "
    "and the other 34.5 m ahead on the third; the ego still drives 12 m/s, 2.9 s from the second.",
    scene("a1c_stopped_car_beyond_the_lead_next_segment", track(0.0, 0.0, 12.0),
          [agent(1, "car", stopped(29.55, 0.0)),
           agent(2, "car", stopped(39.05, 0.0))],
          [lane("1", 0.0, x0=-100.0, x1=20.0, successors=["3"]),
           lane("3", 0.0, x0=20.0, x1=32.0, predecessors=["1"], successors=["5"]),
           lane("5", 0.0, x0=32.0, x1=300.0, predecessors=["3"])], ["1", "3", "5"],
          stop_lines=[{"id": "1", "lane": "5", "points": [[42.0, -1.75], [42.0, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["5"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))


add("a6b_cut_out_reveals_debris", "cut_out_reveals_static_obstacle",
    ["cut_out_revealed_obstacle_risk", "work_zone_obstacle_risk"],
    "The lead swerves into the left lane and reveals debris lying 40 m ahead of the ego in its "
    "lane (in the ego's path 2.6 s away, so the work-zone rule fires too).",
    cut_out_reveals("a6b_cut_out_reveals_debris",
                    agent(2, "static_obstacle", stopped(42.8, 0.0), {"length": 1.0, "width": 0.8})))

add("a6c_cut_out_reveals_standing_pedestrian", "cut_out_reveals_standing_vru",
    ["cut_out_revealed_obstacle_risk"],
    "The lead swerves into the left lane and reveals a pedestrian standing in the ego lane 40 m "
    "ahead of the ego at 16 m/s (2.5 s away).",
    cut_out_reveals("a6c_cut_out_reveals_standing_pedestrian",
                    agent(2, "pedestrian", stopped(42.55, 0.0), PED)))

add("a6d_cut_out_reveals_standing_animal", "cut_out_reveals_standing_animal",
    ["cut_out_revealed_obstacle_risk"],
    "The lead swerves into the left lane and reveals a deer standing in the ego lane 40 m ahead "
    "of the ego at 16 m/s (2.5 s away).",
    cut_out_reveals("a6d_cut_out_reveals_standing_animal",
                    agent(2, "animal", stopped(42.9, 0.0), {"length": 1.2, "width": 0.5})))

add("a7b2_neighbour_ahead_drifting", "neighbour_ahead_drifting_towards_ego",
    ["lane_change_conflict_risk"],
    "A car 10 m ahead in the left lane drifts towards the ego lane at 0.7 m/s; 0.95 m apart "
    "laterally now, 0.25 m in 1 s.",
    scene("a7b2_neighbour_ahead_drifting", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(14.55, 2.8, 20.0, vy=-0.7))],
          two_lanes(), ["1"]))

add("a7b3_neighbour_behind_drifting", "neighbour_behind_drifting_towards_ego",
    ["lane_change_conflict_risk"],
    "A car 10 m behind the ego in the left lane, at its speed of 20 m/s (a 0.5 s headway), "
    "drifts towards the ego lane at 0.7 m/s; 0.95 m apart laterally now, 0.25 m in 1 s.",
    scene("a7b3_neighbour_behind_drifting", track(0.0, 0.0, 20.0),
          [agent(1, "car", track(-14.55, 2.8, 20.0, vy=-0.7))],
          two_lanes(), ["1"]))

add("c7b_cone_in_wide_lane", "work_zone_object_in_ego_lane", ["work_zone_obstacle_risk"],
    "A traffic cone stands 30 m ahead near the left edge of the ego's 4.5 m wide lane, 0.75 m "
    "clear of the ego's footprint; the ego drives 10 m/s.",
    scene("c7b_cone_in_wide_lane", track(0.0, 0.0, 10.0),
          [agent(1, "traffic_cone", stopped(30.0, 1.9), {"length": 0.4, "width": 0.4})],
          [lane("1", 0.0, width=4.5, left=left("2")),
           lane("2", 4.0, right=left("1"))], ["1"]))

add("d2b_standing_car_in_blind_spot", "blind_spot_lane_change", ["blind_spot_risk"],
    "In slow traffic the ego at 3 m/s is told to change left while a car stands in its left "
    "blind spot (the left lane is jammed).",
    scene("d2b_standing_car_in_blind_spot", track(0.0, 0.0, 3.0),
          [agent(1, "car", stopped(-3.0, 3.5))],
          two_lanes(), ["1", "2"], command="change_lane_left"))


# ---- left-hand traffic -------------------------------------------------------------------

BODIES = {id_: body for id_, _, _, _, body in SCENES}

add("b3b_left_hook_lht", "right_hook_cyclist", ["cyclist_conflict_risk"],
    "b3b mirrored into left-hand traffic: the ego slows to turn left while a cyclist on the "
    "bike lane approaches 8 m behind on its left (the kerb side), 1 m/s faster.",
    mirrored(BODIES["b3b_right_hook"], "b3b_left_hook_lht"))

add("d1b_bus_hides_sidewalk_lht", "stopped_large_vehicle_hides_sidewalk",
    ["occluded_crosswalk_risk"],
    "d1b mirrored into left-hand traffic: a bus stands at a stop on the left (the kerb side) "
    "15 m ahead, 3 m before a crosswalk, and hides the sidewalk behind it.",
    mirrored(BODIES["d1b_bus_hides_sidewalk"], "d1b_bus_hides_sidewalk_lht"))

add("a8b_right_turn_across_oncoming_lht", "left_turn_across_oncoming",
    ["junction_crossing_conflict_risk", "curve_speed_risk"],
    "a8b mirrored into left-hand traffic: the ego turns right, across the oncoming lane, while "
    "an oncoming car reaches the crossing point at the same time; the turn is too tight for "
    "8 m/s (C2).",
    mirrored(BODIES["a8b_left_turn_across_oncoming"], "a8b_right_turn_across_oncoming_lht"))

add("c11_oncoming_encroaching_lht", "oncoming_vehicle_encroaching",
    ["oncoming_encroachment_risk"],
    "c11 mirrored into left-hand traffic: the oncoming car on the ego's right drifts to its own "
    "right, towards the ego lane, at 0.6 m/s.",
    mirrored(BODIES["c11_oncoming_encroaching"], "c11_oncoming_encroaching_lht"))

add("c8_double_parked_van_lht", "double_parked_vehicle_blocks_lane", ["blocked_lane_risk"],
    "c8 mirrored into left-hand traffic: the car stands long stopped in the ego lane, away from "
    "the kerb on the left, with a clear lane ahead: double parked.",
    mirrored(BODIES["c8_double_parked_van"], "c8_double_parked_van_lht"))

# ---- near misses -------------------------------------------------------------------------

def offside_cyclist_lht():
    """b3b mirrored into left-hand traffic (the ego turns left), but with the bike lane and the
    cyclist back on the ego's right: the offside, away from the turn."""
    body = mirrored(BODIES["b3b_right_hook"], "n4_left_turn_offside_cyclist_lht")
    for l in body["map"]["lanes"]:
        if l.get("kind") == "bike":
            l["centerline"] = [[x, -y] for x, y in l["centerline"]]
    for a in body["agents"]:
        for st in a["states"]:
            st["position"][1] = -st["position"][1]
    return body


add("n4_left_turn_offside_cyclist_lht", "right_hook_cyclist", [],
    "b3b in left-hand traffic with the cyclist on the offside: the ego slows to turn left (the "
    "kerb side) while a faster cyclist approaches 8 m behind on its right, away from the turn.",
    offside_cyclist_lht())


def offside_bus(id_, side):
    """d1b with the ego 9 m farther back (the crosswalk 30.7 m ahead, past D1(a)'s 30 m) and
    the bus on its right, stated as `side` traffic. The bus pulled in at 1 m/s until 0.5 s ago:
    at a standstill now (D1(b)'s StoppedLargeVehicle), but not Stopped for D1(a)'s 1 s, which
    its shadow over the sidewalk's edge 15.7 m ahead would otherwise meet."""
    body = json.loads(json.dumps(BODIES["d1b_bus_hides_sidewalk"]))
    for st in body["ego"]["states"]:
        st["position"][0] = round(st["position"][0] - 9.0, 4)
    for st in body["agents"][0]["states"][:3]:
        st.update(position=[15.0 - 0.5 * (3 - st["frame"]), -3.25], velocity=[1.0, 0.0])
    body.update(id=id_)
    if side == "left":
        body.update(version=2, driving_side="left")
    return body


add("n5_bus_on_offside_lht", "stopped_large_vehicle_hides_sidewalk", [],
    "A bus stands on the ego's right 3 m before a crosswalk and hides the sidewalk behind it, "
    "in left-hand traffic: the right is the offside, across from the kerb, where D1(b) does not "
    "apply (the same scene in right-hand traffic is D1(b)); the crosswalk is 30.7 m ahead of "
    "the ego, past D1(a)'s 30 m, and the bus came to a standstill only 0.5 s ago (D1(a) wants "
    "a vehicle stopped for 1 s).",
    offside_bus("n5_bus_on_offside_lht", "left"))

add("n1_lead_stopped_far", "lead_vehicle_stopped_ahead", [],
    "As a1, but the ego is 60 m from the queued car at 12 m/s (TTC 5 s).",
    scene("n1_lead_stopped_far", track(-30.0, 0.0, 12.0),
          [agent(1, "car", stopped(30.0, 0.0))],
          two_lanes(), ["1"],
          stop_lines=[{"id": "1", "lane": "1", "points": [[36.0, -1.75], [36.0, 1.75]]}],
          traffic_lights=[{"id": "1", "lanes": ["1"],
                           "states": [{"frame": f, "state": "red"} for f in range(5)]}]))

add("n2_paper_braking_explained", "unexplained_braking_hidden_agent", [],
    "As d4, but a visible car 8 m ahead of the braking car explains its braking.",
    scene("n2_paper_braking_explained", track(0.0, 0.0, 11.0),
          [agent(7, "car", track(14.0, 3.2, 6.0, a=-5.5)),
           agent(8, "car", track(26.5, 3.5, 3.0))],
          two_lanes(), ["1"]))

add("n3_free_road", "overspeed_in_lane", [],
    "The ego drives 13 m/s alone on a 50 km/h road.",
    scene("n3_free_road", track(0.0, 0.0, 13.0), [], two_lanes(limit=13.89), ["1"]))


def main():
    for id_, rule, expected, doc, body in SCENES:
        with open(os.path.join(HERE, f"{id_}.json"), "w") as f:
            json.dump(body, f, indent=1)
            f.write("\n")
        absent = [t for t in ALL_TYPES if t not in expected]
        with open(os.path.join(HERE, f"{id_}.expect.json"), "w") as f:
            json.dump({"scene": id_, "rule": rule, "description": doc,
                       "expected": expected, "absent": absent}, f, indent=1)
            f.write("\n")
    print(f"wrote {len(SCENES)} scenes to {HERE}")


if __name__ == "__main__":
    main()
