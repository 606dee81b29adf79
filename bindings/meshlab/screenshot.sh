#!/usr/bin/env bash
# Renders docs/meshlab-geodesic.png: MeshLab 2020.09 showing the plugin's geodesic distance on
# the damaged icosphere (coloured by MeshLab's quality ramp; the flipped faces show dark).
#
#   bash bindings/meshlab/screenshot.sh <plugin build dir> [out.png]
#
# Needs the plugin's CTest to have run once in that build (its private MeshLab host and the
# test meshes in <build>/test-work), and Xvfb, twm, xdotool, xwd (x11-apps) and netpbm.
set -euo pipefail
build="$(cd "$1" && pwd)"
out="${2:-$(dirname "$0")/../../docs/meshlab-geodesic.png}"
work="$build/test-work"
libdir="${MESHLAB_LIBRARY_DIR:-/usr/lib/x86_64-linux-gnu/meshlab}"
tmp="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT

# The test's geodesic script at 96 voxels, without the values file.
sed -e 's/value="48" name="resolution"/value="96" name="resolution"/' \
    -e 's/value="[^"]*" name="valuesFile"/value="" name="valuesFile"/' \
    "$work/geodesic-damaged/script.mlx" > "$tmp/geodesic.mlx"
LD_LIBRARY_PATH="$libdir" xvfb-run -a "$work/host/meshlabserver" -i "$work/damaged.ply" \
    -o "$tmp/geodesic.ply" -m vc vq -s "$tmp/geodesic.mlx" >/dev/null

display=":$((90 + RANDOM % 100))"
Xvfb "$display" -screen 0 1280x900x24 >/dev/null 2>&1 &
sleep 2
DISPLAY="$display" twm >/dev/null 2>&1 &
sleep 1
DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 meshlab "$tmp/geodesic.ply" >/dev/null 2>&1 &
sleep 15
# The viewer paints once the first event arrives.
DISPLAY="$display" xdotool key Return
sleep 3
DISPLAY="$display" xwd -root -silent | xwdtopnm 2>/dev/null |
    pnmcut -left 0 -top 0 -width 853 -height 724 | pnmtopng -compression 9 > "$out"
echo "wrote $out"
