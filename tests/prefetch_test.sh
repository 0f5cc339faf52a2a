#!/usr/bin/env bash
# The render loop's software prefetches are in the binary: the film's rows (prefetchnta, in prefetch_rows, or where
# the compiler inlined it) and the hit records' index rows (prefetcht0, in prefetch_index_rows<16> or the
# trace_packet<16> that inlines it); and so are the film's non-temporal stores (movntps, in both kernels' stream_bytes
# or where it is inlined). g++ 12 had silently dropped __builtin_prefetch from such loops (src/prefetch.h); nothing
# else would notice, since a missing prefetch or an ordinary store in place of a streaming one changes no output.
# Skipped (exit 77) without objdump.
set -u
binary="$1"
command -v objdump >/dev/null || { echo "skipped: no objdump (binutils)"; exit 77; }
# Each function's name, then how many of each prefetch it holds.
counts=$(objdump -d --no-show-raw-insn -C "$binary" | awk '
  /^[0-9a-f]+ <.*>:$/ { name = $0; next }
  /\tprefetcht0/ { t0[name]++ }
  /\tprefetchnta/ { nta[name]++ }
  /\tv?movntps/ { nt[name]++ }
  END {
    for (f in t0) print "t0", t0[f], f
    for (f in nta) print "nta", nta[f], f
    for (f in nt) print "nt", nt[f], f
  }')
failures=0
if ! grep -q '^nta .*<.*\(prefetch_rows\|prefetch_film_rows\|render_tile\)' <<<"$counts"; then
  echo "FAIL: no prefetchnta in prefetch_rows, prefetch_film_rows or render_tile: the film's rows are not prefetched"
  failures=$((failures + 1))
fi
if ! grep -q '^t0 .*<.*\(prefetch_index_rows<16>\|trace_packet<16>\)' <<<"$counts"; then
  echo "FAIL: no prefetcht0 in prefetch_index_rows<16> or trace_packet<16>: the hits' index rows are not prefetched"
  failures=$((failures + 1))
fi
for kernels in baseline_kernels avx512_kernels; do
  if ! grep -q "^nt .*<.*${kernels}::\(stream_bytes\|stream_block_row\|render_tile<16>\)" <<<"$counts"; then
    echo "FAIL: no movntps in ${kernels}' stream_bytes, stream_block_row or render_tile<16>: the film is not streamed"
    failures=$((failures + 1))
  fi
done
[[ $failures == 0 ]] && echo "the film's and the index rows' prefetches and the film's streaming stores are in $binary"
exit $((failures > 0))
