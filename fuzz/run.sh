#!/usr/bin/env bash
# Bounded fuzzing: each target for FUZZ_SECONDS (default 60) from the committed corpus, with
# AddressSanitizer, a 2 GB RSS limit and a 2 GB single-allocation limit (no unbounded
# allocation; faer's gemm reserves a fixed 2 × L3 per thread, 960 MiB on this machine, so a
# tighter malloc limit trips on a bounded, input-independent reservation). New corpus entries land in a scratch copy; a crash fails the run and leaves its
# reproducer in fuzz/artifacts/<target>/ (commit it under fuzz/regressions/<target>/).
# Builds with plain cargo and the instrumentation flags cargo-fuzz passes (SanitizerCoverage as
# libFuzzer expects it, AddressSanitizer, --cfg fuzzing), so CI needs no `cargo install`; the
# layout stays cargo-fuzz's, so `cargo fuzz run <target>` works too. Stable Rust is enough with
# RUSTC_BOOTSTRAP=1 (-Z sanitizer).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
seconds="${FUZZ_SECONDS:-60}"
export RUSTC_BOOTSTRAP=1
cd "$here"
scratch="$(mktemp -d)"
host="$(rustc -vV | sed -n 's/^host: //p')"
# --target keeps build scripts and proc-macros uninstrumented.
RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Zsanitizer=address \
-Cforce-frame-pointers" \
    cargo build --locked --release --target "$host" --bins
bin="$here/target/$host/release"
# FUZZ_BUILD_ONLY=1: the build alone (CI starts it early, in the background).
[ "${FUZZ_BUILD_ONLY:-0}" = 1 ] && exit 0
# The targets side by side (libFuzzer is single-threaded; 2 cores share the runs).
pids=()
targets="vol_reader longvol_reader pgm3d_reader nifti_reader nrrd_reader metaimage_reader mgh_reader mesh_reader shape_spec c_abi"
for target in $targets; do mkdir -p "artifacts/$target"; done
for target in $targets; do
    mkdir -p "$scratch/$target"
    cp -r "corpus/$target/." "$scratch/$target/" 2>/dev/null || true
    "$bin/$target" "$scratch/$target" \
        -artifact_prefix="$here/artifacts/$target/" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
        -max_len=4096 -print_final_stats=1 >"$scratch/$target.log" 2>&1 &
    pids+=($!)
done
failed=0
for i in "${!pids[@]}"; do
    target=$(echo $targets | cut -d' ' -f$((i + 1)))
    if wait "${pids[$i]}"; then
        grep -E "^Done|stat::number_of_executed_units" "$scratch/$target.log" | sed "s/^/$target: /"
    else
        echo "fuzz target $target failed:" >&2
        tail -40 "$scratch/$target.log" >&2
        failed=1
    fi
done
[ "$failed" = 0 ] || exit 1
echo "fuzzing: no crash in ${seconds}s per target"
