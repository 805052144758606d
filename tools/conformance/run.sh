#!/usr/bin/env bash
# Pellet conformance run (issue 4): the native closure must equal what Pellet entails.
#
#   tools/conformance/run.sh            # setup, build the cases, check a sample with Pellet
#
# Environment (all optional):
#   CONFORMANCE_DIR        where drkg.* and cases/ are written (default target/conformance)
#   CONFORMANCE_SAMPLE     how many cases Pellet checks (default 24; 0 = every case); the
#                          generated ones and the paper's qualitative cases (`paper` in the
#                          name) are always among them
#   CONFORMANCE_SCENES     how many bundled scenes (examples/scenes) to add through
#                          `drkl conformance --cases-only` when target/debug/drkl is built
#                          (default 10)
#   CONFORMANCE_GENERATED  how many merged, jittered scenes to add to the test scenes (default 6)
#   CONFORMANCE_PROFILE    cargo profile for the case generator: dev (default) or release
#                          (release gives native timings worth reporting)
#   CONFORMANCE_BENCH      a Markdown file to append the Pellet/native timing table to
#   JAVA_MEMORY            Pellet's heap in MB (default 8000)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"

bash tools/conformance/setup.sh

out="${CONFORMANCE_DIR:-target/conformance}"
profile="${CONFORMANCE_PROFILE:-dev}"
cargo run -q --profile "$profile" -p drkl-swrl --example conformance_cases -- \
    . --out "$out" --generated "${CONFORMANCE_GENERATED:-6}"

# Bundled scenes through the runtime's own path (`drkl conformance`: adapter, then the
# generated reasoner), added to the test-block cases above.
drkl="${DRKL_BIN:-target/debug/drkl}"
if [ -x "$drkl" ] && "$drkl" conformance --help >/dev/null 2>&1; then
    "$drkl" conformance --cases-only -o "$out" --max "${CONFORMANCE_SCENES:-10}" examples/scenes
else
    echo "conformance: $drkl is not built; bundled scenes skipped (cargo build -p drkl first)"
fi

# CommonRoad scenarios (../shared/data/commonroad, when present) imported by `drkl import`:
# every one whose initial facts stay under CONFORMANCE_MAX_TRIPLES (default 3000), so that
# Pellet's time per scene stays in seconds (PELLET.md).
cr="$root/../shared/data/commonroad"
if [ -x "$drkl" ] && [ -d "$cr" ]; then
    crdir="$out/commonroad-scenes"
    rm -rf "$crdir" && mkdir -p "$crdir"
    picked=()
    for xml in "$cr"/*.xml; do
        name="$(basename "$xml" .xml)"
        if "$drkl" import commonroad "$xml" -o "$crdir/$name.json" >/dev/null 2>&1 \
            && "$drkl" facts "$crdir/$name.json" -o "$crdir/$name.nt" 2>/dev/null \
            && [ "$(wc -l < "$crdir/$name.nt")" -lt "${CONFORMANCE_MAX_TRIPLES:-3000}" ]; then
            picked+=("$crdir/$name.json")
        fi
    done
    echo "conformance: ${#picked[@]} CommonRoad scenarios under ${CONFORMANCE_MAX_TRIPLES:-3000} triples"
    if [ ${#picked[@]} -gt 0 ]; then
        "$drkl" conformance --cases-only -o "$out" "${picked[@]}"
    fi
else
    echo "conformance: ../shared/data/commonroad absent (or drkl not built): CommonRoad scenes skipped"
fi

args=("$out" --include "paper,scene-" --sample "${CONFORMANCE_SAMPLE:-24}" --report "$out/report.json" --negative-control)
if [ -n "${CONFORMANCE_BENCH:-}" ]; then
    args+=(--bench-md "$CONFORMANCE_BENCH")
fi
exec "$root/.venv/bin/python" tools/conformance/pellet_check.py "${args[@]}"
