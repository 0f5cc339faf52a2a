// render_kernels.inc — the render loop's tile kernel. render.cpp includes this file once per instruction set,
// inside namespace PHONGRT_KERNELS (baseline_kernels, and avx512_kernels under a target pragma): the same source,
// the same IEEE operations. In each tile, blocks of W pixels are traced as one packet per pixel sample; hits become
// SurfaceLanes, are shaded by shade_packet, and go into the tile's own film (the scratch's stage), which is
// streamed out to the frame's film (or, at one sample without AOVs, straight into the frame's film).

namespace phongrt {
namespace {
namespace PHONGRT_KERNELS {

// The block writers below (the film's and the tile sums' stores of a whole 4×4 block) are SSE2 intrinsics, compiled
// here once per instruction set: in the AVX-512 kernels the same operations come out VEX-encoded, three-operand,
// without the register copies of the baseline form. Compiled once, for the baseline, they had made every all-AOV
// frame 1–4% slower (docs/performance.md, thirty-second session). Packets of 16 lanes have AVX-512 forms of their
// own: the beauty alone (add_beauty_16), a block's values at one sample (write_block_values_16, write_data_values_16)
// and its sums at several (add_block_samples_16, write_data_samples_16).

// Four lanes' (x, y, z), one register per component, as the twelve floats of four Vec3 in a row (SSE2 shuffles).
void interleave_vec3x4(__m128 x, __m128 y, __m128 z, __m128 (&out)[3]) {
  const __m128 xy_low = _mm_unpacklo_ps(x, y), xy_high = _mm_unpackhi_ps(x, y);  // x0 y0 x1 y1, x2 y2 x3 y3
  const __m128 z0x1 = _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0));              // z0 z0 x1 x1
  const __m128 y1z1 = _mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1));              // y1 y1 z1 z1
  const __m128 z2x3 = _mm_shuffle_ps(z, xy_high, _MM_SHUFFLE(3, 2, 3, 2));        // z2 z3 x3 y3
  out[0] = _mm_shuffle_ps(xy_low, z0x1, _MM_SHUFFLE(2, 0, 1, 0));                 // x0 y0 z0 x1
  out[1] = _mm_shuffle_ps(y1z1, xy_high, _MM_SHUFFLE(1, 0, 2, 0));                // y1 z1 x2 y2
  out[2] = _mm_shuffle_ps(z2x3, z2x3, _MM_SHUFFLE(1, 3, 2, 0));                   // z2 x3 y3 z3
}

// on ? a : b, lane by lane, exactly (SSE2).
__m128 select_ps(__m128 on, __m128 a, __m128 b) { return _mm_or_ps(_mm_and_ps(on, a), _mm_andnot_ps(on, b)); }

#if PHONGRT_KERNELS_AVX512
// Pixel row R (lanes 4R..4R+3) of a packet's (r, g, b, a): the sixteen floats of four pixels, by two two-source
// permutes and a blend.
template <int R>
__m512 vec4_row(__m512 r, __m512 g, __m512 b, __m512 a) {
  const __m512i rg = _mm512_setr_epi32(4 * R, 16 + 4 * R, 0, 0, 4 * R + 1, 17 + 4 * R, 0, 0, 4 * R + 2, 18 + 4 * R,
                                       0, 0, 4 * R + 3, 19 + 4 * R, 0, 0);
  const __m512i ba = _mm512_setr_epi32(0, 0, 4 * R, 16 + 4 * R, 0, 0, 4 * R + 1, 17 + 4 * R, 0, 0, 4 * R + 2,
                                       18 + 4 * R, 0, 0, 4 * R + 3, 19 + 4 * R);
  return _mm512_mask_blend_ps(0xCCCC, _mm512_permutex2var_ps(r, rg, g), _mm512_permutex2var_ps(b, ba, a));
}

// add_block_sums<16, Fresh> where the film has no layer but the beauty (every render without AOVs), in AVX-512: the
// same operations (sum + (hit ? colour : background), coverage 1 or 0; at one sample the sum is 0) on all sixteen
// lanes at once, and a pixel row of four (R, G, B, coverage), one cache line, per store. Measured
// (docs/performance.md, thirty-second session): frames without AOVs 1-3% faster than the SSE2 form's sixteen
// 16-byte stores. Written this way into the frame's film, the other layers had made the all-AOV frames slower (a Vec3
// row as a 32- and a 16-byte store: the Duck and SheenCloth 4%; as a masked 48-byte store 10-18%); into the tile's
// own film, at one sample, they are (write_block_values_16, thirty-fourth session). Always inlined: with that second
// caller g++ made it a call, and the frames without AOVs 1% slower.
template <bool Fresh>
[[gnu::always_inline]] inline void add_beauty_16(float* beauty, size_t row, const ShadedBatch<16>& shaded,
                                                 const int32_t* covered, Color background) {
  const __mmask16 on = _mm512_test_epi32_mask(_mm512_loadu_si512(covered), _mm512_set1_epi32(-1));
  const __m512 zero = _mm512_setzero_ps();
  __m512 c[3];
  for (int k = 0; k < 3; ++k) c[k] = _mm512_mask_loadu_ps(_mm512_set1_ps(background[k]), on, shaded.color[k]);
  const __m512 coverage = _mm512_mask_blend_ps(on, zero, _mm512_set1_ps(1.0f));
  const auto add = [&](float* at, __m512 value) {
    _mm512_storeu_ps(at, _mm512_add_ps(Fresh ? zero : _mm512_loadu_ps(at), value));
  };
  add(beauty, vec4_row<0>(c[0], c[1], c[2], coverage));
  add(beauty + 4 * row, vec4_row<1>(c[0], c[1], c[2], coverage));
  add(beauty + 8 * row, vec4_row<2>(c[0], c[1], c[2], coverage));
  add(beauty + 12 * row, vec4_row<3>(c[0], c[1], c[2], coverage));
}

// Pixel row R (lanes 4R..4R+3) of a packet's (x, y, z): the twelve floats of four Vec3, by a two-source permute and
// a masked one.
template <int R>
__m512 vec3_row(__m512 x, __m512 y, __m512 z) {
  const __m512i xy = _mm512_setr_epi32(4 * R, 16 + 4 * R, 0, 4 * R + 1, 17 + 4 * R, 0, 4 * R + 2, 18 + 4 * R, 0,
                                       4 * R + 3, 19 + 4 * R, 0, 0, 0, 0, 0);
  const __m512i from_z = _mm512_setr_epi32(0, 0, 4 * R, 0, 0, 4 * R + 1, 0, 0, 4 * R + 2, 0, 0, 4 * R + 3, 0, 0, 0, 0);
  return _mm512_mask_permutexvar_ps(_mm512_permutex2var_ps(x, xy, y), 0x0924, from_z, z);
}

