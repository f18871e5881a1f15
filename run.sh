#!/usr/bin/env bash
# The main job: package the FMUs (target/fmu/*.fmu). Installs what is missing first.
source "$(dirname "$0")/scripts/env.sh"
cd "$ROOT"
ensure_rust
package_fmus
ls -l target/fmu
