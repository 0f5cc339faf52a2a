#!/usr/bin/env bash
# Command-line behaviour of the phongrt executable: help, version, bad flags (one line, exit 2),
# a render that writes a file, determinism across thread counts, failed writes that leave nothing;
# scene files (info, --camera, settings against flags, notes and warnings, bad files); compare: metrics of
# real renders, JSON and heatmap files, threshold exit codes, input errors.
set -u
phongrt="$1"
here=$(cd "$(dirname "$0")" && pwd)
data="$here/data"
scenes="$here/../scenes"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_exit CODE CMD... : runs CMD, checks its exit code, keeps stderr in $tmp/err.
expect_exit() {
  local want=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  [[ $got -eq $want ]] || fail "'$*' exited $got, expected $want; stderr: $(cat "$tmp/err")"
}
# The error is one line, prefixed as DESIGN.md §9 says.
expect_one_error_line() {
  [[ $(wc -l <"$tmp/err") -eq 1 ]] || fail "expected one error line, got: $(cat "$tmp/err")"
  grep -q '^phongrt: error: ' "$tmp/err" || fail "error line lacks the 'phongrt: error: ' prefix: $(cat "$tmp/err")"
}

expect_exit 0 "$phongrt" --version
grep -q '^phongrt [0-9]' "$tmp/out" || fail "--version printed: $(cat "$tmp/out")"
expect_exit 0 "$phongrt" --help
expect_exit 0 "$phongrt" render --help
grep -q -- '--shading' "$tmp/out" || fail "render --help does not list --shading"

expect_exit 2 "$phongrt" render --bogus -o "$tmp/x.png"; expect_one_error_line
expect_exit 2 "$phongrt" render --shading glossy -o "$tmp/x.png"; expect_one_error_line
expect_exit 2 "$phongrt" render --spp 0 -o "$tmp/x.png"; expect_one_error_line
expect_exit 2 "$phongrt" render --width 0 -o "$tmp/x.png"; expect_one_error_line
expect_exit 2 "$phongrt" render --width 1000000 --height 1000000 -o "$tmp/x.png"; expect_one_error_line
expect_exit 2 "$phongrt" render -o "$tmp/x.bmpx"; expect_one_error_line
expect_exit 2 "$phongrt"; expect_one_error_line
[[ -e "$tmp/x.png" || -e "$tmp/x.bmpx" ]] && fail "a rejected command wrote an output file"

# A render writes its file and a summary line naming it.
expect_exit 0 "$phongrt" render -o "$tmp/a.png" --width 64 --height 36 --spp 2
[[ -s "$tmp/a.png" ]] || fail "render wrote no a.png"
grep -q 'a.png' "$tmp/out" || fail "summary line does not name the output: $(cat "$tmp/out")"
grep -q '64x36, 2 spp' "$tmp/out" || fail "summary line lacks resolution and spp: $(cat "$tmp/out")"
head -c 8 "$tmp/a.png" | od -An -c | grep -q 'P   N   G' || fail "a.png is not a PNG"

# Determinism: the same image, byte for byte, with 1 and 2 threads.
expect_exit 0 "$phongrt" render -q -o "$tmp/t1.png" --width 80 --height 45 --spp 4 --threads 1
expect_exit 0 "$phongrt" render -q -o "$tmp/t2.png" --width 80 --height 45 --spp 4 --threads 2
cmp -s "$tmp/t1.png" "$tmp/t2.png" || fail "--threads 1 and --threads 2 images differ"

# Failed writes: non-zero exit, one error line, no file, no temporary left behind.
expect_exit 1 "$phongrt" render -q -o "$tmp/missing/x.png" --width 16 --height 16; expect_one_error_line
echo text >"$tmp/file.txt"
expect_exit 1 "$phongrt" render -q -o "$tmp/file.txt/x.png" --width 16 --height 16; expect_one_error_line
leftovers=$(find "$tmp" -name '.*tmp-*' | wc -l)
[[ $leftovers -eq 0 ]] || fail "temporary files left behind: $(find "$tmp" -name '.*tmp-*')"

# EXR output and the other shading modes run.
expect_exit 0 "$phongrt" render -q -o "$tmp/e.exr" --width 32 --height 18 --shading gouraud --model phong
[[ -s "$tmp/e.exr" ]] || fail "no EXR written"
expect_exit 0 "$phongrt" render -q -o "$tmp/f.jpg" --width 32 --height 18 --shading flat --no-shadows --ambient 0.2

