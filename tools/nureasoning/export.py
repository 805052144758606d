#!/usr/bin/env python3
"""Export nuReasoning clips (the devkit's pickles) to the JSON that `drkl import nureasoning`
reads.

The devkit (`nureasoning.common.schema`) stores a clip as a `nuReasoningClip` pickle whose
frames name per-frame pickles (`ego_state`, `annotations`) and whose `map_annotation` names a
`nuReasoningStaticMap` pickle. This script loads them with the devkit's own loader (which
installs the legacy `data_schema` aliases), turns every dataclass into plain data with
`dataclasses.asdict`, and inlines the per-frame pickles and the map, so the JSON mirrors the
devkit classes field by field:

    {clip_token, clip_location, log_name, scenario_type, start_timestamp_us, end_timestamp_us,
     frame_rate_hz, total_frames,
     map: {lanes, baseline_paths, boundaries, crosswalks, intersections, stop_polygons,
           road_blocks, traffic_lights, lane_connectors},
     frames: [{token, frame_index, timestamp_us, relative_time_s,
               ego_state: {pose, velocity, acceleration, trajectory_history, trajectory_future},
               annotations: {objects: [...], traffic_light_states: [...]},
               mission_goal, ...}]}

`clip_location` (nuPlan's `sg-one-north`, `us-ma-boston`, ...) is kept as the devkit has it:
`drkl import nureasoning` reads the driving side from it (Singapore drives on the left).
Camera, lidar and reasoning paths are kept as they are (strings). Relative paths inside a
clip pickle are resolved against --data-root.

    pip install -e nureasoning-devkit      # provides nureasoning.common
    python3 tools/nureasoning/export.py --data-root DATA CLIP.pkl [CLIP.pkl ...] -o OUT_DIR
    drkl import nureasoning OUT_DIR/<clip_token>.json -o scenes/ --every 1
"""

import argparse
import dataclasses
import json
import math
import os
import sys


def plain(x):
    """Dataclasses, numpy values and containers as JSON-ready data."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {k: plain(v) for k, v in dataclasses.asdict(x).items()}
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if hasattr(x, "tolist"):  # numpy arrays and scalars
        return plain(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def resolve(root, path):
    return path if os.path.isabs(path) else os.path.join(root, path)


def export_clip(load_pickle, root, clip_path):
    clip = load_pickle(clip_path)
    out = plain(clip)
    out["map"] = plain(load_pickle(resolve(root, clip.map_annotation)))
    for frame, raw in zip(out["frames"], clip.frames):
        frame["ego_state"] = plain(load_pickle(resolve(root, raw.ego_state)))
        frame["annotations"] = plain(load_pickle(resolve(root, raw.annotations)))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description="Export nuReasoning clip pickles to JSON for drkl.")
    ap.add_argument("clips", nargs="+", help="clip pickles (nuReasoningClip)")
    ap.add_argument("--data-root", default=".", help="folder the clip's relative paths start from")
    ap.add_argument("-o", "--output", required=True, help="output folder")
    args = ap.parse_args(argv)
    try:
        from nureasoning.common.pickle_io import load_pickle
    except ImportError:
        sys.exit("error: the nuReasoning devkit is not installed (pip install -e nureasoning-devkit)")
    os.makedirs(args.output, exist_ok=True)
    failed = 0
    for path in args.clips:
        try:
            data = export_clip(load_pickle, args.data_root, path)
        except Exception as e:  # report and go on with the other clips
            print(f"error: {path}: {e}", file=sys.stderr)
            failed += 1
            continue
        target = os.path.join(args.output, f"{data['clip_token']}.json")
        tmp = target + ".tmp"
        with open(tmp, "w") as f:
            json.dump(data, f)
        os.replace(tmp, target)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
