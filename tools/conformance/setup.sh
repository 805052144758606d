#!/usr/bin/env bash
# Prepares the Pellet conformance harness: Java (Debian's default-jre-headless) when `java`
# is missing, and a virtual environment .venv at the repository root with owlready2 0.49
# (0.50 and 0.51 cannot start Pellet on OpenJDK 17: see shared/design/PELLET.md).
# Idempotent; .ci/run calls it before tools/conformance/run.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

if ! command -v java >/dev/null 2>&1; then
    echo "conformance setup: installing default-jre-headless (java is missing)"
    if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq default-jre-headless >/dev/null
fi
java -version 2>&1 | head -1

venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
    echo "conformance setup: creating $venv"
    python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c 'import owlready2, sys; sys.exit(0 if owlready2.VERSION == "0.49" else 1)' 2>/dev/null; then
    "$venv/bin/python" -m pip install -q --disable-pip-version-check 'owlready2==0.49'
fi
"$venv/bin/python" -c 'import owlready2; print("owlready2", owlready2.VERSION)'