# compare: identical images pass with an infinite PSNR, in linear light by default.
expect_exit 0 "$phongrt" compare --help
grep -q -- '--fail-below' "$tmp/out" || fail "compare --help does not list --fail-below"
expect_exit 0 "$phongrt" compare "$tmp/t1.png" "$tmp/t2.png" --fail-below psnr=100 --fail-below ssim=1
grep -q '^space *linear' "$tmp/out" || fail "compare does not state the linear space: $(cat "$tmp/out")"
grep -Eq '^all .* inf +1\.000000 ' "$tmp/out" || fail "identical images: PSNR not inf or SSIM not 1: $(cat "$tmp/out")"
expect_exit 0 "$phongrt" compare "$tmp/t1.png" "$tmp/t2.png" --space encoded -q
[[ -s "$tmp/out" ]] && fail "compare -q printed: $(cat "$tmp/out")"
expect_exit 0 "$phongrt" compare "$tmp/t1.png" "$tmp/t2.png" --space encoded
grep -q '^space *encoded' "$tmp/out" || fail "compare does not state the encoded space: $(cat "$tmp/out")"

# Two real renders at different spp: finite PSNR, SSIM below 1, thresholds set the exit code.
expect_exit 0 "$phongrt" render -q -o "$tmp/spp1.png" --width 160 --height 90 --spp 1
expect_exit 0 "$phongrt" render -q -o "$tmp/spp16.png" --width 160 --height 90 --spp 16
expect_exit 0 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --json "$tmp/r.json" --heatmap "$tmp/heat.png" \
  --fail-below psnr=10 --fail-above mae=0.5
psnr=$(sed -n 's/^  "psnr": \(.*\),$/\1/p' "$tmp/r.json")
ssim=$(sed -n 's/^  "ssim": \(.*\),$/\1/p' "$tmp/r.json")
[[ "$psnr" =~ ^[0-9]+\.[0-9]+$ ]] || fail "spp 1 vs 16: PSNR is not a finite number: '$psnr'"
awk -v s="$ssim" 'BEGIN { exit !(s > 0.5 && s < 1) }' || fail "spp 1 vs 16: SSIM '$ssim' is not in (0.5, 1)"
for key in psnr ssim rmse mae max_error max_error_at over_threshold_count over_threshold_share space passed; do
  grep -q "^  \"$key\": " "$tmp/r.json" || fail "report.json lacks the key $key"
done
head -c 8 "$tmp/heat.png" | od -An -c | grep -q 'P   N   G' || fail "heat.png is not a PNG"
expect_exit 1 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" -q --fail-below psnr=1000 --fail-above rmse=1
grep -q 'psnr' "$tmp/err" || fail "a failed threshold is not named: $(cat "$tmp/err")"
grep -q 'rmse' "$tmp/err" && fail "a passing threshold is reported as failed: $(cat "$tmp/err")"
expect_exit 1 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" -q --fail-above over_threshold_count=0
expect_exit 0 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --json - --fail-below ssim=0.5
grep -q '^  "passed": true' "$tmp/out" || fail "--json - did not print the JSON report"

# Masks: the EXR's coverage as the lit region; a region metric without a mask is a usage error.
expect_exit 0 "$phongrt" render -q -o "$tmp/m.exr" --width 160 --height 90 --spp 4
expect_exit 0 "$phongrt" compare "$tmp/m.exr" "$tmp/m.exr" --mask "$tmp/m.exr:A" --fail-below lit.psnr=100
grep -q '^lit ' "$tmp/out" || fail "masked compare prints no lit row: $(cat "$tmp/out")"
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --fail-below lit.psnr=40; expect_one_error_line

