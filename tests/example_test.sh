#!/usr/bin/env bash
# The README's library example (examples/render_file.cpp) renders the same image, byte for byte, as the CLI
# with the same settings, pixel for pixel (the CLI's file also carries metadata): the example shows the
# library's real defaults, not a private path.
set -u
example="$1" phongrt="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$example" default "$tmp/lib.png" >/dev/null || { echo "FAIL: the example failed"; exit 1; }
"$phongrt" render default -q --width 640 --height 360 --spp 4 --model blinn-phong -o "$tmp/cli.png" ||
  { echo "FAIL: phongrt render failed"; exit 1; }
"$phongrt" compare "$tmp/cli.png" "$tmp/lib.png" -q --space encoded --fail-above max_error=0 ||
  { echo "FAIL: the example's image differs from phongrt render's"; exit 1; }
"$example" "$tmp/none.gltf" "$tmp/x.png" 2>"$tmp/err" && { echo "FAIL: a missing scene did not fail"; exit 1; }
grep -q 'none.gltf' "$tmp/err" || { echo "FAIL: the error does not name the file: $(cat "$tmp/err")"; exit 1; }
[[ -e "$tmp/x.png" ]] && { echo "FAIL: a failed example wrote its output"; exit 1; }
echo "example_test: ok"
