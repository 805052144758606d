#!/usr/bin/env bash
# Every test of the repository, on a fresh machine: installs what the tests need
# (tools/setup.sh), then runs
#   1. the Rust test suites of the workspace (unit, snapshot, CLI, differential, property tests);
#   2. the rule base's own checks: drklc check, fmt --check, test (+ coverage), stats;
#   3. Pellet conformance of the native closure (owlready2 0.49 + Java);
#   4. the language server against real clients: pytest-lsp and headless Neovim;
#   5. the experiments' smoke runs: Table I over bundled + generated (+ CommonRoad) scenes.
# .ci/run calls this script. Exits non-zero on the first failure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
step() { printf '\n==> %s\n' "$*"; }

step "setup"
bash tools/setup.sh

step "cargo test (workspace; the Ascent comparison crate is bench-only)"
cargo build --workspace --exclude drkl-ascent-compare --bins
cargo test --workspace --exclude drkl-ascent-compare --no-fail-fast

step "drklc check / fmt --check / test --coverage / stats on the rule base"
drklc=target/debug/drklc
drkl=target/debug/drkl
"$drklc" check
"$drklc" fmt --check
"$drklc" test --coverage
"$drklc" stats

step "Pellet conformance"
CONFORMANCE_SAMPLE="${CONFORMANCE_SAMPLE:-24}" bash tools/conformance/run.sh

step "language server end to end (pytest-lsp, headless Neovim)"
cargo build -q -p drkl-lsp
(cd lsp/e2e && DRKL_LSP="$root/target/debug/drkl-lsp" "$root/.venv/bin/python" -m pytest -q)
DRKL_LSP="$root/target/debug/drkl-lsp" timeout 120 nvim --headless -u NONE -c "luafile lsp/e2e/nvim_e2e.lua"

step "VS Code extension: vsce package builds the .vsix"
if command -v npm >/dev/null 2>&1; then
    (cd editors/vscode && npm install --no-audit --no-fund --silent && npx vsce package --allow-missing-repository -o "$root/target/drkl.vsix" >/dev/null)
    unzip -l target/drkl.vsix | grep -q 'extension/extension.js' && unzip -l target/drkl.vsix | grep -q 'vscode-languageclient' \
        && echo "target/drkl.vsix: extension and language client packaged"
else
    echo "npm not found: install Node.js (Debian: nodejs npm) to build the VS Code extension" >&2
    exit 1
fi

step "Table I smoke run (bundled + 200 generated scenes$( [ -d ../shared/data/commonroad ] && echo ' + CommonRoad'))"
extra=()
if [ -d ../shared/data/commonroad ]; then extra+=(../shared/data/commonroad); else echo "(../shared/data/commonroad absent: CommonRoad scenes skipped)"; fi
"$drkl" eval retrieval examples/scenes --generate 200 --per-scene target/table1-scenes.jsonl
for d in "${extra[@]}"; do "$drkl" eval retrieval "$d" --format csv; done

echo
echo "all test steps passed"