# Usage and input errors: exit 2, one line naming the file.
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/a.png"; expect_one_error_line
grep -q '160x90' "$tmp/err" && grep -q '64x36' "$tmp/err" || fail "size mismatch does not name both sizes: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/none.png"; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --fail-below bogus=1; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --fail-below psnr; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --space gamma; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --threshold 1/0; expect_one_error_line
# Encoded PNG values lie in [0, 1]: no error can exceed 4/4 = 1.
expect_exit 0 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --threshold 4/4 --space encoded
grep -q '^threshold *1 ' "$tmp/out" || fail "--threshold 4/4 is not 1: $(cat "$tmp/out")"
grep -Eq '^all .* 0 \(0.000%\)$' "$tmp/out" || fail "a pixel is over a threshold of 1: $(cat "$tmp/out")"
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --channels Q; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" --alpha mask; expect_one_error_line
expect_exit 2 "$phongrt" compare "$tmp/spp16.png"; expect_one_error_line
expect_exit 1 "$phongrt" compare "$tmp/spp16.png" "$tmp/spp1.png" -q --json "$tmp/missing/r.json"; expect_one_error_line
leftovers=$(find "$tmp" -name '.*tmp-*' | wc -l)
[[ $leftovers -eq 0 ]] || fail "compare left temporary files: $(find "$tmp" -name '.*tmp-*')"

# --- scene files ---------------------------------------------------------------------------------------------
# png_size FILE: "WxH" from the PNG's IHDR chunk.
png_size() {
  local b
  b=($(od -An -tu1 -j16 -N8 "$1"))
  echo "$(( (b[0] << 24) | (b[1] << 16) | (b[2] << 8) | b[3] ))x$(( (b[4] << 24) | (b[5] << 16) | (b[6] << 8) | b[7] ))"
}

# info: text and JSON.
expect_exit 0 "$phongrt" info default
grep -q '^objects: 3' "$tmp/out" || fail "info default: no 'objects: 3': $(cat "$tmp/out")"
grep -q '^triangles: 334' "$tmp/out" || fail "info default: no 'triangles: 334'"
grep -q "point 'key' intensity 0.85" "$tmp/out" || fail "info default does not list the key light"
grep -q '^headlight: no' "$tmp/out" || fail "info default: the headlight line is wrong"
expect_exit 0 "$phongrt" info "$scenes/default.json" --json
grep -q '"triangles": 334' "$tmp/out" || fail "info --json lacks the triangle count: $(cat "$tmp/out")"
grep -q '"headlight": false' "$tmp/out" || fail "info --json lacks the headlight flag"
if command -v python3 >/dev/null; then
  python3 -c 'import json, sys; d = json.load(sys.stdin); assert d["cameras"][0]["name"] == "default"' <"$tmp/out" ||
    fail "info --json is not one JSON object with the default camera"
fi
expect_exit 0 "$phongrt" info "$data/obj/materials.obj"
grep -q 'checker.png 2x2' "$tmp/out" || fail "info does not list the texture with its size: $(cat "$tmp/out")"
grep -q 'line 15: usemtl' "$tmp/out" || fail "info does not list the warnings"
grep -q '^headlight: yes' "$tmp/out" || fail "info: a scene without lights must say the headlight is used"
expect_exit 0 "$phongrt" info "$data/obj/materials.obj" --json
grep -q '"width": 2' "$tmp/out" || fail "info --json lacks the texture size"
grep -q '"headlight": true' "$tmp/out" || fail "info --json lacks the headlight flag"
# The headlight and framing camera info reports are the ones a render adds (its sidecar records them).
cp "$tmp/out" "$tmp/info.json"
expect_exit 0 "$phongrt" render -q "$data/obj/materials.obj" -o "$tmp/hl.exr" --aov all --width 32 --height 18
if command -v python3 >/dev/null; then
  python3 - "$tmp/info.json" "$tmp/hl.json" <<'PY' || fail "info's headlight_light or framing_camera differ from the render's"
import json, sys
info, side = (json.load(open(p)) for p in sys.argv[1:3])
assert info["headlight_light"] == side["lights"][0], (info["headlight_light"], side["lights"][0])
for key in ("position", "forward", "up", "yfov_deg"):
    assert info["framing_camera"][key] == side["camera"][key], key
PY
fi

# --camera by name and by index; an unknown one is an error.
expect_exit 0 "$phongrt" render -q "$scenes/default.json" --camera default -o "$tmp/c1.png" --width 32 --height 18
expect_exit 0 "$phongrt" render -q "$scenes/default.json" --camera 0 -o "$tmp/c2.png" --width 32 --height 18
cmp -s "$tmp/c1.png" "$tmp/c2.png" || fail "--camera default and --camera 0 differ"
expect_exit 2 "$phongrt" render -q "$scenes/default.json" --camera 3 -o "$tmp/c3.png" --width 32 --height 18
expect_one_error_line
grep -q "no such camera" "$tmp/err" || fail "--camera 3: $(cat "$tmp/err")"