// The mask of a Vec3 row's twelve floats (vec3_row) from its four pixels' bits: bit j to bits 3j, 3j + 1, 3j + 2.
constexpr std::array<__mmask16, 16> kVec3RowMasks = [] {
  std::array<__mmask16, 16> masks{};
  for (int bits = 0; bits < 16; ++bits) {
    for (int j = 0; j < 4; ++j) masks[bits] |= (bits >> j & 1) ? 7 << 3 * j : 0;
  }
  return masks;
}();

// The mask of row R's pixels of a block's lanes `lanes` (lane 4R + j at pixel j of row R), as a Vec3 row's floats.
inline __mmask16 vec3_row_mask(__mmask16 lanes, int r) { return kVec3RowMasks[(lanes >> 4 * r) & 0xF]; }

// A 4×4 block's Vec3 layer, lane 4R + j at pixel j of row R: `at` is the block's corner, `row` floats apart. Only
// the pixels of `lanes` are written.
inline void store_vec3_rows(float* at, size_t row, __m512 x, __m512 y, __m512 z, __mmask16 lanes = 0xFFFF) {
  _mm512_mask_storeu_ps(at, vec3_row_mask(lanes, 0), vec3_row<0>(x, y, z));
  _mm512_mask_storeu_ps(at + row, vec3_row_mask(lanes, 1), vec3_row<1>(x, y, z));
  _mm512_mask_storeu_ps(at + 2 * row, vec3_row_mask(lanes, 2), vec3_row<2>(x, y, z));
  _mm512_mask_storeu_ps(at + 3 * row, vec3_row_mask(lanes, 3), vec3_row<3>(x, y, z));
}

// Adds a packet's (x, y, z) to a block's Vec3 sums where `lanes` are set: sum + value, the rest left as they are.
inline void add_vec3_rows(float* at, size_t row, __m512 x, __m512 y, __m512 z, __mmask16 lanes) {
  const auto add = [&](float* sum, __mmask16 mask, __m512 value) {
    _mm512_mask_storeu_ps(sum, mask, _mm512_add_ps(_mm512_maskz_loadu_ps(mask, sum), value));
  };
  add(at, vec3_row_mask(lanes, 0), vec3_row<0>(x, y, z));
  add(at + row, vec3_row_mask(lanes, 1), vec3_row<1>(x, y, z));
  add(at + 2 * row, vec3_row_mask(lanes, 2), vec3_row<2>(x, y, z));
  add(at + 3 * row, vec3_row_mask(lanes, 3), vec3_row<3>(x, y, z));
}

// The same for a layer of one 4-byte value a pixel.
inline void store_scalar_rows(float* at, size_t row, __m512 v, __mmask16 lanes = 0xFFFF) {
  // Row R's lanes by a masked store 4R floats before its pixels (rows are at least 4 pixels apart, so that address
  // is inside the layer; g++ 12 warns inside its own lane-extracting intrinsics).
  _mm512_mask_storeu_ps(at, lanes & 0x000F, v);
  _mm512_mask_storeu_ps(at + row - 4, lanes & 0x00F0, v);
  _mm512_mask_storeu_ps(at + 2 * row - 8, lanes & 0x0F00, v);
  _mm512_mask_storeu_ps(at + 3 * row - 12, lanes & 0xF000, v);
}

// A block's values of a layer of one 4-byte value a pixel, lane 4R + j from pixel j of row R (the loads that
// store_scalar_rows' stores mirror).
inline __m512 load_scalar_rows(const float* at, size_t row) {
  __m512 v = _mm512_maskz_loadu_ps(0x000F, at);
  v = _mm512_mask_loadu_ps(v, 0x00F0, at + row - 4);
  v = _mm512_mask_loadu_ps(v, 0x0F00, at + 2 * row - 8);
  return _mm512_mask_loadu_ps(v, 0xF000, at + 3 * row - 12);
}

// add_block_sums<16, true> of a block with some lane covered, in AVX-512: the same operations, sixteen lanes at once
// (0 + value where a lane hit, 0 where not; the nearer occluder against none), and a pixel row per store. Into the
// tile's own film (L1) this is 2-7% faster for all-AOV frames than the SSE2 form's shuffles, selects and 16-byte
// stores (docs/performance.md, thirty-fourth session).
void write_block_values_16(const BlockLayers& to, size_t corner, const ShadedBatch<16>& shaded, const int32_t* covered,
                           Color background, size_t lights) {
  add_beauty_16<true>(to.beauty + 4 * corner, to.row, shaded, covered, background);
  const __mmask16 on = _mm512_test_epi32_mask(_mm512_loadu_si512(covered), _mm512_set1_epi32(-1));
  const __m512 zero = _mm512_setzero_ps();
  const auto vec3 = [&](float* layer, const float (&v)[3][16], size_t offset) {
    if (!layer) return;
    store_vec3_rows(layer + 3 * (offset + corner), 3 * to.row, _mm512_maskz_add_ps(on, zero, _mm512_loadu_ps(v[0])),
                    _mm512_maskz_add_ps(on, zero, _mm512_loadu_ps(v[1])),
                    _mm512_maskz_add_ps(on, zero, _mm512_loadu_ps(v[2])));
  };
  vec3(to.ambient, shaded.ambient, 0);
  vec3(to.emission, shaded.emission, 0);
  vec3(to.albedo, shaded.albedo, 0);
  for (size_t l = 0; shaded.lights && l < lights; ++l) {
    const LightLanes<16>& light = shaded.lights[l];
    const size_t at = l * to.light + corner;
    vec3(to.light_diffuse, light.diffuse, l * to.light);
    vec3(to.light_specular, light.specular, l * to.light);
    if (to.light_visibility) {
      const __m512 visibility = _mm512_maskz_add_ps(on, zero, _mm512_loadu_ps(light.visibility));
      store_scalar_rows(to.light_visibility + at, to.row, visibility);
    }
    if (to.light_occluder) {  // hit, blocked, and nearer than none (+∞)
      const __m512i none = _mm512_set1_epi32(static_cast<int>(kNoId));
      const __m512i id = _mm512_loadu_si512(light.occluder);
      const __mmask16 blocked = _mm512_cmpneq_epi32_mask(id, none);
      const __mmask16 nearer = on & blocked &
          _mm512_cmp_ps_mask(_mm512_loadu_ps(light.occluder_distance), _mm512_set1_ps(kInfinity), _CMP_LT_OS);
      store_scalar_rows(reinterpret_cast<float*>(to.light_occluder + at), to.row,
                        _mm512_castsi512_ps(_mm512_mask_mov_epi32(none, nearer, id)));
    }
  }
}

