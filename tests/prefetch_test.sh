#!/usr/bin/env bash
# The render loop's software prefetch of the hit records' index rows is in the binary (prefetcht0, in
# prefetch_index_rows<16> or the trace_packet<16> that inlines it), and so are the film's non-temporal stores
# (movntps, in both kernels' stream_bytes or where it is inlined). g++ 12 had silently dropped __builtin_prefetch from
# such loops (src/prefetch.h); nothing else would notice, since a missing prefetch or an ordinary store in place of a
# streaming one changes no output. Skipped (exit 77) without objdump.
set -u
binary="$1"
command -v objdump >/dev/null || { echo "skipped: no objdump (binutils)"; exit 77; }
# Each function's name, then how many of each prefetch it holds.
counts=$(objdump -d --no-show-raw-insn -C "$binary" | awk '
  /^[0-9a-f]+ <.*>:$/ { name = $0; next }
  /\tprefetcht0/ { t0[name]++ }
  /\tv?movntps/ { nt[name]++ }
  END {
    for (f in t0) print "t0", t0[f], f
    for (f in nt) print "nt", nt[f], f
  }')
failures=0
if ! grep -q '^t0 .*<.*\(prefetch_index_rows<16>\|trace_packet<16>\)' <<<"$counts"; then
  echo "FAIL: no prefetcht0 in prefetch_index_rows<16> or trace_packet<16>: the hits' index rows are not prefetched"
  failures=$((failures + 1))
fi
for kernels in baseline_kernels avx512_kernels; do
  streaming="stream_bytes\|stream_stage_rows\|render_tile<16>\|render_tile_as<16, "
  if ! grep -q "^nt .*<.*${kernels}::\($streaming\)" <<<"$counts"; then
    echo "FAIL: no movntps in ${kernels}' stream_bytes, stream_stage_rows or render_tile(_as)<16>: the film is not" \
      "streamed"
    failures=$((failures + 1))
  fi
done
[[ $failures == 0 ]] && echo "the index rows' prefetches and the film's streaming stores are in $binary"
exit $((failures > 0))