# Notes and warnings go to stderr unless --quiet: no lights → headlight, no camera → framed, loader warnings.
expect_exit 0 "$phongrt" render "$data/obj/materials.obj" -o "$tmp/m.png" --width 32 --height 18
grep -q '^phongrt: note: .*headlight' "$tmp/err" || fail "no headlight note: $(cat "$tmp/err")"
[[ $(grep -c 'headlight' "$tmp/err") -eq 1 ]] || fail "the headlight note is not one line"
grep -q '^phongrt: note: .*frames the whole scene' "$tmp/err" || fail "no auto-frame note: $(cat "$tmp/err")"
grep -q "^phongrt: warning: .*materials.obj: line 15: usemtl 'nosuch'" "$tmp/err" || fail "no loader warning: $(cat "$tmp/err")"
expect_exit 0 "$phongrt" render -q "$data/obj/materials.obj" -o "$tmp/m.png" --width 32 --height 18
[[ -s "$tmp/err" ]] && fail "--quiet still printed: $(cat "$tmp/err")"
# A camera fixing another aspect ratio than the image's: a warning.
printf '%s\n' '{ "version": 1, "shapes": [{ "shape": "box" }],' \
  '  "camera": { "eye": [0, 0, 5], "target": [0, 0, 0], "aspect": 2.0 } }' >"$tmp/aspect.json"
expect_exit 0 "$phongrt" render "$tmp/aspect.json" -o "$tmp/a2.png" --width 32 --height 32
grep -q '^phongrt: warning: .*aspect.json: .*stretched' "$tmp/err" || fail "no aspect warning: $(cat "$tmp/err")"

# The scene file's render settings apply where no flag is given; flags win.
printf '%s\n' '{ "version": 1, "shapes": [{ "shape": "icosphere", "level": 1 }],' \
  '  "lights": [{ "type": "directional", "direction": [0, -1, -1] }],' \
  '  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0] },' \
  '  "render": { "width": 40, "height": 30, "spp": 2, "output": "from_settings.png" } }' >"$tmp/settings.json"
(cd "$tmp" && "$phongrt" render settings.json >"$tmp/out" 2>"$tmp/err") || fail "settings render failed: $(cat "$tmp/err")"
[[ -s "$tmp/from_settings.png" ]] || fail "the scene file's output was not used"
[[ $(png_size "$tmp/from_settings.png") == 40x30 ]] || fail "settings size: $(png_size "$tmp/from_settings.png")"
grep -q '40x30, 2 spp' "$tmp/out" || fail "settings summary: $(cat "$tmp/out")"
(cd "$tmp" && "$phongrt" render settings.json --width 20 --spp 1 -o flags.png >"$tmp/out" 2>"$tmp/err") ||
  fail "flags render failed: $(cat "$tmp/err")"
[[ $(png_size "$tmp/flags.png") == 20x30 ]] || fail "--width did not override the file: $(png_size "$tmp/flags.png")"
grep -q '20x30, 1 spp' "$tmp/out" || fail "flags summary: $(cat "$tmp/out")"

# Loader flags parse; bad values are errors.
expect_exit 0 "$phongrt" info "$data/obj/zup.obj" --up-axis z --allow-outside-paths --ignore-required-extensions
expect_exit 2 "$phongrt" info "$data/obj/zup.obj" --up-axis w; expect_one_error_line
expect_exit 2 "$phongrt" render --gltf-scene -1 -o "$tmp/x.png"; expect_one_error_line

