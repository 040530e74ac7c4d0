#!/usr/bin/env bash
# Called by `./spfp test` inside the activated venv: lint, format check, then every test.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash "$ROOT/tools/system_deps.sh"
echo "[spfp test] ruff check"
ruff check src tests tools
echo "[spfp test] ruff format --check"
ruff format --check src tests tools
echo "[spfp test] pytest"
exec python -m pytest -p no:cacheprovider "$@"
