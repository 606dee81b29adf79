#!/usr/bin/env bash
# The C and C++ tests — the C ABI test (every function with NULL, wrong lengths, NaN and bad
# enums), the C and C++ examples, and the CGAL/OpenMesh validation — under AddressSanitizer +
# UndefinedBehaviorSanitizer (clang; the Rust library itself is not instrumented, but ASan's
# allocator and interceptors see every allocation and copy that crosses the ABI) and under
# valgrind memcheck (which instruments the Rust code too). Any report fails the run.
#
# Environment: DIGILAP_CARGO_TARGET_DIR (reuse a cargo build of the library),
# DIGILAP_SANITIZE_VALIDATION=OFF (skip the CGAL/OpenMesh tests), DIGILAP_SANITIZE_DIR.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="${DIGILAP_SANITIZE_DIR:-$(mktemp -d)}"
cargo_dir="${DIGILAP_CARGO_TARGET_DIR:-$work/cargo}"
validation="${DIGILAP_SANITIZE_VALIDATION:-ON}"
data="$root/data"
common=(-DDIGILAP_CARGO_TARGET_DIR="$cargo_dir" -DDIGILAP_BUILD_VALIDATION="$validation")

# AddressSanitizer + UndefinedBehaviorSanitizer.
# UBSan checks stay recoverable so that the suppressions (ubsan.supp: third-party code only) can
# apply; halt_on_error stops at the first report that is not suppressed.
san="-fsanitize=address,undefined -fno-omit-frame-pointer -g -O1"
CC=clang CXX=clang++ cmake -S "$root" -B "$work/asan" -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" "${common[@]}" >/dev/null
cmake --build "$work/asan" -j 2
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions="$root/tests/sanitize/ubsan.supp" \
    ctest --test-dir "$work/asan" --output-on-failure

# valgrind memcheck on an ordinary build (DIGILAP_MEMCHECK_BUILD: an existing build tree, e.g.
# the consumer test's): invalid reads/writes, uses of uninitialised values and definite leaks
# are errors (rayon's worker threads stay alive at exit: their stacks are "possibly lost").
# Add --track-origins=yes by hand to diagnose a report; it doubles the run time.
b="${DIGILAP_MEMCHECK_BUILD:-}"
if [ -z "$b" ]; then
    b="$work/memcheck"
    cmake -S "$root" -B "$b" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${common[@]}" >/dev/null
    cmake --build "$b" -j 2
fi
vg=(valgrind --quiet --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite
    --show-leak-kinds=definite)
# The bunny examples (about 50 s each under valgrind) run under ASan above; set
# DIGILAP_MEMCHECK_ALL=1 to run them here too.
DIGILAP_DATA="$data" "${vg[@]}" "$b/abi_test" >/dev/null
examples=(sphere_convergence)
[ "${DIGILAP_MEMCHECK_ALL:-0}" = 1 ] && examples+=(bunny)
for example in "${examples[@]}"; do
    "${vg[@]}" "$b/example_c_$example" "$data/bunny-32.vol" >/dev/null
    "${vg[@]}" "$b/example_cpp_$example" "$data/bunny-32.vol" >/dev/null
done
# Cancellation frees everything: the bunny-32 eigenpairs cancelled 0.5 s in (valgrind is slow;
# the latency check is for the plain CTest run, so the status is not checked here).
"${vg[@]}" "$b/example_c_progress" "$data/bunny-32.vol" 0.5 >/dev/null 2>&1 || [ $? -ne 99 ]
if [ "$validation" = ON ]; then
    "${vg[@]}" "$b/validation/validate_cotan" sphere 0.15 >/dev/null
fi
echo "sanitizers: all clean"
