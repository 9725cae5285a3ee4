#!/usr/bin/env bash
# Set up (if needed) and start the CLASP terminal app. Extra arguments go to `clasp`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/clasp "$@"