// add_block_sums<16, false> of a block with some lane covered (several samples per pixel), in AVX-512: the same
// operations (sum + value where a lane hit; the nearer occluder than the pixel's so far), sixteen lanes at once and a
// pixel row per load and store, where the SSE2 form takes four rows of shuffles, selects and 16-byte stores. With
// write_data_samples_16, all-AOV frames at four samples 2-10% faster (docs/performance.md, thirty-fifth session).
void add_block_samples_16(const BlockLayers& to, size_t corner, const ShadedBatch<16>& shaded, const int32_t* covered,
                          Color background, size_t lights) {
  add_beauty_16<false>(to.beauty + 4 * corner, to.row, shaded, covered, background);
  const __mmask16 on = _mm512_test_epi32_mask(_mm512_loadu_si512(covered), _mm512_set1_epi32(-1));
  const auto vec3 = [&](float* layer, const float (&v)[3][16], size_t offset) {
    if (!layer) return;
    add_vec3_rows(layer + 3 * (offset + corner), 3 * to.row, _mm512_loadu_ps(v[0]), _mm512_loadu_ps(v[1]),
                  _mm512_loadu_ps(v[2]), on);
  };
  vec3(to.ambient, shaded.ambient, 0);
  vec3(to.emission, shaded.emission, 0);
  vec3(to.albedo, shaded.albedo, 0);
  for (size_t l = 0; shaded.lights && l < lights; ++l) {
    const LightLanes<16>& light = shaded.lights[l];
    const size_t at = l * to.light + corner;
    vec3(to.light_diffuse, light.diffuse, l * to.light);
    vec3(to.light_specular, light.specular, l * to.light);
    if (to.light_visibility) {
      float* sum = to.light_visibility + at;
      store_scalar_rows(sum, to.row, _mm512_add_ps(load_scalar_rows(sum, to.row), _mm512_loadu_ps(light.visibility)),
                        on);
    }
    if (to.light_occluder) {  // hit, blocked, and nearer than the pixel's nearest so far
      const __m512 distance = _mm512_loadu_ps(light.occluder_distance);
      const __m512i id = _mm512_loadu_si512(light.occluder);
      const __mmask16 blocked = _mm512_cmpneq_epi32_mask(id, _mm512_set1_epi32(static_cast<int>(kNoId)));
      const __mmask16 nearer =
          on & blocked & _mm512_cmp_ps_mask(distance, load_scalar_rows(to.occluder_distance + at, to.row), _CMP_LT_OS);
      store_scalar_rows(to.occluder_distance + at, to.row, distance, nearer);
      store_scalar_rows(reinterpret_cast<float*>(to.light_occluder + at), to.row, _mm512_castsi512_ps(id), nearer);
    }
  }
}
#endif

// add_block_sums of a block that hit nothing, without reading a shaded batch: what its selects give every lane. The
// beauty adds the background at coverage 0; the other layers keep their sums, which at one sample (`Fresh`) are
// the zeros (and no occluder) that the film's pixels are written with.
template <int W, bool Fresh>
void add_sky_block_sums(const BlockLayers& to, size_t corner, Color background, size_t lights) {
  constexpr int BW = 4;
  const __m128 zero = _mm_setzero_ps(), sky = _mm_setr_ps(background.r, background.g, background.b, 0.0f);
  const __m128i none = _mm_set1_epi32(static_cast<int>(kNoId));
  for (int r = 0; r < W / BW; ++r) {
    const size_t p = corner + static_cast<size_t>(r) * to.row;
    float* beauty = to.beauty + 4 * p;
    for (int j = 0; j < BW; ++j) {
      _mm_storeu_ps(beauty + 4 * j, _mm_add_ps(Fresh ? zero : _mm_loadu_ps(beauty + 4 * j), sky));
    }
    if constexpr (Fresh) {
      const auto clear = [&](float* layer, size_t offset) {
        if (!layer) return;
        float* row = layer + 3 * (offset + p);
        for (int i = 0; i < 3; ++i) _mm_storeu_ps(row + 4 * i, zero);
      };
      clear(to.ambient, 0);
      clear(to.emission, 0);
      clear(to.albedo, 0);
      for (size_t l = 0; l < lights; ++l) {
        clear(to.light_diffuse, l * to.light);
        clear(to.light_specular, l * to.light);
        if (to.light_visibility) _mm_storeu_ps(to.light_visibility + l * to.light + p, zero);
        if (to.light_occluder) {
          _mm_storeu_si128(reinterpret_cast<__m128i*>(to.light_occluder + l * to.light + p), none);
        }
      }
    }
  }
}

