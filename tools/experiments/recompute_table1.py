#!/usr/bin/env python3
"""Recomputes Table I from the per-scene JSON lines of `drkl eval retrieval --per-scene` with
METRICS.md's definitions, independently of the Rust code, and checks it against the table that
`--format json` printed.

    python3 tools/experiments/recompute_table1.py out/table1/per_scene.jsonl out/table1/table1.json

Recall: mean over scenes with a nonempty reference of |retrieved ∩ ref| / |ref|.
Applicability: mean over scenes with nonempty retrieval of |retrieved ∩ ref| / |retrieved|.
Also prints the corpus make-up (by folder) and the mean retrieval size per method.
Exit status 1 if any figure differs by more than 1e-9.
"""

import collections
import json
import sys


def scores(lines, key, pool):
    r_sum = r_n = a_sum = a_n = 0
    for line in lines:
        ref = set(line["reference"][pool])
        got = set(line["retrieved"][key][pool])
        hits = len(ref & got)
        if ref:
            r_sum += hits / len(ref)
            r_n += 1
        if got:
            a_sum += hits / len(got)
            a_n += 1
    return (r_sum / r_n if r_n else None, a_sum / a_n if a_n else None)


def source(name):
    if name.startswith("generated:"):
        return "generated"
    for part in ("examples", "commonroad", "highway-env"):
        if f"/{part}/" in name:
            return part
    return "other"


def main(per_scene, table_path):
    lines = [json.loads(l) for l in open(per_scene) if l.strip()]
    table = json.load(open(table_path))
    by_source = collections.Counter(source(l["scene"]) for l in lines)
    with_risk = collections.Counter(
        source(l["scene"]) for l in lines if l["reference"]["risk_rules"])
    print(f"\nrecomputed from {per_scene}: {len(lines)} scenes")
    for s in sorted(by_source):
        print(f"  {s:<12} {by_source[s]:>4} scenes, {with_risk[s]:>4} with an inferred risk")
    ok = True
    print(f"{'method':<18} {'rules R':>8} {'appl.':>7} {'chain R':>8} {'appl.':>7} {'|got| rules':>12}")
    for row in table["rows"]:
        method = row["method"]
        if method == "SWRL-activated":
            continue
        name, k = method.split(" top-")
        key = f"{name}@{k}"
        figs = []
        for pool, tpool in (("risk_rules", "risk_rules"), ("chain_rules", "risk_chains")):
            recall, appl = scores(lines, key, pool)
            for mine, theirs in ((recall, row[tpool]["recall"]), (appl, row[tpool]["applicability"])):
                if (mine is None) != (theirs is None) or (
                        mine is not None and abs(mine - theirs) > 1e-9):
                    ok = False
                    print(f"MISMATCH {method} {pool}: recomputed {mine}, table {theirs}")
            figs += [recall, appl]
        size = sum(len(l["retrieved"][key]["risk_rules"]) for l in lines) / len(lines)
        fmt = lambda x: "—" if x is None else f"{100 * x:.2f}"
        print(f"{method:<18} {fmt(figs[0]):>8} {fmt(figs[1]):>7} {fmt(figs[2]):>8} "
              f"{fmt(figs[3]):>7} {size:>12.2f}")
    print("all figures match the table" if ok else "figures differ from the table")
    return 0 if ok else 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