# Bad scene files: "phongrt: error: <file>: ..." on one line, exit 2, no output file.
printf '%s\n' '{ "version": 1,' '  "lights": [ { "type": "point", "position": [0, 1, 0], "colour": [1, 1, 1] } ] }' >"$tmp/typo.json"
expect_exit 2 "$phongrt" render "$tmp/typo.json" -o "$tmp/bad.png"; expect_one_error_line
grep -q "^phongrt: error: $tmp/typo.json: lights\[0\].colour: unknown key" "$tmp/err" || fail "typo: $(cat "$tmp/err")"
printf '%s\n' '{ "version": 1, }' >"$tmp/syntax.json"
expect_exit 2 "$phongrt" info "$tmp/syntax.json"; expect_one_error_line
grep -q "^phongrt: error: $tmp/syntax.json: line 1, column" "$tmp/err" || fail "syntax: $(cat "$tmp/err")"
printf '%s\n' '{ "version": 7 }' >"$tmp/v7.json"
expect_exit 2 "$phongrt" info "$tmp/v7.json"; expect_one_error_line
expect_exit 2 "$phongrt" render "$data/obj/hostile/nan_vertex.obj" -o "$tmp/bad.png"; expect_one_error_line
grep -q "nan_vertex.obj: line 3:" "$tmp/err" || fail "nan vertex: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" render "$tmp/none.json" -o "$tmp/bad.png"; expect_one_error_line
expect_exit 2 "$phongrt" info "$data/obj/checker.png"; expect_one_error_line
[[ -e "$tmp/bad.png" ]] && fail "a rejected scene wrote an output file"

# --- AOVs, sidecar, per-light images, extra lights, profiles, raster ----------------------------------------
expect_exit 0 "$phongrt" render --aov list
grep -q 'light.visibility' "$tmp/out" || fail "--aov list does not list light.visibility"
expect_exit 0 "$phongrt" render -q -o "$tmp/aov.exr" --width 40 --height 24 --aov all
[[ -s "$tmp/aov.exr" && -s "$tmp/aov.json" ]] || fail "--aov all wrote no EXR or no sidecar"
grep -q '"objects"' "$tmp/aov.json" || fail "sidecar lacks objects"
expect_exit 2 "$phongrt" render -q -o "$tmp/aov.png" --aov N; expect_one_error_line
expect_exit 2 "$phongrt" render -q -o "$tmp/x.exr" --aov bogus; expect_one_error_line
expect_exit 0 "$phongrt" render -q -o "$tmp/split.png" --width 40 --height 24 --split-lights
[[ -s "$tmp/split.light.key.png" && -s "$tmp/split.light.sun.shadow.png" ]] || fail "--split-lights wrote no per-light images"
expect_exit 0 "$phongrt" render -q -o "$tmp/lit.png" --width 40 --height 24 --light point:0,4,2:1,0.5,0.2:2 --light dir:0,-1,0
expect_exit 2 "$phongrt" render -q -o "$tmp/x.png" --light spot:0,1,0; expect_one_error_line
expect_exit 2 "$phongrt" render -q -o "$tmp/x.png" --light point:0,1; expect_one_error_line
expect_exit 2 "$phongrt" render -q -o "$tmp/x.png" --light point:0,1,nan; expect_one_error_line
for profile in classic khr three; do
  expect_exit 0 "$phongrt" render -q -o "$tmp/p_$profile.png" --width 40 --height 24 --profile $profile
done
expect_exit 2 "$phongrt" render -q -o "$tmp/x.png" --profile unreal; expect_one_error_line
expect_exit 0 "$phongrt" render -q -o "$tmp/traced.png" --width 96 --height 54 --match-raster
expect_exit 0 "$phongrt" raster -q -o "$tmp/drawn.png" --width 96 --height 54
expect_exit 0 "$phongrt" compare "$tmp/traced.png" "$tmp/drawn.png" -q --fail-below psnr=35
expect_exit 0 "$phongrt" render -q -o "$tmp/ao.png" --width 40 --height 24 --ao-samples 4 --ao-distance 2
expect_exit 0 "$phongrt" render -q -o "$tmp/bvh.png" --width 40 --height 24 --bvh-quality high --compact --no-robust

# --- limits and overwriting ---------------------------------------------------------------------------------
expect_exit 2 "$phongrt" render -q -o "$tmp/x.exr" --width 8000 --height 8000 --aov all --max-memory 100M; expect_one_error_line
grep -q 'image buffers' "$tmp/err" || fail "--max-memory error does not name the image buffers: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" render -q -o "$tmp/x.png" --max-memory 12Q; expect_one_error_line
cp "$tmp/a.png" "$tmp/keep.png"
expect_exit 1 "$phongrt" render -q -o "$tmp/keep.png" --width 16 --height 16 --no-overwrite; expect_one_error_line
cmp -s "$tmp/a.png" "$tmp/keep.png" || fail "--no-overwrite replaced the file"

