#!/usr/bin/env bash
# The render kernels' instruction sets give the same bits: renders (every shading mode, reflection model and
# profile, area lights, spot cones, an orthographic camera, 1 and 4 spp with every AOV, ambient occlusion) and a sun
# study with frames and its map, made with the AVX-512 kernels and with PHONGRT_ISA=baseline, compared byte for
# byte. Skipped (exit 77) where the CPU has no AVX-512: there is only one form to run.
set -u
phongrt="$1"
here=$(cd "$(dirname "$0")" && pwd)
scenes="$here/../scenes"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$phongrt" --version | grep -q 'kernels: avx512'; then
  echo "skipped: this CPU has no AVX-512 ($("$phongrt" --version))"
  exit 77
fi
failures=0 compared=0
both() {  # both NAME OUTPUT-SUFFIX ARGS...: runs the command in both forms, compares every file it wrote
  local name=$1 suffix=$2; shift 2
  mkdir -p "$tmp/fast/$name" "$tmp/base/$name"
  "$phongrt" "${@//@OUT@/$tmp/fast/$name/out$suffix}" -q >/dev/null 2>"$tmp/err" || { echo "FAIL: $name: $(cat "$tmp/err")"; failures=$((failures + 1)); return; }
  PHONGRT_ISA=baseline "$phongrt" "${@//@OUT@/$tmp/base/$name/out$suffix}" -q >/dev/null 2>"$tmp/err" ||
    { echo "FAIL: $name (baseline): $(cat "$tmp/err")"; failures=$((failures + 1)); return; }
  local file other
  while IFS= read -r file; do
    other=$tmp/base/$name/${file#"$tmp/fast/$name/"}
    if [[ $file == *.json ]]; then  # sidecars name their own output paths
      same=$(cmp -s <(sed "s#$tmp/fast/#OUT/#g" "$file") <(sed "s#$tmp/base/#OUT/#g" "$other") && echo y)
    else
      same=$(cmp -s "$file" "$other" && echo y)
    fi
    [[ $same == y ]] || { echo "FAIL: $name: ${file##*/} differs between the AVX-512 and the baseline kernels"; failures=$((failures + 1)); }
    compared=$((compared + 1))
  done < <(find "$tmp/fast/$name" -type f)
  [[ $(find "$tmp/base/$name" -type f | wc -l) -eq $(find "$tmp/fast/$name" -type f | wc -l) ]] ||
    { echo "FAIL: $name: the two forms wrote different sets of files"; failures=$((failures + 1)); }
}
size=(--width 64 --height 48)
render_both() {  # render_both SCENE OPTIONS...
  local scene=$1; shift
  local tag="${scene}_${size[1]}x${size[3]}_$(echo "$*" | tr -c 'a-z0-9' '_')"
  both "$tag" .exr render "$scenes/$scene.json" "${size[@]}" "$@" -o @OUT@
}
for opts in "--shading phong" "--shading gouraud" "--shading flat" "--model phong" "--profile three" \
            "--profile khr --ao-samples 2" "--spp 4 --aov all" "--aov all"; do
  # shellcheck disable=SC2086
  render_both default $opts
done
render_both cornell-box --spp 4 --aov all
render_both cornell-box --aov all
size=(--width 70 --height 50)  # tiles at the right and bottom edges that are not whole blocks
render_both default --aov all
size=(--width 64 --height 48)
render_both area-light-soft-shadows --shading phong
render_both area-light-soft-shadows --shading gouraud --spp 2
render_both spot-light-cone --profile three
render_both orthographic-camera --shading flat
render_both materials-override --model phong --aov all
site=(--lat 48.85 --lon 2.35 --tz +1 --date 2024-06-21 --from 09:00 --to 15:00 --step 90)
both study "" study "$scenes/default.json" "${site[@]}" "${size[@]}" -o @OUT@
both soft-study "" study "$scenes/default.json" "${site[@]}" "${size[@]}" --sun-diameter 0.53 --spp 2 -o @OUT@
echo "$compared files compared"
[[ $compared -ge 30 ]] || { echo "FAIL: only $compared files compared"; failures=$((failures + 1)); }
[[ $failures -eq 0 ]]
