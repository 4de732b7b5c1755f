#!/usr/bin/env bash
# The Python tests: a fresh virtual environment, the package built and installed by pip (maturin,
# release profile) with its test dependencies, then pytest. Any failure fails the script.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
python="${PYTHON:-python3}"
venv="$(mktemp -d)/venv"
trap 'rm -rf "$(dirname "$venv")"' EXIT
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$root/crates/python[test]"
cd "$root/crates/python"
"$venv/bin/python" -m pytest -q -p no:cacheprovider tests
