#!/usr/bin/env bash
# Installs what the tests need on a fresh machine (idempotent; root or sudo for apt):
#   - Debian packages: a Java runtime for Pellet (only when `java` is missing), Neovim (the
#     LSP end-to-end test's editor), Graphviz (SVG from `drklc graph`), npm and unzip (the
#     VS Code extension's package);
#   - .venv at the repository root with owlready2 0.49 (Pellet) and pytest-lsp.
# A Rust toolchain (cargo) must already be there.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found — install a Rust toolchain (rustup) first" >&2
    exit 2
fi

if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
missing=()
command -v java >/dev/null 2>&1 || missing+=(default-jre-headless)
command -v nvim >/dev/null 2>&1 || missing+=(neovim)
command -v dot >/dev/null 2>&1 || missing+=(graphviz)
command -v unzip >/dev/null 2>&1 || missing+=(unzip)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# Pellet through owlready2 0.49 (0.50+ cannot start Pellet on OpenJDK 17; shared/design/PELLET.md).
bash tools/conformance/setup.sh

if ! .venv/bin/python -c 'import pytest_lsp' 2>/dev/null; then
    echo "setup: installing pytest-lsp into .venv"
    .venv/bin/python -m pip install -q --disable-pip-version-check pytest-lsp
fi
.venv/bin/python -c 'import pytest_lsp, owlready2; print("setup: pytest-lsp and owlready2", owlready2.VERSION, "ready")'
nvim --version | head -1
