#!/usr/bin/env bash
# Paired rounds of two phongrt_bench binaries (two builds of phongrt), for comparing them on a shared machine whose
# speed changes from minute to minute. Usage:
#   bench/ab_rounds.sh A_BENCH B_BENCH [SCENES [ROUNDS [WIDTH HEIGHT]]] [-- MORE BENCH OPTIONS]
#   e.g. bench/ab_rounds.sh /tmp/base/phongrt_bench build/release/bench/phongrt_bench terrain:1M,hall:300k 6
#        bench/ab_rounds.sh A B terrain:1M 4 960 540 -- --spp 4
# Defaults: terrain:1M,spheres:1M,hall:300k, 6 rounds, 960×540. Each round runs both binaries once (A then B, then B
# then A in the next round), one thread, CPU time, 5 frames, no memory runs and no models. Printed per scene, as
# medians over the rounds: each binary's render / ceiling and all AOVs / ceiling (measured frame by frame inside one
# process, so they survive a change of the host's speed between runs), and B/A of ms per frame (which does not:
# trust it only when the rounds' own ms agree); and, where both benches report it, render / Embree's time alone
# with AOVs off and on, and the all-AOV render against the ceiling of its own (closest-hit) shadow queries. Each
# run is of a fresh copy of its binary (see below). Needs python3 for the medians.
set -euo pipefail
usage() { echo "usage: $0 A_BENCH B_BENCH [SCENES [ROUNDS [WIDTH HEIGHT]]] [-- MORE BENCH OPTIONS]" >&2; exit 2; }
positional=()
while [[ $# -gt 0 && $1 != -- ]]; do positional+=("$1"); shift; done
[[ $# -gt 0 ]] && shift  # the --
more=("$@")
set -- "${positional[@]}"
[[ $# -ge 2 && $# -le 6 && $# -ne 5 ]] || usage
a=$1 b=$2 scenes=${3:-terrain:1M,spheres:1M,hall:300k} rounds=${4:-6} width=${5:-960} height=${6:-540}
for bin in "$a" "$b"; do
  [[ -x $bin ]] || { echo "$0: '$bin' is not an executable" >&2; exit 2; }
done
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "$0: rounds must be a positive whole number, not '$rounds'" >&2; exit 2; }
command -v python3 >/dev/null || { echo "$0: needs python3 (apt-get install python3)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for ((r = 0; r < rounds; ++r)); do
  order=(a b)
  ((r % 2)) && order=(b a)
  for side in "${order[@]}"; do
    bin=$a
    [[ $side == b ]] && bin=$b
    # A fresh copy of the binary for each run: on this VM one copy of a file can run 10% slower than another
    # byte-identical copy, for as long as its pages stay cached (where its code landed in memory). Copies kept to the
    # end, so that no run reuses another's pages.
    cp "$bin" "$out/bench.$side.$r"
    bin=$out/bench.$side.$r
    "$bin" --scenes "$scenes" --width "$width" --height "$height" --frames 5 --threads 1 --cpu-time --no-memory \
      --models '' --json "$out/$side.$r.json" "${more[@]}" >/dev/null 2>"$out/log" || { cat "$out/log" >&2; exit 1; }
  done
  echo "round $((r + 1)) of $rounds done" >&2
done
python3 - "$out" "$rounds" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
runs = {side: [{row["scene"]: row for row in json.load(open(f"{out}/{side}.{r}.json"))} for r in range(rounds)]
        for side in "ab"}
def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")  # printed as nan: a binary without aov_ms
print(f"{'scene':<14} {'A ratio':>8} {'B ratio':>8} {'A AOVs':>8} {'B AOVs':>8} {'B/A ms':>8} {'B/A AOV ms':>11}")
for scene in runs["a"][0]:
    a = [run[scene] for run in runs["a"]]
    b = [run[scene] for run in runs["b"]]
    ms = [y["render_ms"] / x["render_ms"] for x, y in zip(a, b)]
    aov_ms = [y["aov_ms"] / x["aov_ms"] if "aov_ms" in x and "aov_ms" in y else None for x, y in zip(a, b)]
    print(f"{scene:<14} {median([x['ratio'] for x in a]):8.3f} {median([y['ratio'] for y in b]):8.3f} "
          f"{median([x['aov_ratio'] for x in a]):8.3f} {median([y['aov_ratio'] for y in b]):8.3f} "
          f"{median(ms):8.3f} {median(aov_ms):11.3f}")
    print(f"{'':<14} ms A {[x['render_ms'] for x in a]}  B {[y['render_ms'] for y in b]}")
    if "embree_ratio" in a[0] and "embree_ratio" in b[0]:  # benches since fddc622: against Embree's time alone
        print(f"{'':<14} render/Embree A {median([x['embree_ratio'] for x in a]):.3f} "
              f"B {median([y['embree_ratio'] for y in b]):.3f}, all AOVs A "
              f"{median([x['aov_embree_ratio'] for x in a]):.3f} B {median([y['aov_embree_ratio'] for y in b]):.3f}")
    if "aov_ceiling_ratio" in a[0] and "aov_ceiling_ratio" in b[0]:  # all AOVs against the ceiling of their queries
        print(f"{'':<14} all AOVs / AOV ceiling A {median([x['aov_ceiling_ratio'] for x in a]):.3f} "
              f"B {median([y['aov_ceiling_ratio'] for y in b]):.3f}")
PY
