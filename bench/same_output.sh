#!/usr/bin/env bash
# Do two builds of phongrt write the same bits? For changes meant to be speed only. Usage:
#   bench/same_output.sh A_PHONGRT B_PHONGRT
#   e.g. bench/same_output.sh /tmp/base/phongrt build/release/phongrt
# Renders every scene in scenes/ under 16 option sets (shading modes, models, profiles, every AOV at 1, 2 and 4
# samples, 11 samples, ambient occlusion, both packet widths, tiles of 64 (the default), 13, 12, 7 and 6) at
# 320×180, the default scene and the Cornell box at three more sizes, and 12 sun studies (6 option sets × 2 scenes,
# every file they write), with both binaries, and compares each output byte for byte (JSON files with the output
# folder's path masked). Where the shared scenes folder (../shared/scenes) is present, also its glTF and OBJ models
# (textures, wrap modes, alpha, instancing) under 3 option sets. Prints what differs; exits 1 if anything does.
# Takes about 3 minutes on two cores.
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 A_PHONGRT B_PHONGRT" >&2; exit 2; }
a=$1 b=$2
for bin in "$a" "$b"; do
  [[ -x $bin ]] || { echo "$0: '$bin' is not an executable" >&2; exit 2; }
done
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
compared=0 differ=0
same() {  # same FILE_A FILE_B LABEL
  compared=$((compared + 1))
  if [[ $1 == *.json ]]; then
    cmp -s <(sed "s#$out/a#OUT#g" "$1") <(sed "s#$out/b#OUT#g" "$2") && return
  else
    cmp -s "$1" "$2" && return
  fi
  echo "differs: $3"
  differ=$((differ + 1))
}
both() {  # both NAME ARGS... (with @OUT@ for the output path): runs both binaries
  local name=$1
  shift
  for side in a b; do
    local bin=$a
    [[ $side == b ]] && bin=$b
    mkdir -p "$out/$side"
    "$bin" "${@//@OUT@/$out/$side/$name}" -q >/dev/null 2>"$out/err" ||
      { echo "$0: $bin failed on $name: $(cat "$out/err")" >&2; exit 1; }
  done
}

sets=("--aov all" "" "--shading flat" "--shading gouraud" "--model phong" "--profile three" "--profile khr"
      "--spp 4 --aov all" "--ao-samples 4" "--spp 2 --aov all --tile-size 13" "--aov all --tile-size 7 --threads 1"
      "--aov all --tile-size 12" "--aov all --packet-width 8" "--aov all --packet-width 8 --tile-size 6"
      "--aov all --packet-width 8 --spp 2" "--spp 11 --tile-size 13")
for scene in scenes/*.json; do
  for i in "${!sets[@]}"; do
    name=$(basename "$scene" .json).$i.exr
    # shellcheck disable=SC2086  # the option sets are word lists
    both "$name" render "$scene" -o @OUT@ --width 320 --height 180 ${sets[i]}
    same "$out/a/$name" "$out/b/$name" "$scene ${sets[i]}"
  done
done
for size in "322 181" "101 37" "960 540"; do
  for scene in scenes/default.json scenes/cornell-box.json; do
    name=$(basename "$scene" .json).${size/ /x}.exr
    both "$name" render "$scene" -o @OUT@ --width "${size% *}" --height "${size#* }" --aov all
    same "$out/a/$name" "$out/b/$name" "$scene at ${size/ /x}"
  done
done

model_sets=("--aov all" "--spp 2 --profile three" "--shading gouraud --packet-width 8")
if [[ -d ../shared/scenes ]]; then
  while IFS= read -r model; do
    for i in "${!model_sets[@]}"; do
      name=model.$(basename "$model").$i.exr
      # shellcheck disable=SC2086
      both "$name" render "$model" -o @OUT@ --width 320 --height 180 ${model_sets[i]}
      same "$out/a/$name" "$out/b/$name" "$model ${model_sets[i]}"
    done
  done < <(find ../shared/scenes -name '*.gltf' -o -name '*.glb' -o -name '*.obj' | sort)
fi

study_sets=("" "--occluders" "--keep-lights" "--sun-diameter 0.53 --shadow-samples 4" "--spp 2"
            "--shading gouraud --model phong")
for scene in default scenes/cornell-box.json; do
  for i in "${!study_sets[@]}"; do
    name=study.$(basename "$scene" .json).$i
    # shellcheck disable=SC2086
    both "$name" study "$scene" -o @OUT@ --lat 48.85 --lon 2.35 --tz +1 --date 2024-06-21 --from 08:00 --to 16:00 \
      --step 60 --width 240 --height 135 ${study_sets[i]}
    while IFS= read -r file; do
      same "$out/a/$name/$file" "$out/b/$name/$file" "study of $scene ${study_sets[i]}: $file"
    done < <(cd "$out/a/$name" && find . -type f | sort)
    if [[ $(cd "$out/a/$name" && find . -type f | sort) != $(cd "$out/b/$name" && find . -type f | sort) ]]; then
      echo "differs: study of $scene ${study_sets[i]}: not the same files"
      differ=$((differ + 1))
    fi
  done
done
echo "$compared outputs compared, $differ differ"
((differ == 0))
