#!/usr/bin/env bash
# The main job on the bundled defaults: check the rule base (drkl.toml → rules-src/ +
# ontology/), then reason over the paper's qualitative scene (a car ahead brakes hard with no
# visible cause; a pedestrian hidden behind it) and print the risk evidence and the VLM prompt.
# Needs only cargo. Any scene file can be given instead: tools/demo.sh path/to/scene.json
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scene="${1:-examples/scenes/d4_paper_hidden_pedestrian.json}"
cargo build -q -p drklc -p drkl
echo "==> drklc check"
target/debug/drklc check
echo "==> drkl reason $scene"
target/debug/drkl reason "$scene" --format text
echo "==> drkl prompt $scene --mode both"
target/debug/drkl prompt "$scene" --mode both