// The samples of a packet whose lanes are a whole block of pixels (lane 4r + j is pixel `corner` + r rows + j of
// `to`): the beauty, and the ambient, emission, albedo and per-light layers where `to` has them, a row of four
// pixels per operation (SSE2). The same operations as lane by lane: sum + (hit ? colour : background) for the
// beauty, sum + value where a lane hit for the others, and the nearer occluder. `Fresh`: `to` is the film at one
// sample per pixel, and each pixel's sum starts from what the tile's cleared sums hold (0, no occluder): 0 + value
// is the sum, and its average (× 1) is exactly that.
template <int W, bool Fresh>
void add_block_sums(const BlockLayers& to, size_t corner, const ShadedBatch<W>& shaded, const int32_t* covered,
                    Color background, size_t lights) {
#if PHONGRT_KERNELS_AVX512
  if constexpr (W == 16) {
    const bool beauty_only = !to.ambient && !to.emission && !to.albedo && lights == 0;
    if (beauty_only) return add_beauty_16<Fresh>(to.beauty + 4 * corner, to.row, shaded, covered, background);
  }
#endif
  constexpr int BW = 4;
  const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
  const auto sum_of = [&](const float* at) { return Fresh ? zero : _mm_loadu_ps(at); };
  int32_t any = 0;
  for (int lane = 0; lane < W; ++lane) any |= covered[lane];
  if (!any) return add_sky_block_sums<W, Fresh>(to, corner, background, lights);
#if PHONGRT_KERNELS_AVX512
  if constexpr (W == 16 && Fresh) return write_block_values_16(to, corner, shaded, covered, background, lights);
  if constexpr (W == 16 && !Fresh) return add_block_samples_16(to, corner, shaded, covered, background, lights);
#endif
  for (int r = 0; r < W / BW; ++r) {
    const size_t p = corner + static_cast<size_t>(r) * to.row;
    const int lane = BW * r;
    const __m128 on = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(covered + lane)));
    __m128 c[4];
    for (int k = 0; k < 3; ++k) c[k] = select_ps(on, _mm_loadu_ps(shaded.color[k] + lane), _mm_set1_ps(background[k]));
    c[3] = select_ps(on, one, zero);
    _MM_TRANSPOSE4_PS(c[0], c[1], c[2], c[3]);  // now c[j] is pixel j's (R, G, B, coverage)
    float* beauty = to.beauty + 4 * p;
    for (int j = 0; j < BW; ++j) _mm_storeu_ps(beauty + 4 * j, _mm_add_ps(sum_of(beauty + 4 * j), c[j]));
    __m128 mask[3];
    interleave_vec3x4(on, on, on, mask);
    const auto add = [&](float* layer, const float (&v)[3][W], size_t offset) {
      if (!layer) return;
      __m128 value[3];
      interleave_vec3x4(_mm_loadu_ps(v[0] + lane), _mm_loadu_ps(v[1] + lane), _mm_loadu_ps(v[2] + lane), value);
      float* sum = layer + 3 * (offset + p);
      for (int i = 0; i < 3; ++i) {
        const __m128 before = sum_of(sum + 4 * i);
        _mm_storeu_ps(sum + 4 * i, select_ps(mask[i], _mm_add_ps(before, value[i]), before));
      }
    };
    add(to.ambient, shaded.ambient, 0);
    add(to.emission, shaded.emission, 0);
    add(to.albedo, shaded.albedo, 0);
    for (size_t l = 0; shaded.lights && l < lights; ++l) {
      const LightLanes<W>& light = shaded.lights[l];
      const size_t at = l * to.light + p;
      add(to.light_diffuse, light.diffuse, l * to.light);
      add(to.light_specular, light.specular, l * to.light);
      if (to.light_visibility) {
        float* sum = to.light_visibility + at;
        const __m128 before = sum_of(sum);
        _mm_storeu_ps(sum, select_ps(on, _mm_add_ps(before, _mm_loadu_ps(light.visibility + lane)), before));
      }
      if (to.light_occluder) {  // hit, blocked, and nearer than the pixel's nearest so far
        auto* occluder = reinterpret_cast<__m128i*>(to.light_occluder + at);
        const __m128 distance = _mm_loadu_ps(light.occluder_distance + lane);
        const __m128 before = Fresh ? _mm_set1_ps(kInfinity) : _mm_loadu_ps(to.occluder_distance + at);
        const __m128i id = _mm_loadu_si128(reinterpret_cast<const __m128i*>(light.occluder + lane));
        const __m128i none = _mm_set1_epi32(static_cast<int>(kNoId));
        const __m128 blocked = _mm_castsi128_ps(_mm_andnot_si128(_mm_cmpeq_epi32(id, none), _mm_set1_epi32(-1)));
        const __m128 nearer = _mm_and_ps(_mm_and_ps(on, blocked), _mm_cmplt_ps(distance, before));
        if constexpr (!Fresh) _mm_storeu_ps(to.occluder_distance + at, select_ps(nearer, distance, before));
        const __m128 before_id = Fresh ? _mm_castsi128_ps(none) : _mm_castsi128_ps(_mm_loadu_si128(occluder));
        _mm_storeu_si128(occluder, _mm_castps_si128(select_ps(nearer, _mm_castsi128_ps(id), before_id)));
      }
    }
  }
}

#if PHONGRT_KERNELS_AVX512
// write_data_block<16> in AVX-512: the same values (lanes that hit nothing: zero normal and position, infinite depth,
// no ids), sixteen lanes at once and a pixel row per store, for the pixels of `lanes` (at one sample, every one).
// Always inlined, as add_beauty_16 is: with its second caller (write_data_samples_16) g++ made it a call in the
// one-sample path too.
[[gnu::always_inline]] inline void write_data_values_16(Film& film, size_t corner, const SurfaceLanes& s,
                                                        const int32_t* covered, const float* depth,
                                                        __mmask16 lanes = 0xFFFF) {
  const AovSet aovs = film.aovs;
  const size_t row = film.width;
  const __mmask16 on = _mm512_test_epi32_mask(_mm512_loadu_si512(covered), _mm512_set1_epi32(-1));
  const auto vec3 = [&](FilmLayer<Vec3>& layer, const float (&v)[3][kMaxLanes]) {
    store_vec3_rows(&layer[corner].x, 3 * row, _mm512_maskz_mov_ps(on, _mm512_loadu_ps(v[0])),
                    _mm512_maskz_mov_ps(on, _mm512_loadu_ps(v[1])), _mm512_maskz_mov_ps(on, _mm512_loadu_ps(v[2])),
                    lanes);
  };
  const auto id = [&](FilmLayer<uint32_t>& layer, const uint32_t* v) {
    const __m512i ids = _mm512_mask_mov_epi32(_mm512_set1_epi32(static_cast<int>(kNoId)), on, _mm512_loadu_si512(v));
    store_scalar_rows(reinterpret_cast<float*>(&layer[corner]), row, _mm512_castsi512_ps(ids), lanes);
  };
  if (aovs.has(Aov::normal)) vec3(film.normal, s.shading_normal);
  if (aovs.has(Aov::position)) vec3(film.position, s.position);
  if (aovs.has(Aov::depth)) {
    const __m512 far = _mm512_set1_ps(std::numeric_limits<float>::infinity());
    store_scalar_rows(&film.depth[corner], row, _mm512_mask_mov_ps(far, on, _mm512_loadu_ps(depth)), lanes);
  }
  if (aovs.has(Aov::object_id)) id(film.object_id, s.object);
  if (aovs.has(Aov::primitive_id)) id(film.primitive_id, s.primitive);
  if (aovs.has(Aov::material_id)) id(film.material_id, s.material);
}

// write_data_block<16> with several samples per pixel, in AVX-512: a lane's sample gives its pixel's data where it is
// the nearest to the pixel's centre so far (glm::length(offset − 0.5): the same operations), sixteen lanes at once,
// where the SSE2 form waits on a square root and a branch for each row of four.
void write_data_samples_16(Film& film, size_t corner, const SurfaceLanes& s, const int32_t* covered,
                           const float* depth, const Vec2* offset, float* centre, size_t tile_w) {
  const __m512 low = _mm512_loadu_ps(&offset[0].x), high = _mm512_loadu_ps(&offset[8].x);  // (x, y) of lanes 0-7, 8-15
  const __m512i xs = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i ys = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  const __m512 half = _mm512_set1_ps(0.5f);
  const __m512 dx = _mm512_sub_ps(_mm512_permutex2var_ps(low, xs, high), half);
  const __m512 dy = _mm512_sub_ps(_mm512_permutex2var_ps(low, ys, high), half);
  const __m512 d = _mm512_maskz_sqrt_ps(0xFFFF, _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)));
  const __mmask16 take = _mm512_cmp_ps_mask(d, load_scalar_rows(centre, tile_w), _CMP_LT_OS);
  if (take == 0) return;
  store_scalar_rows(centre, tile_w, d, take);
  write_data_values_16(film, corner, s, covered, depth, take);
}
#endif

