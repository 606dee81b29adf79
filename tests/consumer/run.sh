#!/usr/bin/env bash
# Builds the CMake project (cargo inside, offline), runs CTest (the C and C++ examples),
# installs into a fresh prefix, then builds and runs the consumers against that prefix:
# with find_package(digilap CONFIG) and with pkg-config, from C and C++.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="${DIGILAP_CONSUMER_DIR:-$(mktemp -d)}"
prefix="$work/prefix"
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' "$root/Cargo.toml" | head -n 1)"
major="${version%%.*}"
# The SONAME's version: 0.<minor> for 0.x releases, <major> from 1.0 on (CMakeLists.txt).
if [ "$major" = 0 ]; then soversion="0.$(echo "$version" | cut -d. -f2)"; else soversion="$major"; fi
cargo fetch --locked --manifest-path "$root/Cargo.toml" >/dev/null
# DIGILAP_BUILD_VALIDATION=ON adds the CGAL/OpenMesh validation tests to CTest (needs
# libcgal-dev, libeigen3-dev, libopenmesh-dev).
cmake -S "$root" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
    -DDIGILAP_BUILD_VALIDATION="${DIGILAP_BUILD_VALIDATION:-OFF}" >/dev/null
cmake --build "$work/build" -j 2
ctest --test-dir "$work/build" --output-on-failure
cmake --install "$work/build" --prefix "$prefix" >/dev/null

lib="$prefix/lib"
[ -d "$prefix/lib64" ] && lib="$prefix/lib64"
# The installed shared library carries its SONAME and the development links.
readelf -d "$lib/libdigilap.so.$version" | grep -q "SONAME.*libdigilap.so.$soversion\]"
[ -L "$lib/libdigilap.so.$soversion" ] && [ -L "$lib/libdigilap.so" ]

# find_package(digilap CONFIG REQUIRED)
cmake -S "$root/tests/consumer/cmake" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/consumer" -j 2 >/dev/null
LD_LIBRARY_PATH="$lib" "$work/consumer/consumer_c"
LD_LIBRARY_PATH="$lib" "$work/consumer/consumer_cpp"
"$work/consumer/consumer_cpp_static"
# The binaries record the SONAME, not a build path.
readelf -d "$work/consumer/consumer_c" | grep -q "NEEDED.*libdigilap.so.$soversion\]"

# pkg-config
export PKG_CONFIG_PATH="$lib/pkgconfig"
[ "$(pkg-config --modversion digilap)" = "$version" ]
cc -std=c11 -Wall -Werror "$root/tests/consumer/main.c" $(pkg-config --cflags --libs digilap) -o "$work/pc_c"
c++ -std=c++17 -Wall -Werror "$root/tests/consumer/main.cpp" $(pkg-config --cflags --libs digilap) -o "$work/pc_cpp"
LD_LIBRARY_PATH="$lib" "$work/pc_c"
LD_LIBRARY_PATH="$lib" "$work/pc_cpp"
# The Python binding against the installed library.
DIGILAP_LIBRARY="$lib/libdigilap.so.$version" PYTHONPATH="$root/bindings/python" \
    python3 -m pytest -q -p no:cacheprovider "$root/bindings/python/tests"
echo "consumers: all passed"
