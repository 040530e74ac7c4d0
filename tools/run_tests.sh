#!/usr/bin/env bash
# Called by `./spfp test` inside the activated venv: lint, format check, then every test
# (`./spfp test --fast`: the ROS-free tier only, the modules marked `ros` left out).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
fast=0
if [ "${1:-}" = "--fast" ]; then fast=1; shift; fi
[ "$fast" = 1 ] || bash "$ROOT/tools/system_deps.sh"  # the ROS tier's test hosts and browser
echo "[spfp test] ruff check"
ruff check src tests tools
echo "[spfp test] ruff format --check"
ruff format --check src tests tools
if [ "$fast" = 1 ]; then
  echo "[spfp test] pytest, the ROS-free tier"
  exec python -m pytest -p no:cacheprovider -m "not ros" "$@"
fi
echo "[spfp test] pytest"
exec python -m pytest -p no:cacheprovider "$@"