// The data AOVs of a packet whose lanes are a whole block of pixels (lane 4r + j is the film pixel `corner` + r rows
// + j), a row of four pixels per store: lanes that hit nothing get what the lane-by-lane path gives them (zero
// normal and position, infinite depth, no ids). With several samples per pixel (`offset` not null) a lane writes
// only where its sample is the nearest to its pixel's centre so far, tracked in the tile's `centre` distances
// (lane 4r + j at centre[r · tile_w + j]); at one sample each lane is its pixel's only sample.
template <int W>
void write_data_block(Film& film, size_t corner, const SurfaceLanes& s, const int32_t* covered, const float* depth,
                      const Vec2* offset, float* centre, size_t tile_w) {
#if PHONGRT_KERNELS_AVX512
  if constexpr (W == 16) {
    if (!offset) return write_data_values_16(film, corner, s, covered, depth);
    return write_data_samples_16(film, corner, s, covered, depth, offset, centre, tile_w);
  }
#endif
  constexpr int BW = 4;
  const AovSet aovs = film.aovs;
  const __m128 zero = _mm_setzero_ps(), far = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 half = _mm_set1_ps(0.5f), all = _mm_castsi128_ps(_mm_set1_epi32(-1));
  const __m128i none = _mm_set1_epi32(static_cast<int>(kNoId));
  for (int r = 0; r < W / BW; ++r) {
    const size_t p = corner + static_cast<size_t>(r) * film.width;
    const int lane = BW * r;
    __m128 take = all;
    if (offset) {  // glm::length(offset - 0.5): the same operations
      const float* o = &offset[lane].x;
      const __m128 low = _mm_loadu_ps(o), high = _mm_loadu_ps(o + 4);
      const __m128 dx = _mm_sub_ps(_mm_shuffle_ps(low, high, _MM_SHUFFLE(2, 0, 2, 0)), half);
      const __m128 dy = _mm_sub_ps(_mm_shuffle_ps(low, high, _MM_SHUFFLE(3, 1, 3, 1)), half);
      const __m128 d = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)));
      float* nearest = centre + static_cast<size_t>(r) * tile_w;
      const __m128 before = _mm_loadu_ps(nearest);
      take = _mm_cmplt_ps(d, before);
      _mm_storeu_ps(nearest, select_ps(take, d, before));
      if (_mm_movemask_ps(take) == 0) continue;
    }
    const __m128 on = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(covered + lane)));
    const auto pick = [&](const float* v, __m128 otherwise) { return select_ps(on, _mm_loadu_ps(v + lane), otherwise); };
    const auto vec3 = [&](FilmLayer<Vec3>& layer, const float (&v)[3][kMaxLanes]) {
      __m128 value[3], mask[3];
      interleave_vec3x4(pick(v[0], zero), pick(v[1], zero), pick(v[2], zero), value);
      interleave_vec3x4(take, take, take, mask);
      float* out = &layer[p].x;
      for (int i = 0; i < 3; ++i) {
        _mm_storeu_ps(out + 4 * i, offset ? select_ps(mask[i], value[i], _mm_loadu_ps(out + 4 * i)) : value[i]);
      }
    };
    const auto scalar = [&](float* out, __m128 value) {
      _mm_storeu_ps(out, offset ? select_ps(take, value, _mm_loadu_ps(out)) : value);
    };
    const auto id = [&](FilmLayer<uint32_t>& layer, const uint32_t* v) {
      const __m128 ids = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + lane)));
      scalar(reinterpret_cast<float*>(&layer[p]), select_ps(on, ids, _mm_castsi128_ps(none)));
    };
    if (aovs.has(Aov::normal)) vec3(film.normal, s.shading_normal);
    if (aovs.has(Aov::position)) vec3(film.position, s.position);
    if (aovs.has(Aov::depth)) scalar(&film.depth[p], pick(depth, far));
    if (aovs.has(Aov::object_id)) id(film.object_id, s.object);
    if (aovs.has(Aov::primitive_id)) id(film.primitive_id, s.primitive);
    if (aovs.has(Aov::material_id)) id(film.material_id, s.material);
  }
}

// Copies `bytes` from `from` to `to`, the whole cache lines of `to` by non-temporal stores: they go to memory without
// the line being read first and without passing through the caches. The partial lines at either end, whose other
// bytes the tile beside writes, by ordinary stores. Before anyone reads `to`, the writer fences (_mm_sfence).
[[gnu::always_inline]] inline void stream_bytes(void* to, const void* from, size_t bytes) {
  // Film layers are arrays of 4-byte values, so both ends lie on 4 bytes; the ends go 4 bytes at a time.
  constexpr uintptr_t kLine = 64;
  const auto out = reinterpret_cast<uintptr_t>(to), end = out + bytes;
  const uintptr_t first = std::min(end, (out + kLine - 1) & ~(kLine - 1));
  const uintptr_t last = std::max(first, end & ~(kLine - 1));
  const auto* in = static_cast<const uint32_t*>(from);
  for (auto* o = reinterpret_cast<uint32_t*>(out); o != reinterpret_cast<uint32_t*>(first); ++o) *o = *in++;
  for (uintptr_t line = first; line < last; line += kLine, in += kLine / 4) {
#if PHONGRT_KERNELS_AVX512
    _mm512_stream_ps(reinterpret_cast<float*>(line), _mm512_loadu_ps(in));
#else
    for (int i = 0; i < 4; ++i) {
      _mm_stream_ps(reinterpret_cast<float*>(line) + 4 * i, _mm_loadu_ps(reinterpret_cast<const float*>(in) + 4 * i));
    }
#endif
  }
  for (auto* o = reinterpret_cast<uint32_t*>(last); o != reinterpret_cast<uint32_t*>(end); ++o) *o = *in++;
}

// Pixels [0, width) of rows [stage_y, stage_y + rows) of the scratch's stage, every layer, into the film's rows
// from y, pixels from x0, by stream_bytes.
void stream_stage_rows(const Scratch& scratch, const Film& film, int stage_y, int x0, int y, int width, int rows) {
  for (const StagedPlane& plane : scratch.planes) {
    for (int r = 0; r < rows; ++r) {
      stream_bytes(plane.film + film.index(x0, y + r) * plane.value_bytes,
                   plane.stage + scratch.stage.index(0, stage_y + r) * plane.value_bytes, width * plane.value_bytes);
    }
  }
}

// One packet's camera samples and what they hit: what tracing hands to shading.
template <int W>
struct TracedPacket {
  int s = 0;  // the pixel sample
  LaneMask<W> active;  // lanes inside the tile
  uint32_t pixel_x[W], pixel_y[W];
  Vec2 offset[W];  // of the sample in its pixel
  uint32_t instance[W], primitive[W];  // instance kNoId: a miss
  Vec2 bary[W];
  float depth[W];
  Vec3 ray_direction[W];
};

// The pixel-sample patterns of the block at (bx, by): a block's packets, one per pixel sample, are traced one after
// another and share their pixels' keys. The points of up to kAhead samples are drawn at once: each point is a chain
// of dependent integer operations, and several chains side by side keep the core busy where one would leave it
// waiting.
struct BlockPatterns {
  static constexpr int kAhead = 8;
  int bx = -1, by = -1;
  SobolKeyLanes keys;
  int first = 0, count = 0;  // the samples whose points are drawn: [first, first + count)
  float u[kAhead][kMaxLanes], v[kAhead][kMaxLanes];
};

