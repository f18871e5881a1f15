#!/usr/bin/env bash
# The FMU binaries through their C ABI (platform-check/benches/binaries.rs), three builds in one
# run, ROUNDS times round-robin; prints each median and the ratios.
#   baseline  BASELINE_COMMIT built as before issue 15: rustup's default link, glibc's libm
#   libm      this tree, default link: transcendentals from the libm crate
#   zig-2.17  this tree as packaged: cargo-zigbuild against glibc 2.17
# Usage: scripts/bench_binaries.sh [BASELINE_COMMIT] [ROUNDS]
source "$(dirname "$0")/env.sh"
cd "$ROOT"
ensure_rust
base="${1:-ca1928a}" rounds="${2:-3}"
out="$ROOT/target/bench-binaries"
tree="$ROOT/target/bench-baseline"
if [ ! -d "$tree" ]; then git worktree add -q --detach "$tree" "$base"; fi
git -C "$tree" checkout -q --detach "$base"
step "building the baseline ($base) and this tree's binaries"
(cd "$tree" && cargo build --release -q -p fmu-plant -p fmu-controller)
cargo build --release -q -p fmu-plant -p fmu-controller
cargo run --release -q -p build-tools -- package --platforms linux64 --out-dir "$out/fmu"

lay_out() {  # lay_out LABEL XML_ROOT LIB_DIR
    for pair in SpherePlant:fmu_plant SphereController:fmu_controller; do
        local id="${pair%%:*}" lib="${pair##*:}" d="$out/$1/${pair%%:*}"
        mkdir -p "$d/binaries/linux64"
        cp "$2/modelDescription/$id.xml" "$d/modelDescription.xml"
        cp "$3/lib$lib.so" "$d/binaries/linux64/$id.so"
    done
}
lay_out baseline "$tree" "$tree/target/release"
lay_out libm "$ROOT" "$ROOT/target/release"
rm -rf "$out/zig-2.17"
for id in SpherePlant SphereController; do
    mkdir -p "$out/zig-2.17/$id" && (cd "$out/zig-2.17/$id" && unzip -q -o "$out/fmu/$id.fmu")
done
spec=""
for label in baseline libm zig-2.17; do spec+="$label=$out/$label/SpherePlant|$out/$label/SphereController;"; done

results="$out/medians.tsv"
: > "$results"
for round in $(seq "$rounds"); do
    step "round $round of $rounds"
    PLATFORM_CHECK_BENCH="$spec" cargo bench -q -p platform-check --bench binaries -- --noplot >/dev/null
    for f in target/criterion/"binaries h=0.01"/*/new/estimates.json; do
        name="$(basename "$(dirname "$(dirname "$f")")")"
        median="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["median"]["point_estimate"])' "$f")"
        printf '%s\t%s\t%s\n' "$round" "$name" "$median" >> "$results"
    done
done
python3 - "$results" <<'PY'
import collections, statistics, sys
rows = collections.defaultdict(list)
for line in open(sys.argv[1]):
    _, name, ns = line.rstrip("\n").split("\t")
    rows[name].append(float(ns))
print(f"{'benchmark':60} median over rounds (ns)   rounds")
med = {n: statistics.median(v) for n, v in rows.items()}
for n in sorted(med):
    print(f"{n:60} {med[n]:10.1f}   {' '.join(f'{x:.1f}' for x in rows[n])}")
for part in ("plant", "controller"):
    pick = {label: next(v for n, v in med.items() if n.startswith(label) and part in n) for label in ("baseline", "libm", "zig-2.17")}
    print(f"{part}: libm/baseline {pick['libm'] / pick['baseline']:.3f}, zig-2.17/libm {pick['zig-2.17'] / pick['libm']:.3f}, zig-2.17/baseline {pick['zig-2.17'] / pick['baseline']:.3f}")
PY