# --- interruption, checkpoints and resume -------------------------------------------------------------------
# A render long enough to interrupt (a few seconds), stopped with SIGINT after 1 s: exit 130 within a second,
# no image, a checkpoint; resumed, it gives the image of an uninterrupted render byte for byte.
long=(render -q --width 320 --height 180 --spp 1024 --threads 2)
"$phongrt" "${long[@]}" -o "$tmp/stopped.png" --checkpoint "$tmp/run.ckpt" --checkpoint-interval 0.2 &
pid=$!
sleep 1
sent=$(date +%s.%N)
kill -INT $pid
wait $pid; code=$?
stopped=$(date +%s.%N)
if [[ $code -eq 0 ]]; then
  echo "note: the long render finished before the signal; interruption not exercised on this machine"
else
  [[ $code -eq 130 ]] || fail "SIGINT gave exit $code, expected 130"
  awk -v a="$sent" -v b="$stopped" 'BEGIN { exit !(b - a < 1.0) }' || fail "SIGINT took over a second to stop the render"
  [[ -e "$tmp/stopped.png" ]] && fail "an interrupted render wrote its image"
  [[ -s "$tmp/run.ckpt" ]] || fail "an interrupted render left no checkpoint"
  expect_exit 2 "$phongrt" "${long[@]}" -o "$tmp/stopped.png" --resume "$tmp/run.ckpt" --seed 7; expect_one_error_line
  grep -q 'different scene or different settings' "$tmp/err" || fail "a foreign checkpoint was not refused: $(cat "$tmp/err")"
  expect_exit 2 "$phongrt" "${long[@]}" -o "$tmp/stopped.png" --resume "$tmp/run.ckpt" --tile-size 16
  expect_one_error_line
  grep -q 'resume with --tile-size 64' "$tmp/err" || fail "other tiles' checkpoint not named: $(cat "$tmp/err")"
  expect_exit 0 "$phongrt" "${long[@]}" -o "$tmp/stopped.png" --resume "$tmp/run.ckpt"
  expect_exit 0 "$phongrt" "${long[@]}" -o "$tmp/whole.png"
  cmp -s "$tmp/stopped.png" "$tmp/whole.png" || fail "the resumed render differs from an uninterrupted one"
  [[ -e "$tmp/run.ckpt" ]] && fail "the checkpoint was not removed after the render completed"
fi
"$phongrt" "${long[@]}" -o "$tmp/term.png" &
pid=$!
sleep 0.5
kill -TERM $pid
wait $pid; code=$?
[[ $code -eq 143 || $code -eq 0 ]] || fail "SIGTERM gave exit $code, expected 143"
[[ $code -eq 143 && -e "$tmp/term.png" ]] && fail "a terminated render wrote its image"

# Sun studies: bad site, times, dates and zones are one-line errors (exit 2) that write nothing.
place=(--lat 47.3769 --lon 8.5417 --width 32 --height 18)
site=("${place[@]}" --tz Europe/Zurich --date 2024-12-21)
expect_exit 0 "$phongrt" study --help
grep -q -- '--lat' "$tmp/out" || fail "study --help does not list --lat"
expect_exit 2 "$phongrt" study -o "$tmp/s0" --lat 91 --lon 8 --tz +1 --date 2024-12-21; expect_one_error_line
grep -q 'latitude' "$tmp/err" || fail "a bad latitude's error does not say so: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --step 0; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --step abc; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --from 15:00 --to 09:00; expect_one_error_line
grep -q 'start time is after the end time' "$tmp/err" || fail "from > to: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --from 9:60 --to 10:00; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --from 09:00; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${place[@]}" --tz +1 --date 2024-02-30; expect_one_error_line
grep -q 'date' "$tmp/err" || fail "a bad date's error does not say so: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${place[@]}" --tz +1 --date 21.12.2024; expect_one_error_line
grep -q 'YYYY-MM-DD' "$tmp/err" || fail "a bad date's error does not say so: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --end-date 2024-12-01; expect_one_error_line
grep -q 'last date is before' "$tmp/err" || fail "end before start: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${place[@]}" --date 2024-12-21 --tz Mars/Olympus_Mons; expect_one_error_line
grep -q 'Mars/Olympus_Mons' "$tmp/err" || fail "an unknown zone's error does not name it: $(cat "$tmp/err")"
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${place[@]}" --date 2024-12-21 --tz +25; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --frames 5/4; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --name frame.exr; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" "${site[@]}" --name '../f%03d.exr'; expect_one_error_line
expect_exit 2 "$phongrt" study -o "$tmp/s0" --lon 8 --tz +1 --date 2024-12-21; expect_one_error_line
expect_exit 2 "$phongrt" study "${site[@]}"; expect_one_error_line
[[ -e "$tmp/s0" ]] && fail "a rejected study wrote its folder"