// Prefetches the index rows of a traced packet's hits, for its hit records. Lanes mostly hit one instance, whose
// mesh is looked up once per run of lanes on it (a chain of three loads a lane had cost the hall's frames more than
// the prefetches saved), and a lane on the triangle of the lane before it is skipped (the hall's packets mostly lie
// on one triangle).
template <int W>
void prefetch_index_rows(const Scene& scene, const uint32_t* instances, const uint32_t* primitives) {
  uint32_t looked_up = kNoId;
  const uint32_t* indices = nullptr;
  for (int lane = 0; lane < W; ++lane) {
    const uint32_t instance = instances[lane];
    if (instance == kNoId) continue;
    if (lane > 0 && instance == instances[lane - 1] && primitives[lane] == primitives[lane - 1]) continue;
    if (instance != looked_up) looked_up = instance, indices = mesh_of(scene, instance).indices.data();
    prefetch(indices + 3 * static_cast<size_t>(primitives[lane]));
  }
}

// The camera samples s of the block at (bx, by) (lanes outside [.., x1) × [.., y1) inactive), traced (or their hits
// given) into `t`, their index rows prefetched. The camera rays are generate_ray's operations, lane-parallel. Not
// inlined: render_tile calls it from one place, and inlined there it made the Duck's frames 3–6% slower.
template <int W>
[[gnu::noinline]] void trace_packet(const Job& job, int bx, int by, int s, int x1, int y1,
                                    RayPacket<W>& __restrict packet, TracedPacket<W>& __restrict t,
                                    uint64_t& primary_rays, BlockPatterns& patterns) {
  constexpr int BW = 4;
  const RenderOptions& options = job.options;
  const CameraRays& cam = job.camera;
  const int spp = options.spp;
  t.s = s;
  for (int lane = 0; lane < W; ++lane) {
    const int px = bx + lane % BW, py = by + lane / BW;
    t.pixel_x[lane] = static_cast<uint32_t>(px);
    t.pixel_y[lane] = static_cast<uint32_t>(py);
    t.active.lanes[lane] = px < x1 && py < y1 ? -1 : 0;
    t.offset[lane] = Vec2(0.5f);  // pixel_sample_offset at one sample per pixel
  }
  if (spp > 1) {  // pixel_sample_offset of the active lanes, their Sobol points from the block's pattern cache
    if (patterns.bx != bx || patterns.by != by) {  // the block's first sample: its pixels' pattern keys
      uint32_t seed[W];
#pragma omp simd
      for (int lane = 0; lane < W; ++lane) {
        seed[lane] = pattern_seed(t.pixel_x[lane], t.pixel_y[lane], SampleDimension::pixel, 0, options.seed);
      }
      sobol_owen_keys_lanes(W, seed, patterns.keys);
      patterns.bx = bx, patterns.by = by;
      patterns.count = 0;
    }
    if (s < patterns.first || s >= patterns.first + patterns.count) {
      patterns.first = s;
      patterns.count = std::min(BlockPatterns::kAhead, spp - s);
      for (int j = 0; j < patterns.count; ++j) {
        uint32_t index[W];
        for (int lane = 0; lane < W; ++lane) index[lane] = static_cast<uint32_t>(s + j);
        sobol_owen_2d_lanes(W, index, patterns.keys, patterns.u[j], patterns.v[j]);
      }
    }
    const float* u = patterns.u[s - patterns.first];
    const float* v = patterns.v[s - patterns.first];
    for (int lane = 0; lane < W; ++lane) {
      if (t.active.lanes[lane]) t.offset[lane] = filtered_offset(options, Vec2(u[lane], v[lane]));
    }
  }
  if (job.hits) {  // what each sample sees is given. Misses and inactive lanes: instance kNoId.
    for (int lane = 0; lane < W; ++lane) {
      const PrimaryHit h = t.active.lanes[lane] ? job.hits->at(t.pixel_x[lane], t.pixel_y[lane], s) : PrimaryHit{};
      t.instance[lane] = h.instance, t.primitive[lane] = h.primitive, t.bary[lane] = Vec2(h.u, h.v), t.depth[lane] = h.t;
    }
  }
  // (Given hits still need the rays' directions: the side of the surface seen.)
  float film_x[W], film_y[W];
#pragma omp simd
  for (int lane = 0; lane < W; ++lane) {
    film_x[lane] = static_cast<float>(bx + lane % BW) + t.offset[lane].x;
    film_y[lane] = static_cast<float>(by + lane / BW) + t.offset[lane].y;
  }
  float* const origin[3] = {packet.org_x, packet.org_y, packet.org_z};
  float* const direction[3] = {packet.dir_x, packet.dir_y, packet.dir_z};
  generate_rays(cam, W, film_x, film_y, origin, direction);
  for (int lane = 0; lane < W; ++lane) t.ray_direction[lane] = packet.direction(lane);
  if (job.hits) return;
  const float znear = cam.znear, zfar = cam.zfar;
  for (int lane = 0; lane < W; ++lane) {
    packet.tnear[lane] = znear;
    packet.tfar[lane] = zfar;
    packet.time[lane] = 0.0f;
    packet.mask[lane] = 0xffffffffu;
    packet.id[lane] = static_cast<uint32_t>(lane);
    packet.flags[lane] = 0;
    packet.geom_id[lane] = kNoId;
    packet.inst_id[lane] = kNoId;
  }
  job.accel->intersect(packet, t.active, true);
  job.accel->instances_of(packet, t.active, t.instance);
  uint64_t traced = 0;
  for (int lane = 0; lane < W; ++lane) {
    t.primitive[lane] = packet.prim_id[lane];
    t.bary[lane] = Vec2(packet.u[lane], packet.v[lane]);
    t.depth[lane] = packet.tfar[lane];
    traced += t.active.lanes[lane] ? 1u : 0u;
  }
  primary_rays += traced;
  if (job.prefetch_hits) prefetch_index_rows<W>(job.scene, t.instance, t.primitive);
}

