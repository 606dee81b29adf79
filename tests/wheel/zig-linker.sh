#!/bin/sh
# The linker of the wheel's library (tests/wheel/run.sh): zig's cc against glibc 2.17, so that
# the library needs nothing newer than manylinux2014 allows. Only this final link uses zig: the
# Rust libraries it links do not depend on the glibc version, so they are the ones the host
# build (CMake's, `pip install .`) already made.
exec maturin zig cc -- -g -fno-sanitize=all -target x86_64-linux-gnu.2.17 "$@"
