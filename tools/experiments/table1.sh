#!/usr/bin/env bash
# Rebuilds the Table I corpus and prints the table (rule recall and applicability of the
# KnowVal- and DriveReg-style baselines against the SWRL-activated reference).
#
#   tools/experiments/table1.sh            # corpus under out/table1, table on stdout
#
# The corpus (all under $OUT/corpus, rebuilt from scratch each run):
#   examples/    the bundled examples/scenes (a link, not a copy)
#   commonroad/  ../shared/data/commonroad: every scenario once with its planning problem's ego,
#                and once per dynamic obstacle taken as the ego (`drkl import commonroad --ego`);
#                skipped, saying so, when the folder is absent. Only derived scene JSON is written.
#   highway-env/ highway-env runs exported by tools/highway_env/export.py and imported with
#                `drkl import highway-env --every 3`; skipped, saying so, when $HWENV_PY cannot
#                import highway_env (install: python3 -m venv .venv-hwenv &&
#                .venv-hwenv/bin/pip install highway-env==1.12.1).
#   plus $GENERATE scenes of the bundled seeded generator (`--generate`).
#
# Environment: DRKL (the binary, default target/debug/drkl), OUT (default out/table1),
# GENERATE (default 100), SEED (default 7), HWENV_PY (default .venv-hwenv/bin/python),
# HWENV_SEEDS (default 10 seeds per environment), K (default 5,16).
# Writes $OUT/table1.txt, $OUT/table1.json and $OUT/per_scene.jsonl (one JSON line
# per scene: query, reference, retrievals), from which tools/experiments/recompute_table1.py
# recomputes every figure.
set -euo pipefail

cd "$(dirname "$0")/../.."
DRKL=${DRKL:-target/debug/drkl}
OUT=${OUT:-out/table1}
GENERATE=${GENERATE:-100}
SEED=${SEED:-7}
HWENV_PY=${HWENV_PY:-.venv-hwenv/bin/python}
HWENV_SEEDS=${HWENV_SEEDS:-10}
K=${K:-5,16}
COMMONROAD=${COMMONROAD:-../shared/data/commonroad}

if [ ! -x "$DRKL" ]; then
  echo "table1.sh: $DRKL not found; build it with 'cargo build -p drkl' or set DRKL" >&2
  exit 1
fi

rm -rf "$OUT/corpus"
mkdir -p "$OUT/corpus" "$OUT/logs"
ln -s "$(pwd)/examples/scenes" "$OUT/corpus/examples"

# CommonRoad: the planning problem's ego, then every dynamic obstacle as the ego.
if [ -d "$COMMONROAD" ]; then
  mkdir -p "$OUT/corpus/commonroad"
  n_ok=0
  n_skip=0
  for xml in "$COMMONROAD"/*.xml; do
    base=$(basename "$xml" .xml)
    egos=$(python3 - "$xml" <<'EOF'
import sys, xml.etree.ElementTree as ET
print(" ".join(o.get("id") for o in ET.parse(sys.argv[1]).getroot().iter("dynamicObstacle")))
EOF
)
    for ego in planning $egos; do
      if [ "$ego" = planning ]; then
        args=()
      else
        args=(--ego "$ego")
      fi
      if "$DRKL" import commonroad "$xml" "${args[@]}" -o "$OUT/corpus/commonroad/$base.$ego.json" \
        >>"$OUT/logs/commonroad.log" 2>&1; then
        n_ok=$((n_ok + 1))
        # One scenario gives several scenes: give each its own id (the importer reuses the
        # scenario's), since planning caches and splits by scene id.
        python3 tools/experiments/set_scene_id.py "$OUT/corpus/commonroad/$base.$ego.json" "$base.$ego"
      else
        n_skip=$((n_skip + 1))
      fi
    done
  done
  echo "commonroad: $n_ok scenes imported, $n_skip egos not importable (see $OUT/logs/commonroad.log)" >&2
else
  echo "commonroad: $COMMONROAD absent, skipped" >&2
fi

# highway-env: four environments × HWENV_SEEDS seeds, one scene every 3 policy steps.
if [ -x "$HWENV_PY" ] && "$HWENV_PY" -c "import highway_env" 2>/dev/null; then
  mkdir -p "$OUT/corpus/highway-env" "$OUT/highway-env-logs"
  for env in highway-v0 merge-v0 roundabout-v0 intersection-v0; do
    for seed in $(seq 0 $((HWENV_SEEDS - 1))); do
      log="$OUT/highway-env-logs/$env-$seed.jsonl"
      "$HWENV_PY" tools/highway_env/export.py --env "$env" --seed "$seed" --steps 40 -o "$log" \
        >>"$OUT/logs/highway-env.log" 2>&1
      "$DRKL" import highway-env "$log" -o "$OUT/corpus/highway-env/$env-$seed" --every 3 \
        >>"$OUT/logs/highway-env.log" 2>&1 || echo "highway-env: $log not importable" >&2
    done
  done
  echo "highway-env: $(find "$OUT/corpus/highway-env" -name '*.json' | wc -l) scenes" >&2
else
  echo "highway-env: $HWENV_PY cannot import highway_env, skipped" >&2
fi

common=("$OUT/corpus" --generate "$GENERATE" --seed "$SEED" --k "$K")
"$DRKL" eval retrieval "${common[@]}" --format json --per-scene "$OUT/per_scene.jsonl" \
  -o "$OUT/table1.json"
"$DRKL" eval retrieval "${common[@]}" --format text -o "$OUT/table1.txt" 2>/dev/null
cat "$OUT/table1.txt"
python3 tools/experiments/recompute_table1.py "$OUT/per_scene.jsonl" "$OUT/table1.json"
