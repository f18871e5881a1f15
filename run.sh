#!/usr/bin/env bash
# The main job: package the FMUs and the coupled system (target/fmu/), then run the paper's four
# scenarios with the co-simulation master (results/: CSV, plots, metrics.md). Installs what is missing.
# Usage: ./run.sh [OUT_DIR]
source "$(dirname "$0")/scripts/env.sh"
cd "$ROOT"
ensure_rust
package_fmus
run_paper "${1:-results}"
