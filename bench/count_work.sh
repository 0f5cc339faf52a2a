#!/bin/bash
# Instruction counts per pixel of the render loop's parts against the bare-Embree ceiling, under valgrind's
# callgrind (deterministic, unlike timings on a shared machine). Usage:
#   bench/count_work.sh [BUILD_DIR] [count_work options...]     e.g. bench/count_work.sh build/release --scene hall:300k
# The build should be a release build; function names are matched in callgrind's inclusive costs.
set -euo pipefail
build=${1:-build/release}
shift || true
command -v valgrind >/dev/null || { echo "count_work.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
width=480 height=270
args=("$@")
for ((i = 0; i < ${#args[@]}; ++i)); do
  [[ ${args[i]} == --width ]] && width=${args[i + 1]}
  [[ ${args[i]} == --height ]] && height=${args[i + 1]}
done
# Highway (libhwy, loaded through OpenImageIO's JPEG XL reader) times itself with rdtscp when it loads; valgrind 3.19
# cannot run that instruction on hosts whose CPUID hides it, and stops with SIGILL before main(). A stand-in for that
# one function, preloaded, lets the workload start; nothing phongrt runs calls it.
preload=()
if [[ $(ldd "$build/bench/count_work") == *libhwy.so* ]]; then
  printf 'namespace hwy::platform { double TimerResolution() { return 1e-9; } }\n' > "$out/hwy_timer.cpp"
  printf 'HWY_0 { global: *; };\n' > "$out/hwy_timer.map"
  ${CXX:-c++} -O1 -shared -fPIC -Wl,--version-script="$out/hwy_timer.map" -o "$out/hwy_timer.so" "$out/hwy_timer.cpp" &&
    preload=(env LD_PRELOAD="$out/hwy_timer.so")
fi
"${preload[@]}" valgrind --tool=callgrind --callgrind-out-file="$out/cg" "$build/bench/count_work" "$@" >/dev/null 2>"$out/log" ||
  { cat "$out/log" >&2; exit 1; }
callgrind_annotate --inclusive=yes "$out/cg" 2>/dev/null | grep -v "=>" > "$out/costs"
cost() { grep -E "$1" "$out/costs" | head -1 | awk '{gsub(",", "", $1); print $1}'; }
render=$(cost "render_tile<16>"); shade=$(cost "shade_packet<16>"); surface=$(cost "make_surface_points\(phongrt::Scene const&, int")
intersect=$(cost "Accel::intersect\(phongrt::RayPacket<16>"); occluded=$(cost "Accel::occluded\(phongrt::RayPacket<16>" || true)
ceiling=$(cost "CeilingScene::trace\(phongrt")
# Shadow queries that are intersects (the light-occluder AOV asks for the nearest blocker): the part of
# Accel::intersect's cost that shade_packet calls, from the caller tree.
callgrind_annotate --inclusive=yes --tree=caller "$out/cg" 2>/dev/null > "$out/callers"
shadow_intersect=$(awk '/^$/ { sum = 0; next }
  / < .*shade_packet<16>/ { v = $1; gsub(",", "", v); sum += v }
  / \* .*Accel::intersect\(phongrt::RayPacket<16>/ { print sum + 0; exit }' "$out/callers")
awk -v r="$render" -v s="$shade" -v m="$surface" -v i="$intersect" -v o="${occluded:-0}" -v c="$ceiling" \
    -v si="${shadow_intersect:-0}" \
    -v px=$((width * height)) 'BEGIN {
  r /= 2; s /= 2; m /= 2; i /= 2; o /= 2; si /= 2;  # two renders, one ceiling trace
  # i: every intersect (camera rays, and shadow rays where si > 0); o: occluded shadow queries
  printf "instructions per pixel (%d pixels)\n", px
  printf "  render loop       %6.0f\n", r / px
  printf "    Embree queries  %6.0f\n", (i + o) / px
  printf "    hit records     %6.0f\n", m / px
  printf "    shading (own)   %6.0f\n", (s - o - si) / px
  printf "    loop (own)      %6.0f\n", (r - s - m - (i - si)) / px
  printf "  ceiling           %6.0f\n", c / px
  printf "  ceiling / render  %6.3f\n", c / r
}'