// render_tile, in one of its two forms: `Direct`, a tile of whole blocks at one sample that writes values, not sums
// (see below), or every other tile. Two functions, so that each is compiled without the other's code: a change to
// one had moved the other's speed by 1-4% (docs/performance.md, thirty-fifth session).
template <int W, bool Direct>
bool render_tile_as(const Job& job, int x0, int y0, int x1, int y1, Scratch& scratch) {
  const RenderOptions& options = job.options;
  const Scene& scene = job.scene;
  Film& film = *job.film;
  const AovSet aovs = film.aovs;
  const bool per_light = aovs.any_per_light();
  // Data AOVs come from one sample per pixel; without them, no sample needs its distance to the centre.
  const bool data_aovs = aovs.has(Aov::normal) || aovs.has(Aov::position) || aovs.has(Aov::depth) ||
                         aovs.has(Aov::object_id) || aovs.has(Aov::primitive_id) || aovs.has(Aov::material_id);
  const size_t lights = scene.lights.size();
  // Layers besides the beauty that the samples add to or set.
  const bool layers = data_aovs || per_light || aovs.has(Aov::ambient) || aovs.has(Aov::emission) || aovs.has(Aov::albedo);
  const int tile_w = x1 - x0;
  Film& stage = scratch.stage;  // the tile's own film: pixel (x, y) of the tile at stage.index(x - x0, y - y0)
  const size_t tile_span = stage.index(0, y1 - y0);  // the stage's values that hold the tile's rows
  const size_t tile_stride = stage.pixel_count();    // from one light's plane of the stage to the next
  const int spp = options.spp;
  constexpr int BW = 4, BH = W / 4;  // a packet covers a 4×4 (or 4×2) block of pixels
  // At one sample per pixel a tile of whole blocks writes its samples' values, not sums: it has no sums to clear,
  // add to and average. Without AOVs, straight into the film (the beauty's rows of a block are whole cache lines);
  // with them, into the stage, whose block row is streamed out to the film once it is done. Every other tile adds
  // its samples to the sums in the stage, and streams the averages out at its end. Streamed: the film's whole cache
  // lines by non-temporal stores, so they are neither read first nor pass through the caches. Measured
  // (docs/performance.md, thirty-third session) against each block's stores going straight to the film behind a
  // prefetch of its lines: all-AOV frames at one sample 4-10% faster at 1920×1080 on two threads, 2-5% at 960×540
  // on one; at four samples 1-4% faster.
  constexpr bool direct = Direct;  // spp == 1, whole blocks, no hits recorded (render_tile)
  const bool staged = !direct || layers;
  const BlockLayers sums = staged ? stage_layers(scratch) : film_layers(film);

  // Clear the tile's sums.
  if constexpr (!direct) {
    fill_prefix(stage.beauty, tile_span, Vec4(0.0f));
    fill_prefix(stage.ambient, tile_span, Color(0.0f));
    fill_prefix(stage.emission, tile_span, Color(0.0f));
    fill_prefix(stage.albedo, tile_span, Color(0.0f));
    fill_prefix(stage.light_diffuse, tile_stride * lights, Color(0.0f));
    fill_prefix(stage.light_specular, tile_stride * lights, Color(0.0f));
    fill_prefix(stage.light_visibility, tile_stride * lights, 0.0f);
    fill_prefix(stage.light_occluder, tile_stride * lights, kNoId);
    fill_prefix(scratch.occluder_distance, tile_stride * lights, kInfinity);
    fill_prefix(scratch.centre_distance, tile_span, kInfinity);
  }

  RayPacket<W> packet;
  ShadingBatch<W> batch{};  // zeros in lanes a packet leaves unset (shadow_starts reads every lane)
  ShadedBatch<W> shaded{};  // (lanes that hit nothing are read by the block sums, then discarded)
  shaded.lights = per_light ? scratch.template light_lanes<W>().data() : nullptr;

  // The tile's packets, one per block and pixel sample, in order k = (block row, block, sample), go in groups of
  // kGroup: a group's packets are traced one after another (Embree's calls back to back), then shaded one by one.
  // A packet's index rows are prefetched when it is traced (where the meshes outgrow the caches: job.prefetch_hits):
  // their cache misses are in flight while the core shades the packets before it. (Prefetching the vertices too, a
  // packet ahead, made the 1M-triangle terrain's frames 1% faster and the hall's 3% slower; until the thirtieth
  // session the compiler had dropped that prefetch, see prefetch.h.)
  const int blocks_x = (tile_w + BW - 1) / BW, blocks_y = (y1 - y0 + BH - 1) / BH;
  const int packets = blocks_x * blocks_y * spp;
  constexpr int kGroup = 16;  // at one sample, a block row of a 64-pixel tile in packets of 16 lanes
  TracedPacket<W> group[kGroup];
  BlockPatterns patterns;  // of the block traced last

  const auto trace = [&](int k, TracedPacket<W>& t) {
    const int s = k % spp, block = k / spp;
    trace_packet(job, x0 + (block % blocks_x) * BW, y0 + (block / blocks_x) * BH, s, x1, y1, packet, t,
                 scratch.primary_rays, patterns);
  };

  for (int k = 0; k < packets; ++k) {
    const int g = k % kGroup;  // packet k in its group
    if (g == 0) {
      if (options.cancel && options.cancel->load(std::memory_order_relaxed)) {
        if (staged) _mm_sfence();  // (no streamed line is left pending in the core)
        return false;
      }
      for (int j = k; j < std::min(k + kGroup, packets); ++j) trace(j, group[j - k]);
    }
    const TracedPacket<W>& t = group[g];
    const int s = t.s;
    const LaneMask<W>& active = t.active;
    const Vec2* offset = t.offset;
    const uint32_t* instance = t.instance;
    const float* depth = t.depth;
    for (int lane = 0; lane < W; ++lane) {
      batch.pixel_x[lane] = t.pixel_x[lane];
      batch.pixel_y[lane] = t.pixel_y[lane];
      batch.sample_index[lane] = static_cast<uint32_t>(s);
    }
    const auto sample_index = [&](int lane) {
      return (static_cast<size_t>(batch.pixel_y[lane]) * options.width + batch.pixel_x[lane]) * spp + s;
    };

    // Hits become surface records, exactly once each (or come cached). A packet of sky keeps the records it holds
    // (zeros, or an earlier packet's): nothing reads an inactive lane's record past a select.
    #pragma omp simd
    for (int lane = 0; lane < W; ++lane) {
      batch.active.lanes[lane] = ((active.lanes[lane] != 0) & (instance[lane] != kNoId)) ? -1 : 0;
    }
    const bool any_hit = batch.active.any();
    if (any_hit && job.hits && !job.hits->surfaces.empty()) {
      for (int lane = 0; lane < W; ++lane) {
        if (batch.active.lanes[lane]) batch.surface.set(lane, job.hits->surfaces[sample_index(lane)]);
      }
    } else if (any_hit) {
      make_surface_points(scene, W, batch.active.lanes, instance, t.primitive, t.bary, t.ray_direction, batch.surface);
    }
    if (job.record) {
      for (int lane = 0; lane < W; ++lane) {
        if (!active.lanes[lane]) continue;
        const bool covered = batch.active.lanes[lane] != 0;
        job.record->hits[sample_index(lane)] =
            covered ? PrimaryHit{instance[lane], t.primitive[lane], t.bary[lane].x, t.bary[lane].y, depth[lane]}
                    : PrimaryHit{};
        if (covered && !job.record->surfaces.empty()) {
          job.record->surfaces[sample_index(lane)] = batch.surface.point(lane);
        }
      }
      continue;
    }
    shade_packet(job.shading, batch, shaded, scratch.shadow_rays);

    // Add the samples to the tile's sums (at one sample: write their values) and write the data AOVs. A whole block (all its pixels inside the tile)
    // goes a row of four pixels at a time; the lanes of a block at the tile's edge one by one.
    const int bx = static_cast<int>(t.pixel_x[0]), by = static_cast<int>(t.pixel_y[0]);  // the block's corner
    if (bx + BW <= x1 && by + BH <= y1) {
      // In the stage: at the block's place in the tile, or, where the tile writes values a block row at a time, in
      // the stage's first block row, which then stays in L1 (all the tile's rows made the Duck's all-AOV frames 2%
      // slower).
      const size_t corner = stage.index(bx - x0, direct ? 0 : by - y0);
      if constexpr (direct) {
        add_block_sums<W, true>(sums, staged ? corner : film.index(bx, by), shaded, batch.active.lanes, job.background,
                                per_light ? lights : 0);
      } else {
        add_block_sums<W, false>(sums, corner, shaded, batch.active.lanes, job.background, per_light ? lights : 0);
      }
      if (data_aovs) {  // (data AOVs are layers, so the tile is staged)
        write_data_block<W>(stage, corner, batch.surface, batch.active.lanes, depth, spp == 1 ? nullptr : offset,
                            scratch.centre_distance.data() + corner, stage.width);
      }
      if (direct && staged && bx + BW == x1) stream_stage_rows(scratch, film, 0, x0, by, tile_w, BH);
      continue;
    }
    for (int lane = 0; lane < W; ++lane) {
      if (!active.lanes[lane]) continue;
      const size_t tp = stage.index(static_cast<int>(batch.pixel_x[lane]) - x0, static_cast<int>(batch.pixel_y[lane]) - y0);
      const bool covered = batch.active.lanes[lane] != 0;
      stage.beauty[tp] += covered ? Vec4(shaded.color_at(lane), 1.0f) : Vec4(job.background, 0.0f);
    }
    for (int lane = 0; layers && lane < W; ++lane) {
      if (!active.lanes[lane]) continue;
      const int px = static_cast<int>(batch.pixel_x[lane]), py = static_cast<int>(batch.pixel_y[lane]);
      const size_t tp = stage.index(px - x0, py - y0);
      const bool covered = batch.active.lanes[lane] != 0;
      if (covered) {
        if (!stage.ambient.empty()) stage.ambient[tp] += shaded.ambient_at(lane);
        if (!stage.emission.empty()) stage.emission[tp] += shaded.emission_at(lane);
        if (!stage.albedo.empty()) stage.albedo[tp] += shaded.albedo_at(lane);
        for (size_t l = 0; per_light && l < lights; ++l) {
          const LightResult r = shaded.lights[l].at(lane);
          const size_t lp = l * tile_stride + tp;
          if (!stage.light_diffuse.empty()) stage.light_diffuse[lp] += r.diffuse;
          if (!stage.light_specular.empty()) stage.light_specular[lp] += r.specular;
          if (!stage.light_visibility.empty()) stage.light_visibility[lp] += r.visibility;
          if (!stage.light_occluder.empty() && r.occluder != kNoId && r.occluder_distance < scratch.occluder_distance[lp]) {
            scratch.occluder_distance[lp] = r.occluder_distance;
            stage.light_occluder[lp] = r.occluder;
          }
        }
      }
      // Data AOVs from the sample nearest the pixel centre (the first sample always qualifies).
      if (!data_aovs) continue;
      const float d = spp == 1 ? 0.0f : glm::length(offset[lane] - Vec2(0.5f));  // one sample: the centre
      if (d < scratch.centre_distance[tp]) {
        scratch.centre_distance[tp] = d;
        const SurfaceLanes& sp = batch.surface;
        if (aovs.has(Aov::normal)) stage.normal[tp] = covered ? sp.shading_normal_at(lane) : Vec3(0.0f);
        if (aovs.has(Aov::position)) stage.position[tp] = covered ? sp.position_at(lane) : Vec3(0.0f);
        // Camera rays have camera-space z = −1, so the hit distance t is the depth along −Z.
        if (aovs.has(Aov::depth)) stage.depth[tp] = covered ? depth[lane] : std::numeric_limits<float>::infinity();
        if (aovs.has(Aov::object_id)) stage.object_id[tp] = covered ? sp.object[lane] : kNoId;
        if (aovs.has(Aov::primitive_id)) stage.primitive_id[tp] = covered ? sp.primitive[lane] : kNoId;
        if (aovs.has(Aov::material_id)) stage.material_id[tp] = covered ? sp.material[lane] : kNoId;
      }
    }
  }

  if (job.record) return true;
  if constexpr (!direct) {
    // Sums → averages, in place in the stage, then every layer's rows out to the film.
    const float weight = 1.0f / static_cast<float>(spp);
    const auto average = [&](auto& sums, size_t planes) {  // (each float of a row: a loop that vectorises)
      constexpr size_t floats = sizeof(sums[0]) / sizeof(float);
      for (size_t l = 0; l < (sums.empty() ? 0 : planes); ++l) {
        for (int y = 0; y < y1 - y0; ++y) {
          float* row = reinterpret_cast<float*>(sums.data() + l * tile_stride + stage.index(0, y));
          for (size_t i = 0; i < floats * static_cast<size_t>(tile_w); ++i) row[i] = row[i] * weight;
        }
      }
    };
    average(stage.beauty, 1);
    average(stage.ambient, 1), average(stage.emission, 1), average(stage.albedo, 1);
    average(stage.light_diffuse, lights), average(stage.light_specular, lights);
    average(stage.light_visibility, lights);
    stream_stage_rows(scratch, film, 0, x0, y0, tile_w, y1 - y0);
  }
  if (staged) _mm_sfence();  // the streamed lines are in memory before the tile is reported done
  return true;
}

// Renders (or records) the tile [x0, x1) × [y0, y1). False: options.cancel was set before it was done, and it
// stopped at the next group of packets (a 64-pixel tile at many samples takes seconds); its film pixels are then
// partly written. (Never inlined: a function of its own in both kernels, whose inclusive cost is the render loop's
// in bench/count_work.sh.)
template <int W>
[[gnu::noinline]] bool render_tile(const Job& job, int x0, int y0, int x1, int y1, Scratch& scratch) {
  constexpr int BW = 4, BH = W / 4;  // a packet's block
  const bool direct = job.options.spp == 1 && (x1 - x0) % BW == 0 && (y1 - y0) % BH == 0 && !job.record;
  return direct ? render_tile_as<W, true>(job, x0, y0, x1, y1, scratch)
                : render_tile_as<W, false>(job, x0, y0, x1, y1, scratch);
}

}  // namespace PHONGRT_KERNELS
}  // namespace
}  // namespace phongrt
