// row_loads.h — sixteen lanes' rows of two to four 32-bit values (a uv, a vertex's xyz, a texel's rgba) as the
// arrays of their columns, in AVX-512: one load per lane and a 4×4 transpose per 128-bit block. On this machine's
// Zen 5 that takes about a third of the time of one 16-lane gather per column (17 against 50 ns for nine rows).
#pragma once

#include "isa_target.h"

#if PHONGRT_AVX512_KERNELS
namespace phongrt::row_loads {

// One row: two or three values by a masked load (nothing read past the row), or four.
template <int kColumns>
PHONGRT_TARGET_AVX512 inline __m128 load_row(const float* row) {
  if constexpr (kColumns == 4) return _mm_loadu_ps(row);
  return _mm_maskz_loadu_ps((1u << kColumns) - 1u, row);
}

// columns[c], lane i = row_of(i)[c].
template <int kColumns, class RowOfLane>
PHONGRT_TARGET_AVX512 inline void load_rows(RowOfLane row_of, __m512 (&columns)[kColumns]) {
  static_assert(kColumns >= 2 && kColumns <= 4);
  __m512 slot[4];  // block b of slot[a]: lane 4b + a's row
  for (int a = 0; a < 4; ++a) {
    const __m512 low = _mm512_insertf32x4(_mm512_zextps128_ps512(load_row<kColumns>(row_of(a))),
                                          load_row<kColumns>(row_of(4 + a)), 1);
    slot[a] = _mm512_insertf32x4(_mm512_insertf32x4(low, load_row<kColumns>(row_of(8 + a)), 2),
                                 load_row<kColumns>(row_of(12 + a)), 3);
  }
  // Per block: (x0 x1 y0 y1), (z0 z1 w0 w1) from slots 0 and 1, the same of 2 and 3, then pairs of pairs.
  // (The masked forms: g++ 12 warns of an uninitialised value inside the unmasked ones, GCC bug 105593.)
  const __m512d xy01 = _mm512_castps_pd(_mm512_maskz_unpacklo_ps(0xffff, slot[0], slot[1]));
  const __m512d zw01 = _mm512_castps_pd(_mm512_maskz_unpackhi_ps(0xffff, slot[0], slot[1]));
  const __m512d xy23 = _mm512_castps_pd(_mm512_maskz_unpacklo_ps(0xffff, slot[2], slot[3]));
  const __m512d zw23 = _mm512_castps_pd(_mm512_maskz_unpackhi_ps(0xffff, slot[2], slot[3]));
  columns[0] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(0xff, xy01, xy23));
  columns[1] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(0xff, xy01, xy23));
  if constexpr (kColumns >= 3) columns[2] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(0xff, zw01, zw23));
  if constexpr (kColumns == 4) columns[3] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(0xff, zw01, zw23));
}

}  // namespace phongrt::row_loads
#endif
