#!/usr/bin/env python3
"""Add scene files (DRKL scene format) as conformance cases, with the runtime's own commands:

    scene_cases.py OUT_DIR [--drkl target/debug/drkl] [--max N] SCENE.json...

For each scene: `drkl facts SCENE -o facts.nt` (the initial facts as N-Triples) and
`drkl closure SCENE --format json` (the closure of the built-in generated reasoner), written to
OUT_DIR/cases/scene-<name>/ with a case.json naming the scene's namespace. pellet_check.py then
compares the generated reasoner's closure with Pellet's.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time


def namespace(scene_id):
    # The same cleaning as drkl_swrl::names::scene_namespace.
    return "https://w3id.org/drkl/scene/" + re.sub(r"[^A-Za-z0-9\-_.]", "_", scene_id) + "#"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--drkl", default="target/debug/drkl")
    ap.add_argument("--max", type=int, default=0, help="at most this many scenes, spread evenly")
    args = ap.parse_args()
    scenes = sorted(s for s in args.scenes if not s.endswith(".expect.json"))
    if args.max and len(scenes) > args.max:
        step = len(scenes) / args.max
        scenes = [scenes[int(i * step)] for i in range(args.max)]
    written = 0
    for path in scenes:
        with open(path, encoding="utf-8") as f:
            scene_id = json.load(f).get("id") or os.path.splitext(os.path.basename(path))[0]
        name = "scene-" + os.path.splitext(os.path.basename(path))[0]
        d = os.path.join(args.out, "cases", name)
        os.makedirs(d, exist_ok=True)
        facts = subprocess.run([args.drkl, "facts", path, "-o", os.path.join(d, "facts.nt")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=False)
        t0 = time.perf_counter()
        closure = subprocess.run([args.drkl, "closure", path, "--format", "json"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=False)
        wall = time.perf_counter() - t0
        if facts.returncode or closure.returncode:
            sys.exit(f"scene_cases: drkl failed on {path}:\n{facts.stderr.decode()}{closure.stderr.decode()}")
        with open(os.path.join(d, "closure.jsonl"), "wb") as f:
            f.write(closure.stdout)
        with open(os.path.join(d, "facts.nt"), encoding="utf-8") as f:
            n_facts = sum(1 for line in f if not line.startswith("_:") and "NamedIndividual" not in line)
        meta = {"scene": scene_id, "namespace": namespace(scene_id), "source": f"scene file {path}",
                "facts": n_facts, "consistent": True, "native_us": None,
                "native_engine": f"`drkl closure` (generated reasoner), {wall:.2f} s wall time with process start"}
        with open(os.path.join(d, "case.json"), "w", encoding="utf-8") as f:
            json.dump(meta, f, indent=2)
        written += 1
    print(f"scene_cases: {written} scene case(s) under {os.path.join(args.out, 'cases')}")


if __name__ == "__main__":
    main()
