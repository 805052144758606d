#!/usr/bin/env python3
"""Run highway-env (PyPI `highway-env`) headless and log every policy step as JSON lines that
`drkl import highway-env LOG -o DIR --every N` turns into DRKL scenes (with logged ego futures).

    pip install highway-env==1.12.1
    python3 tools/highway_env/export.py --env highway-v0 --seed 0 --steps 40 -o run.jsonl

The log: a header line {"format": "drkl-highway-env-log", "version": 1, "env", "seed", "dt",
"lanes": [...]} and one line per step {"step", "t", "ego_id", "vehicles": [...]}. highway-env's
y axis points down the screen; the log flips it (y -> -y, heading -> -heading) so that the world
frame is counter-clockwise and lane index + 1 is the lane to the right, as in the scene format.
Vehicles get stable small integer ids in order of first appearance; the ego keeps id 0.
"""

import argparse
import json
import math
import random
import sys

import gymnasium
import highway_env  # noqa: F401  (registers the environments)
import numpy as np

FORMAT = "drkl-highway-env-log"


def flip(p):
    return [float(p[0]), -float(p[1])]


def lane_id(index):
    a, b, i = index
    return f"{a}-{b}-{i}"


def lane_points(lane, step=5.0):
    if type(lane).__name__ == "StraightLane":
        return [flip(lane.position(0.0, 0.0)), flip(lane.position(lane.length, 0.0))]
    n = max(2, int(math.ceil(lane.length / step)) + 1)
    return [flip(lane.position(lane.length * k / (n - 1), 0.0)) for k in range(n)]


def export_lanes(network):
    lanes = []
    graph = network.graph
    for a, tos in graph.items():
        for b, group in tos.items():
            for i, lane in enumerate(group):
                succ = []
                for c, nxt in graph.get(b, {}).items():
                    if nxt:
                        succ.append(lane_id((b, c, min(i, len(nxt) - 1))))
                pred = []
                for z, tos2 in graph.items():
                    prev = tos2.get(a)
                    if prev:
                        pred.append(lane_id((z, a, min(i, len(prev) - 1))))
                entry = {
                    "id": lane_id((a, b, i)),
                    "centerline": lane_points(lane),
                    "width": float(lane.width_at(0.0)),
                    "speed_limit": float(lane.speed_limit) if lane.speed_limit else None,
                    "successors": succ,
                    "predecessors": pred,
                    "left": lane_id((a, b, i - 1)) if i > 0 else None,
                    "right": lane_id((a, b, i + 1)) if i + 1 < len(group) else None,
                }
                lanes.append(entry)
    return lanes


def category(v):
    name = type(v).__name__.lower()
    if "truck" in name:
        return "truck"
    return "car"


def vehicle_record(vid, v):
    heading = -float(v.heading)
    vel = [float(v.velocity[0]), -float(v.velocity[1])]
    rec = {
        "id": vid,
        "category": category(v),
        "length": float(v.LENGTH),
        "width": float(v.WIDTH),
        "position": flip(v.position),
        "heading": math.atan2(math.sin(heading), math.cos(heading)),
        "velocity": vel,
        "lane": lane_id(v.lane_index) if v.lane_index else None,
        "crashed": bool(getattr(v, "crashed", False)),
    }
    for k in ("position", "velocity"):
        if not all(math.isfinite(x) for x in rec[k]):
            raise ValueError(f"vehicle {vid}: non-finite {k} {rec[k]}")
    return rec


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="highway-v0")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=40, help="policy steps (0.5 s each)")
    ap.add_argument("--vehicles", type=int, default=20)
    ap.add_argument("-o", "--output", required=True)
    args = ap.parse_args(argv)

    env = gymnasium.make(args.env, render_mode=None)
    env.unwrapped.configure({
        "policy_frequency": 2,
        "simulation_frequency": 10,
        "vehicles_count": args.vehicles,
        "duration": args.steps + 5,
        "action": {"type": "DiscreteMetaAction"},
        "offscreen_rendering": True,
    })
    env.reset(seed=args.seed)
    rng = random.Random(args.seed)
    base = env.unwrapped
    dt = 1.0 / base.config["policy_frequency"]
    ids = {}

    def vid(v):
        if v is base.vehicle:
            return 0
        if id(v) not in ids:
            ids[id(v)] = len(ids) + 1
        return ids[id(v)]

    with open(args.output, "w") as out:
        header = {"format": FORMAT, "version": 1, "env": args.env, "seed": args.seed, "dt": dt,
                  "lanes": export_lanes(base.road.network)}
        out.write(json.dumps(header) + "\n")
        for step in range(args.steps + 1):
            rec = {"step": step, "t": step * dt, "ego_id": 0,
                   "vehicles": [vehicle_record(vid(v), v) for v in base.road.vehicles]}
            out.write(json.dumps(rec) + "\n")
            if step == args.steps:
                break
            # Mostly keep the lane; sometimes change lanes or speed, seeded.
            action = rng.choices([0, 1, 2, 3, 4], weights=[1, 12, 1, 1, 2])[0]
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                rec = {"step": step + 1, "t": (step + 1) * dt, "ego_id": 0,
                       "vehicles": [vehicle_record(vid(v), v) for v in base.road.vehicles]}
                out.write(json.dumps(rec) + "\n")
                break
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