# A study writes one image per frame, named by its local time, the sun table and the sun-hours map.
expect_exit 0 "$phongrt" study -o "$tmp/s1" "${site[@]}" --from 09:00 --to 11:00 --step 60 --sun-diameter 0.53 --shadow-samples 4
for f in frame_2024-12-21T0900.exr frame_2024-12-21T1000.exr frame_2024-12-21T1100.exr sun.csv sun_hours.exr sun_hours.png; do
  [[ -s "$tmp/s1/$f" ]] || fail "study wrote no $f"
done
[[ $(wc -l <"$tmp/s1/sun.csv") -eq 4 ]] || fail "sun.csv should have a header and 3 rows: $(cat "$tmp/s1/sun.csv")"
head -1 "$tmp/s1/sun.csv" | grep -qx 'frame,time,azimuth_deg,elevation_deg' || fail "sun.csv header: $(head -1 "$tmp/s1/sun.csv")"
grep -q '^1,2024-12-21T10:00:00+01:00,' "$tmp/s1/sun.csv" || fail "sun.csv lacks the 10:00 row: $(cat "$tmp/s1/sun.csv")"
grep -q 'sun_hours.exr' "$tmp/out" || fail "study summary does not name the map: $(cat "$tmp/out")"
expect_exit 0 "$phongrt" study -q -o "$tmp/s2" "${site[@]}" --from 09:00 --to 10:00 --name 'f%05d.png'
[[ -s "$tmp/s2/f00000.png" && -s "$tmp/s2/f00001.png" ]] || fail "%05d frame names were not used"

# Slices of a study, merged, give the full run's map byte for byte; merge refuses an incomplete set.
study=("${site[@]}" --step 45 --spp 2 --sun-diameter 0.53 --shadow-samples 3 --no-frames -q)
expect_exit 0 "$phongrt" study -o "$tmp/full" "${study[@]}"
expect_exit 0 "$phongrt" study -o "$tmp/parts" "${study[@]}" --frames 1/2
expect_exit 0 "$phongrt" study -o "$tmp/parts" "${study[@]}" --frames 2/2
[[ -s "$tmp/parts/sun_hours.part-1-of-2.exr" && -s "$tmp/parts/sun_hours.part-2-of-2.exr" ]] || fail "no slice maps"
[[ -e "$tmp/parts/sun_hours.exr" ]] && fail "a slice wrote the full map"
expect_exit 0 "$phongrt" study merge "$tmp/parts" -o "$tmp/merged"
cmp -s "$tmp/full/sun_hours.exr" "$tmp/merged/sun_hours.exr" || fail "merged sun_hours.exr differs from the full run's"
cmp -s "$tmp/full/sun_hours.png" "$tmp/merged/sun_hours.png" || fail "merged sun_hours.png differs from the full run's"
expect_exit 2 "$phongrt" study merge "$tmp/parts/sun_hours.part-1-of-2.exr" -o "$tmp/m2"; expect_one_error_line
expect_exit 0 "$phongrt" study -o "$tmp/other" "${study[@]}" --north 30 --frames 2/2
expect_exit 2 "$phongrt" study merge "$tmp/parts/sun_hours.part-1-of-2.exr" "$tmp/other/sun_hours.part-2-of-2.exr" -o "$tmp/m3"
expect_one_error_line
expect_exit 2 "$phongrt" study merge "$tmp/full/sun.csv" -o "$tmp/m4"; expect_one_error_line

if [[ $failures -gt 0 ]]; then echo "$failures CLI check(s) failed"; exit 1; fi
echo "all CLI checks passed"
