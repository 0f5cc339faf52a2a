#!/usr/bin/env bash
# Command-line behaviour of the phongrt executable: help, version, bad flags (one line, exit 2),
# a render that writes a file, determinism across thread counts, failed writes that leave nothing.
set -u
phongrt="$1"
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
