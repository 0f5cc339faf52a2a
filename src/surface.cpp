// surface.cpp — hit → SurfacePoint, and shadow-ray origins.
#include "phongrt/surface.h"

#include "isa_target.h"
#include "row_loads.h"

#include <limits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace phongrt {
namespace {

// Relative size of the offset off the surface. Interpolating a position and Embree's intersection
// test each err by a few ulps of the coordinates (2^-23 relative); 2^-15 ≈ 3e-5 clears them with a
// margin of ~256 ulps yet stays invisible (0.3 mm at 10 m, 3 cm at 1 km).
constexpr float kRelativeShadowOffset = 0x1.0p-15f;

void triangle_vertices(const Mesh& mesh, uint32_t primitive, uint32_t v[3]) {
  const size_t base = 3 * static_cast<size_t>(primitive);
  v[0] = mesh.indices[base], v[1] = mesh.indices[base + 1], v[2] = mesh.indices[base + 2];
}

Vec2 interpolate_uv(const std::vector<Vec2>& uvs, const uint32_t v[3], Vec3 b) {
  if (uvs.empty()) return Vec2(0.0f);
  return b.x * uvs[v[0]] + b.y * uvs[v[1]] + b.z * uvs[v[2]];
}

// safe_normalize() of the lanes' vectors (x, y, z), with the fallback (fx, fy, fz), in place, four lanes per
// SSE instruction (SSE2 is part of x86-64). Square root and division are correctly rounded in either form,
// so the lanes get exactly the bits of the scalar function.
void safe_normalize_lanes(float* x, float* y, float* z, const float* fx, const float* fy, const float* fz) {
#if defined(__SSE2__)
  const __m128 tiny = _mm_set1_ps(1e-30f), largest = _mm_set1_ps(std::numeric_limits<float>::max());
  const __m128 one = _mm_set1_ps(1.0f);
  for (int i = 0; i < kMaxLanes; i += 4) {
    const __m128 vx = _mm_loadu_ps(x + i), vy = _mm_loadu_ps(y + i), vz = _mm_loadu_ps(z + i);
    const __m128 len2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, vx), _mm_mul_ps(vy, vy)), _mm_mul_ps(vz, vz));
    // Usable: > tiny and finite (NaN fails both compares).
    const __m128 usable = _mm_and_ps(_mm_cmpgt_ps(len2, tiny), _mm_cmple_ps(len2, largest));
    const __m128 scale = _mm_div_ps(one, _mm_sqrt_ps(len2));
    const auto select = [&](__m128 v, const float* fallback) {
      return _mm_or_ps(_mm_and_ps(usable, _mm_mul_ps(v, scale)), _mm_andnot_ps(usable, _mm_loadu_ps(fallback + i)));
    };
    _mm_storeu_ps(x + i, select(vx, fx));
    _mm_storeu_ps(y + i, select(vy, fy));
    _mm_storeu_ps(z + i, select(vz, fz));
  }
#else
  for (int i = 0; i < kMaxLanes; ++i) {
    const Vec3 r = safe_normalize(Vec3(x[i], y[i], z[i]), Vec3(fx[i], fy[i], fz[i]));
    x[i] = r.x, y[i] = r.y, z[i] = r.z;
  }
#endif
}

#if PHONGRT_AVX512_KERNELS
// safe_normalize_lanes() of all 16 lanes in one AVX-512 register per component: the same operations.
PHONGRT_TARGET_AVX512 void safe_normalize_lanes_avx512(float* x, float* y, float* z, const float* fx, const float* fy,
                                                       const float* fz) {
  const __m512 vx = _mm512_loadu_ps(x), vy = _mm512_loadu_ps(y), vz = _mm512_loadu_ps(z);
  const __m512 len2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(vx, vx), _mm512_mul_ps(vy, vy)), _mm512_mul_ps(vz, vz));
  const __mmask16 usable = _mm512_cmp_ps_mask(len2, _mm512_set1_ps(1e-30f), _CMP_GT_OQ) &
                           _mm512_cmp_ps_mask(len2, _mm512_set1_ps(std::numeric_limits<float>::max()), _CMP_LE_OQ);
  // (The masked square root: g++ 12 warns of an uninitialised value inside the unmasked intrinsic, GCC bug 105593.)
  const __m512 scale = _mm512_div_ps(_mm512_set1_ps(1.0f), _mm512_maskz_sqrt_ps(0xffff, len2));
  _mm512_storeu_ps(x, _mm512_mask_blend_ps(usable, _mm512_loadu_ps(fx), _mm512_mul_ps(vx, scale)));
  _mm512_storeu_ps(y, _mm512_mask_blend_ps(usable, _mm512_loadu_ps(fy), _mm512_mul_ps(vy, scale)));
  _mm512_storeu_ps(z, _mm512_mask_blend_ps(usable, _mm512_loadu_ps(fz), _mm512_mul_ps(vz, scale)));
}
#endif

// Component c of vertex k of the unit triangle (0,0,0), (1,0,0), (0,1,0) that inactive lanes hold.
constexpr float unit_triangle(int k, int c) { return k > 0 && c == k - 1 ? 1.0f : 0.0f; }

// What the gather hands the lane loops besides the records' own arrays.
struct GatheredLanes {
  float dir[3][kMaxLanes];
  int32_t has_normals[kMaxLanes], flips[kMaxLanes], double_sided[kMaxLanes];  // 0 or 1
  // Every lane's vertex normals are as normalising would leave them (Mesh::unit_normals on an untransformed
  // instance), absent, or the lane is inactive: finish_lanes need not renormalise them.
  bool unit_normals = true;
};

// Gather, lane by lane: the triangles' world-space vertices and normals, as arrays of components, and the lanes'
// ids and uvs. Every lane of `out` is written; inactive lanes hold a harmless unit triangle.
[[gnu::always_inline]] inline void gather_lanes(const Scene& scene, int lanes, const int32_t* active,
                                                const uint32_t* instance_index, const uint32_t* primitive,
                                                const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out,
                                                GatheredLanes& g) {
  float (&p)[3][3][kMaxLanes] = out.vertex_position;
  float (&n)[3][3][kMaxLanes] = out.vertex_normal;
  float (&b)[3][kMaxLanes] = out.barycentric;
  // The lanes' triangles first, in passes that each only load or prefetch: the cache misses of all the lanes'
  // index rows, then of their vertices' data, are in flight together. (In one pass, the lane body is too long for
  // the core to run ahead to the next lanes' loads: on the 1M-triangle terrain, the index and first position
  // loads stalled for two fifths of this function's time.)
  uint32_t triangle[kMaxLanes][3];
  for (int i = 0; i < lanes; ++i) {
    if (!active[i]) continue;
    __builtin_prefetch(&mesh_of(scene, instance_index[i]).indices[3 * static_cast<size_t>(primitive[i])]);
  }
  for (int i = 0; i < lanes; ++i) {
    if (!active[i]) continue;
    const Mesh& m = mesh_of(scene, instance_index[i]);
    triangle_vertices(m, primitive[i], triangle[i]);
    for (const uint32_t v : triangle[i]) {
      __builtin_prefetch(&m.positions[v]);
      if (!m.normals.empty()) __builtin_prefetch(&m.normals[v]);
      if (!m.uvs[0].empty()) __builtin_prefetch(&m.uvs[0][v]);
    }
  }

  // What a run of lanes on the same instance shares (packets mostly hit one), looked up once per run.
  uint32_t looked_up = kNoId;
  const Instance* instance = nullptr;
  const Mesh* mesh = nullptr;
  int32_t mesh_double_sided = 0;
  g.unit_normals = true;
  for (int i = 0; i < kMaxLanes; ++i) {
    if (!(i < lanes && active[i])) {  // the unit triangle (0,0,0), (1,0,0), (0,1,0), seen from +Z
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c) p[k][c][i] = unit_triangle(k, c), n[k][c][i] = 0.0f;
        b[k][i] = k == 0 ? 1.0f : 0.0f;
        g.dir[k][i] = k == 2 ? -1.0f : 0.0f;
      }
      for (int set = 0; set < 2; ++set) out.uv[set][0][i] = out.uv[set][1][i] = 0.0f;
      out.instance[i] = out.mesh[i] = out.primitive[i] = out.material[i] = out.object[i] = 0;
      g.has_normals[i] = g.flips[i] = g.double_sided[i] = 0;
      continue;
    }
    if (instance_index[i] != looked_up) {
      looked_up = instance_index[i];
      instance = &scene.instances[looked_up];
      mesh = &scene.meshes[instance->mesh];
      mesh_double_sided = scene.materials[mesh->material].double_sided ? 1 : 0;
    }
    const uint32_t* v = triangle[i];
    Vec3 pv[3] = {mesh->positions[v[0]], mesh->positions[v[1]], mesh->positions[v[2]]};
    if (!instance->identity) {
      for (Vec3& pk : pv) pk = transform_point(instance->world_from_object, pk);
    }
    Vec3 nv[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    g.has_normals[i] = mesh->normals.empty() ? 0 : 1;
    g.unit_normals &= !g.has_normals[i] || (instance->identity && mesh->unit_normals);
    if (g.has_normals[i]) {
      for (int k = 0; k < 3; ++k) nv[k] = mesh->normals[v[k]];
      if (!instance->identity) {
        for (Vec3& nk : nv) nk = instance->normal_from_object * nk;
      }
    }
    g.flips[i] = instance->flips_winding ? 1 : 0;
    g.double_sided[i] = mesh_double_sided;
    const Vec3 bi(1.0f - bary[i].x - bary[i].y, bary[i].x, bary[i].y);
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) {
        p[k][c][i] = pv[k][c];
        n[k][c][i] = nv[k][c];
      }
      b[k][i] = bi[k];
      g.dir[k][i] = ray_direction[i][k];
    }
    for (int set = 0; set < 2; ++set) {
      const Vec2 uv = interpolate_uv(mesh->uvs[set], v, bi);
      out.uv[set][0][i] = uv.x;
      out.uv[set][1][i] = uv.y;
    }
    out.instance[i] = looked_up, out.mesh[i] = instance->mesh, out.primitive[i] = primitive[i];
    out.material[i] = mesh->material, out.object[i] = instance->object;
  }
}

#if PHONGRT_AVX512_KERNELS
using row_loads::load_rows;

PHONGRT_TARGET_AVX512 inline __m512i broadcast(uint32_t x) { return _mm512_set1_epi32(static_cast<int>(x)); }

// The lanes of `on` from `ids`, zeros elsewhere.
PHONGRT_TARGET_AVX512 inline void store_lanes(__mmask16 on, uint32_t* to, __m512i ids) {
  _mm512_storeu_si512(to, _mm512_maskz_mov_epi32(on, ids));
}

// Where each lane's triangle comes from: its mesh's index rows, positions and normals (the positions where the mesh
// has none: readable, and masked off), and the ids and flags its record carries.
struct LaneSources {
  const uint32_t* indices[kMaxLanes];
  const Vec3* positions[kMaxLanes];
  const Vec3* normals[kMaxLanes];
  const Mesh* mesh[kMaxLanes];
  uint32_t mesh_id[kMaxLanes], material[kMaxLanes], object[kMaxLanes];
  uint32_t flips[kMaxLanes], double_sided[kMaxLanes];  // 0 or 1
  __mmask16 has_normals = 0;
  bool unit_normals = true;  // GatheredLanes::unit_normals
};

// The sources of a packet whose active lanes hit untransformed instances, looked up once per run of lanes on the
// same instance; inactive lanes take the first active lane's. False for a packet with a transformed instance.
PHONGRT_TARGET_AVX512 bool untransformed_sources(const Scene& scene, __mmask16 on, const uint32_t* instance_index,
                                                 LaneSources& src) {
  const uint32_t first = instance_index[__builtin_ctz(on)];
  uint32_t looked_up = kNoId;
  const Instance* instance = nullptr;
  const Mesh* mesh = nullptr;
  bool double_sided = false;
  for (int i = 0; i < kMaxLanes; ++i) {
    const uint32_t id = (on >> i) & 1 ? instance_index[i] : first;
    if (id != looked_up) {
      looked_up = id;
      instance = &scene.instances[id];
      if (!instance->identity) return false;
      mesh = &scene.meshes[instance->mesh];
      double_sided = scene.materials[mesh->material].double_sided;
    }
    src.indices[i] = mesh->indices.data();
    src.positions[i] = mesh->positions.data();
    src.normals[i] = mesh->normals.empty() ? mesh->positions.data() : mesh->normals.data();
    src.mesh[i] = mesh;
    src.mesh_id[i] = instance->mesh, src.material[i] = mesh->material, src.object[i] = instance->object;
    src.flips[i] = instance->flips_winding ? 1 : 0;
    src.double_sided[i] = double_sided ? 1 : 0;
    if (!mesh->normals.empty()) src.has_normals |= static_cast<__mmask16>(1u << i);
    src.unit_normals &= mesh->normals.empty() || mesh->unit_normals;
  }
  return true;
}

// Every lane the unit triangle: the records of a packet without a hit (sky).
PHONGRT_TARGET_AVX512 void gather_no_hit_avx512(SurfaceLanes& out, GatheredLanes& g) {
  g.unit_normals = true;
  for (int k = 0; k < 3; ++k) {
    for (int c = 0; c < 3; ++c) {
      _mm512_storeu_ps(out.vertex_position[k][c], _mm512_set1_ps(unit_triangle(k, c)));
      _mm512_storeu_ps(out.vertex_normal[k][c], _mm512_setzero_ps());
    }
    _mm512_storeu_ps(out.barycentric[k], _mm512_set1_ps(k == 0 ? 1.0f : 0.0f));
    _mm512_storeu_ps(g.dir[k], _mm512_set1_ps(k == 2 ? -1.0f : 0.0f));
  }
  for (int set = 0; set < 2; ++set) {
    for (int c = 0; c < 2; ++c) _mm512_storeu_ps(out.uv[set][c], _mm512_setzero_ps());
  }
  for (uint32_t* ids : {out.instance, out.mesh, out.primitive, out.material, out.object,
                        reinterpret_cast<uint32_t*>(g.has_normals), reinterpret_cast<uint32_t*>(g.flips),
                        reinterpret_cast<uint32_t*>(g.double_sided)}) {
    _mm512_storeu_si512(ids, _mm512_setzero_si512());
  }
}

// The lanes' barycentrics (1 − u − v, u, v) and ray directions; a full packet's de-interleaved by permutes.
PHONGRT_TARGET_AVX512 inline void gather_barycentrics_avx512(int lanes, __mmask16 on, const Vec2* bary,
                                                             const Vec3* ray_direction, SurfaceLanes& out,
                                                             GatheredLanes& g) {
  if (lanes < kMaxLanes) {
    for (int i = 0; i < kMaxLanes; ++i) {
      const bool lane_on = (on >> i) & 1;
      const Vec3 bi = lane_on ? Vec3(1.0f - bary[i].x - bary[i].y, bary[i].x, bary[i].y) : Vec3(1.0f, 0.0f, 0.0f);
      const Vec3 d = lane_on ? ray_direction[i] : Vec3(0.0f, 0.0f, -1.0f);
      for (int k = 0; k < 3; ++k) out.barycentric[k][i] = bi[k], g.dir[k][i] = d[k];
    }
    return;
  }
  const auto* uv = reinterpret_cast<const float*>(bary);
  const auto* xyz = reinterpret_cast<const float*>(ray_direction);
  const __m512 uv_low = _mm512_loadu_ps(uv), uv_high = _mm512_loadu_ps(uv + 16);
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512 u = _mm512_permutex2var_ps(uv_low, even, uv_high);
  const __m512 v = _mm512_permutex2var_ps(uv_low, _mm512_add_epi32(even, broadcast(1)), uv_high);
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  _mm512_storeu_ps(out.barycentric[0], _mm512_mask_blend_ps(on, one, _mm512_sub_ps(_mm512_sub_ps(one, u), v)));
  _mm512_storeu_ps(out.barycentric[1], _mm512_maskz_mov_ps(on, u));
  _mm512_storeu_ps(out.barycentric[2], _mm512_maskz_mov_ps(on, v));
  // Component c of lane i is float 3i + c: from the first two registers where that is below 32, else the third.
  const __m512 d0 = _mm512_loadu_ps(xyz), d1 = _mm512_loadu_ps(xyz + 16), d2 = _mm512_loadu_ps(xyz + 32);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i thrice = _mm512_add_epi32(_mm512_add_epi32(lane, lane), lane);
  for (int c = 0; c < 3; ++c) {
    const __m512i at = _mm512_add_epi32(thrice, broadcast(static_cast<uint32_t>(c)));
    const __m512 low = _mm512_permutex2var_ps(d0, at, d1);
    const __mmask16 high = _mm512_cmpge_epi32_mask(at, broadcast(32));
    const __m512i pick = _mm512_mask_blend_epi32(high, lane, _mm512_sub_epi32(at, broadcast(16)));
    const __m512 component = _mm512_permutex2var_ps(low, pick, d2);
    _mm512_storeu_ps(g.dir[c], _mm512_mask_blend_ps(on, c == 2 ? _mm512_set1_ps(-1.0f) : zero, component));
  }
}

// The lanes' triangles (index rows at indices_of(i) + 3·primitive; inactive lanes read triangle 0's, then take
// vertex 0), then their vertices' positions and the normals of the lanes in `has_normals` (zeros elsewhere), by row
// loads; or, when the active lanes all hit `one_triangle` (a close or large triangle: about half the packets of
// the hall), by broadcasts of its three vertices. Inactive lanes hold the unit triangle. `vertex` receives the
// triangles' vertex indices.
template <bool one_triangle, class IndicesOf, class PositionsOf, class NormalsOf>
PHONGRT_TARGET_AVX512 inline void gather_vertices_avx512(__mmask16 on, __mmask16 has_normals,
                                                         const uint32_t* primitive, IndicesOf indices_of,
                                                         PositionsOf positions_of, NormalsOf normals_of,
                                                         SurfaceLanes& out, __m512i (&vertex)[3]) {
  uint32_t lane_vertex[3][kMaxLanes];
  const int first = __builtin_ctz(on);
  if constexpr (one_triangle) {
    const uint32_t* row = indices_of(first) + 3 * static_cast<size_t>(primitive[first]);
    for (int k = 0; k < 3; ++k) vertex[k] = _mm512_maskz_mov_epi32(on, broadcast(row[k]));
  } else {
    uint32_t lane_primitive[kMaxLanes];
    _mm512_storeu_si512(lane_primitive, _mm512_maskz_loadu_epi32(on, primitive));
    __m512 rows[3];
    load_rows<3>(
        [&](int i) { return reinterpret_cast<const float*>(indices_of(i) + 3 * static_cast<size_t>(lane_primitive[i])); },
        rows);
    for (int k = 0; k < 3; ++k) vertex[k] = _mm512_maskz_mov_epi32(on, _mm512_castps_si512(rows[k]));
  }
  for (int k = 0; k < 3; ++k) _mm512_storeu_si512(lane_vertex[k], vertex[k]);
  for (int k = 0; k < 3; ++k) {
    __m512 position[3], normal[3];
    const uint32_t* at = lane_vertex[k];
    if constexpr (one_triangle) {
      const Vec3 p = positions_of(first)[at[first]], n = has_normals ? normals_of(first)[at[first]] : Vec3(0.0f);
      for (int c = 0; c < 3; ++c) position[c] = _mm512_set1_ps(p[c]), normal[c] = _mm512_set1_ps(n[c]);
    } else {
      load_rows<3>([&](int i) { return reinterpret_cast<const float*>(positions_of(i) + at[i]); }, position);
      if (has_normals) load_rows<3>([&](int i) { return reinterpret_cast<const float*>(normals_of(i) + at[i]); }, normal);
    }
    for (int c = 0; c < 3; ++c) {
      const __m512 unit = _mm512_set1_ps(unit_triangle(k, c));
      _mm512_storeu_ps(out.vertex_position[k][c], _mm512_mask_blend_ps(on, unit, position[c]));
      _mm512_storeu_ps(out.vertex_normal[k][c], has_normals ? _mm512_maskz_mov_ps(has_normals, normal[c])
                                                            : _mm512_setzero_ps());
    }
  }
}

// gather_vertices_avx512() for a packet on one mesh whose active lanes hit at most kFewTriangles distinct triangles
// (a third of the hall's packets at 1920×1080 hit two to four): each triangle's vertices loaded once and moved into
// its lanes, where sixteen row loads and transposes per array would load the same rows again and again. The same
// values in the same places. False, writing nothing, for a packet on more triangles.
PHONGRT_TARGET_AVX512 inline bool gather_few_triangles_avx512(__mmask16 on, __mmask16 has_normals,
                                                              const uint32_t* primitive, const Mesh& mesh,
                                                              SurfaceLanes& out, __m512i (&vertex)[3]) {
  constexpr int kFewTriangles = 4;
  const __m512i primitives = _mm512_maskz_loadu_epi32(on, primitive);
  __mmask16 lanes_on[kFewTriangles];
  const uint32_t* row[kFewTriangles];
  int count = 0;
  for (__mmask16 left = on; left != 0; ++count) {
    if (count == kFewTriangles) return false;
    const uint32_t p = primitive[__builtin_ctz(left)];
    lanes_on[count] = _mm512_mask_cmpeq_epi32_mask(left, primitives, broadcast(p));
    row[count] = &mesh.indices[3 * static_cast<size_t>(p)];
    left &= static_cast<__mmask16>(~lanes_on[count]);
  }
  for (int k = 0; k < 3; ++k) {
    vertex[k] = _mm512_setzero_si512();
    for (int t = 0; t < count; ++t) vertex[k] = _mm512_mask_mov_epi32(vertex[k], lanes_on[t], broadcast(row[t][k]));
    for (int c = 0; c < 3; ++c) {
      __m512 position = _mm512_set1_ps(unit_triangle(k, c)), normal = _mm512_setzero_ps();
      for (int t = 0; t < count; ++t) {
        const uint32_t v = row[t][k];
        position = _mm512_mask_mov_ps(position, lanes_on[t], _mm512_set1_ps(mesh.positions[v][c]));
        if (has_normals) {
          normal = _mm512_mask_mov_ps(normal, lanes_on[t] & has_normals, _mm512_set1_ps(mesh.normals[v][c]));
        }
      }
      _mm512_storeu_ps(out.vertex_position[k][c], position);
      _mm512_storeu_ps(out.vertex_normal[k][c], normal);
    }
  }
  return true;
}

// gather_lanes() in AVX-512 for a packet whose active lanes all hit untransformed instances (after
// bake_single_instances, every instance of a mesh placed once): its index rows, positions and normals by row loads
// (load_rows), its barycentrics and directions by permutes; its uvs by row loads when the lanes share one
// instance (packets mostly do), else lane by lane; or for a packet without an active lane (sky), by stores. The
// same values in the same places. Returns false, writing nothing, for any other packet.
PHONGRT_TARGET_AVX512 bool gather_untransformed_avx512(const Scene& scene, int lanes, const int32_t* active,
                                                       const uint32_t* instance_index, const uint32_t* primitive,
                                                       const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out,
                                                       GatheredLanes& g) {
  const auto in_range = static_cast<__mmask16>(lanes >= kMaxLanes ? 0xffffu : (1u << lanes) - 1u);
  const __mmask16 on = _mm512_mask_cmpneq_epi32_mask(in_range, _mm512_maskz_loadu_epi32(in_range, active),
                                                     _mm512_setzero_si512());
  if (on == 0) {
    gather_no_hit_avx512(out, g);
    return true;
  }
  const uint32_t first = instance_index[__builtin_ctz(on)];
  const __m512i instance_ids = _mm512_maskz_loadu_epi32(on, instance_index);
  if (!_mm512_mask_cmpneq_epi32_mask(on, instance_ids, broadcast(first))) {
    const Instance& instance = scene.instances[first];
    const Mesh& mesh = scene.meshes[instance.mesh];
    if (!instance.identity) return false;
    const __mmask16 has_normals = mesh.normals.empty() ? 0 : on;
    const auto indices = [&](int) { return mesh.indices.data(); };
    const auto positions = [&](int) { return mesh.positions.data(); };
    const auto normals = [&](int) { return mesh.normals.data(); };
    __m512i vertex[3];
    const __m512i primitives = _mm512_maskz_loadu_epi32(on, primitive);
    const uint32_t first_primitive = primitive[__builtin_ctz(on)];
    const bool one_triangle = !_mm512_mask_cmpneq_epi32_mask(on, primitives, broadcast(first_primitive));
    if (one_triangle) {
      gather_vertices_avx512<true>(on, has_normals, primitive, indices, positions, normals, out, vertex);
    } else if (!gather_few_triangles_avx512(on, has_normals, primitive, mesh, out, vertex)) {
      gather_vertices_avx512<false>(on, has_normals, primitive, indices, positions, normals, out, vertex);
    }
    gather_barycentrics_avx512(lanes, on, bary, ray_direction, out, g);
    // The uvs: interpolate_uv, b0·uv0 + b1·uv1 + b2·uv2 summed left to right, of the one triangle's broadcast uvs or
    // of each lane's by row loads (inactive lanes read vertex 0's, then hold zeros).
    uint32_t lane_vertex[3][kMaxLanes];
    if (!one_triangle) {
      for (int k = 0; k < 3; ++k) _mm512_storeu_si512(lane_vertex[k], vertex[k]);
    }
    const uint32_t* triangle = &mesh.indices[3 * static_cast<size_t>(first_primitive)];
    for (int set = 0; set < 2; ++set) {
      const std::vector<Vec2>& uvs = mesh.uvs[set];
      __m512 uv[2] = {_mm512_setzero_ps(), _mm512_setzero_ps()};
      for (int k = 0; k < 3 && !uvs.empty(); ++k) {
        __m512 at[2];
        if (one_triangle) {
          const Vec2 t = uvs[triangle[k]];
          at[0] = _mm512_set1_ps(t.x), at[1] = _mm512_set1_ps(t.y);
        } else {
          load_rows<2>([&](int i) { return &uvs[lane_vertex[k][i]].x; }, at);
        }
        const __m512 b = _mm512_loadu_ps(out.barycentric[k]);
        for (int c = 0; c < 2; ++c) {
          const __m512 term = _mm512_mul_ps(b, at[c]);
          uv[c] = k == 0 ? term : _mm512_add_ps(uv[c], term);
        }
      }
      for (int c = 0; c < 2; ++c) _mm512_storeu_ps(out.uv[set][c], _mm512_maskz_mov_ps(on, uv[c]));
    }
    store_lanes(has_normals, reinterpret_cast<uint32_t*>(g.has_normals), broadcast(1));
    store_lanes(on, out.mesh, broadcast(instance.mesh));
    store_lanes(on, out.material, broadcast(mesh.material));
    store_lanes(on, out.object, broadcast(instance.object));
    store_lanes(on, reinterpret_cast<uint32_t*>(g.flips), broadcast(instance.flips_winding ? 1 : 0));
    store_lanes(on, reinterpret_cast<uint32_t*>(g.double_sided),
                broadcast(scene.materials[mesh.material].double_sided ? 1 : 0));
    g.unit_normals = mesh.normals.empty() || mesh.unit_normals;
  } else {  // several instances: each lane through its own mesh
    LaneSources src;
    if (!untransformed_sources(scene, on, instance_index, src)) return false;
    __m512i vertex[3];
    const auto indices = [&](int i) { return src.indices[i]; };
    const auto positions = [&](int i) { return src.positions[i]; };
    const auto normals = [&](int i) { return src.normals[i]; };
    gather_vertices_avx512<false>(on, on & src.has_normals, primitive, indices, positions, normals, out, vertex);
    gather_barycentrics_avx512(lanes, on, bary, ray_direction, out, g);
    uint32_t lane_vertex[3][kMaxLanes];
    for (int k = 0; k < 3; ++k) _mm512_storeu_si512(lane_vertex[k], vertex[k]);
    for (int i = 0; i < kMaxLanes; ++i) {  // interpolate_uv, lane by lane
      const bool lane_on = (on >> i) & 1;
      for (int set = 0; set < 2; ++set) {
        const std::vector<Vec2>& uvs = src.mesh[i]->uvs[set];
        const uint32_t v[3] = {lane_vertex[0][i], lane_vertex[1][i], lane_vertex[2][i]};
        const Vec2 uv = lane_on ? interpolate_uv(uvs, v, Vec3(out.barycentric[0][i], out.barycentric[1][i],
                                                                out.barycentric[2][i]))
                                : Vec2(0.0f);
        out.uv[set][0][i] = uv.x, out.uv[set][1][i] = uv.y;
      }
    }
    store_lanes(on & src.has_normals, reinterpret_cast<uint32_t*>(g.has_normals), broadcast(1));
    store_lanes(on, out.mesh, _mm512_loadu_si512(src.mesh_id));
    store_lanes(on, out.material, _mm512_loadu_si512(src.material));
    store_lanes(on, out.object, _mm512_loadu_si512(src.object));
    store_lanes(on, reinterpret_cast<uint32_t*>(g.flips), _mm512_loadu_si512(src.flips));
    store_lanes(on, reinterpret_cast<uint32_t*>(g.double_sided), _mm512_loadu_si512(src.double_sided));
    g.unit_normals = src.unit_normals;
  }
  store_lanes(on, out.instance, instance_ids);
  store_lanes(on, out.primitive, _mm512_maskz_loadu_epi32(on, primitive));
  return true;
}
#endif

// From the gathered vertices to the records: position, face normal, shading normal and the side seen, lane-parallel.
template <Isa isa>
[[gnu::always_inline]] inline void finish_lanes(SurfaceLanes& out, const GatheredLanes& g) {
  const auto normalize = [](float* x, float* y, float* z, const float* fx, const float* fy, const float* fz) {
#if PHONGRT_AVX512_KERNELS
    if constexpr (isa == Isa::avx512) return safe_normalize_lanes_avx512(x, y, z, fx, fy, fz);
#endif
    safe_normalize_lanes(x, y, z, fx, fy, fz);
  };
  float (&p)[3][3][kMaxLanes] = out.vertex_position;
  float (&n)[3][3][kMaxLanes] = out.vertex_normal;
  const float (&b)[3][kMaxLanes] = out.barycentric;
  // Position (interpolated, not t along the ray: it lies on the triangle) and the face normal from the
  // counter-clockwise winding; a mirroring transform reverses the winding.
  float (&pos)[3][kMaxLanes] = out.position;
  float (&ng)[3][kMaxLanes] = out.geometric_normal;
  float up[3][kMaxLanes];
  for (int i = 0; i < kMaxLanes; ++i) {
    for (int c = 0; c < 3; ++c) pos[c][i] = b[0][i] * p[0][c][i] + b[1][i] * p[1][c][i] + b[2][i] * p[2][c][i];
    const float e1x = p[1][0][i] - p[0][0][i], e1y = p[1][1][i] - p[0][1][i], e1z = p[1][2][i] - p[0][2][i];
    const float e2x = p[2][0][i] - p[0][0][i], e2y = p[2][1][i] - p[0][1][i], e2z = p[2][2][i] - p[0][2][i];
    const float sign = g.flips[i] ? -1.0f : 1.0f;  // negation by a sign multiply: exact
    ng[0][i] = sign * (e1y * e2z - e2y * e1z);  // glm::cross's formula
    ng[1][i] = sign * (e1z * e2x - e2z * e1x);
    ng[2][i] = sign * (e1x * e2y - e2x * e1y);
    up[0][i] = 0.0f, up[1][i] = 1.0f, up[2][i] = 0.0f;
  }
  normalize(ng[0], ng[1], ng[2], up[0], up[1], up[2]);

  // Shading normal: each vertex normal renormalised (face normal where unusable or absent; normals baked unit
  // already are what that makes of them, and lanes without normals take the face normal below), blended,
  // renormalised.
  float (&shading)[3][kMaxLanes] = out.shading_normal;
  if (!g.unit_normals) {
    for (int k = 0; k < 3; ++k) normalize(n[k][0], n[k][1], n[k][2], ng[0], ng[1], ng[2]);
  }
  for (int i = 0; i < kMaxLanes; ++i) {
    for (int c = 0; c < 3; ++c) {
      shading[c][i] = b[0][i] * n[0][c][i] + b[1][i] * n[1][c][i] + b[2][i] * n[2][c][i];
    }
  }
  normalize(shading[0], shading[1], shading[2], ng[0], ng[1], ng[2]);
#pragma omp simd
  for (int i = 0; i < kMaxLanes; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float face = ng[c][i];
      const bool own = g.has_normals[i] != 0;
      shading[c][i] = own ? shading[c][i] : face;
      for (int k = 0; k < 3; ++k) n[k][c][i] = own ? n[k][c][i] : face;
    }
  }

  // Which side the viewer sees; double-sided materials turn every normal towards the viewer (a sign multiply:
  // exact). A packet that turns none (single-sided materials, or every lane seen from the front) skips the
  // multiplies: fifteen arrays read, multiplied by 1 and written back were about a tenth of a record's instructions.
  int32_t any_flip = 0;
#pragma omp simd reduction(| : any_flip)
  for (int i = 0; i < kMaxLanes; ++i) {
    const int32_t back_face = ng[0][i] * g.dir[0][i] + ng[1][i] * g.dir[1][i] + ng[2][i] * g.dir[2][i] > 0.0f;  // glm::dot
    const int32_t flip = back_face & g.double_sided[i];
    out.back_face[i] = back_face & (1 - flip);
    out.flipped[i] = flip;
    any_flip |= flip;
  }
  if (!any_flip) return;
  for (int i = 0; i < kMaxLanes; ++i) {
    const float sign = out.flipped[i] ? -1.0f : 1.0f;
    for (int c = 0; c < 3; ++c) {
      ng[c][i] *= sign;
      shading[c][i] *= sign;
      for (int k = 0; k < 3; ++k) n[k][c][i] *= sign;
    }
  }
}

void make_surface_points_baseline(const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                                  const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction,
                                  SurfaceLanes& out) {
  GatheredLanes g;
  gather_lanes(scene, lanes, active, instance, primitive, bary, ray_direction, out, g);
  finish_lanes<Isa::baseline>(out, g);
}

#if PHONGRT_AVX512_KERNELS
PHONGRT_TARGET_AVX512 void make_surface_points_avx512(const Scene& scene, int lanes, const int32_t* active,
                                                      const uint32_t* instance, const uint32_t* primitive,
                                                      const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out) {
  GatheredLanes g;
  if (!gather_untransformed_avx512(scene, lanes, active, instance, primitive, bary, ray_direction, out, g)) {
    gather_lanes(scene, lanes, active, instance, primitive, bary, ray_direction, out, g);
  }
  finish_lanes<Isa::avx512>(out, g);
}
#endif

}  // namespace

void make_surface_points(Isa isa, const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out) {
  lanes = std::clamp(lanes, 0, kMaxLanes);  // the lane arrays' size
#if PHONGRT_AVX512_KERNELS
  if (isa == Isa::avx512 && isa_supported(Isa::avx512)) {
    return make_surface_points_avx512(scene, lanes, active, instance, primitive, bary, ray_direction, out);
  }
#endif
  (void)isa;
  make_surface_points_baseline(scene, lanes, active, instance, primitive, bary, ray_direction, out);
}

void make_surface_points(const Scene& scene, int lanes, const int32_t* active, const uint32_t* instance,
                         const uint32_t* primitive, const Vec2* bary, const Vec3* ray_direction, SurfaceLanes& out) {
  make_surface_points(best_isa(), scene, lanes, active, instance, primitive, bary, ray_direction, out);
}

void make_surface_point(const Scene& scene, uint32_t instance, uint32_t primitive, Vec2 bary, Vec3 ray_direction,
                        SurfacePoint& sp) {
  const int32_t active = -1;
  SurfaceLanes lanes;
  make_surface_points(scene, 1, &active, &instance, &primitive, &bary, &ray_direction, lanes);
  sp = lanes.point(0);
}

SurfacePoint SurfaceLanes::point(int lane) const {
  SurfacePoint sp;
  const auto vec = [lane](const float (&a)[3][kMaxLanes]) { return Vec3(a[0][lane], a[1][lane], a[2][lane]); };
  sp.position = vec(position);
  sp.geometric_normal = vec(geometric_normal);
  sp.shading_normal = vec(shading_normal);
  sp.barycentric = vec(barycentric);
  for (int set = 0; set < 2; ++set) sp.uv[set] = Vec2(uv[set][0][lane], uv[set][1][lane]);
  for (int k = 0; k < 3; ++k) {
    sp.vertex_position[k] = vec(vertex_position[k]);
    sp.vertex_normal[k] = vec(vertex_normal[k]);
  }
  sp.instance = instance[lane], sp.mesh = mesh[lane], sp.primitive = primitive[lane];
  sp.material = material[lane], sp.object = object[lane];
  sp.back_face = back_face[lane] != 0;
  sp.flipped = flipped[lane] != 0;
  return sp;
}

void SurfaceLanes::set(int lane, const SurfacePoint& sp) {
  const auto put = [lane](float (&a)[3][kMaxLanes], Vec3 v) {
    for (int c = 0; c < 3; ++c) a[c][lane] = v[c];
  };
  put(position, sp.position);
  put(geometric_normal, sp.geometric_normal);
  put(shading_normal, sp.shading_normal);
  put(barycentric, sp.barycentric);
  for (int set = 0; set < 2; ++set) uv[set][0][lane] = sp.uv[set].x, uv[set][1][lane] = sp.uv[set].y;
  for (int k = 0; k < 3; ++k) {
    put(vertex_position[k], sp.vertex_position[k]);
    put(vertex_normal[k], sp.vertex_normal[k]);
  }
  instance[lane] = sp.instance, mesh[lane] = sp.mesh, primitive[lane] = sp.primitive;
  material[lane] = sp.material, object[lane] = sp.object;
  back_face[lane] = sp.back_face ? 1 : 0;
  flipped[lane] = sp.flipped ? 1 : 0;
}

float surface_alpha(const Scene& scene, const Instance& instance, uint32_t primitive, Vec2 bary) {
  const Mesh& mesh = scene.meshes[instance.mesh];
  const Material& material = scene.materials[mesh.material];
  float alpha = material.alpha;
  if (const TextureRef& ref = material.base_color_texture; ref.valid()) {
    uint32_t v[3];
    triangle_vertices(mesh, primitive, v);
    const Vec2 uv = interpolate_uv(mesh.uvs[ref.texcoord & 1], v, Vec3(1.0f - bary.x - bary.y, bary.x, bary.y));
    alpha *= sample_texture(scene.textures[ref.texture], ref, uv).a;
  }
  return alpha;
}

namespace {

[[gnu::always_inline]] inline void shadow_starts_lanes(const SurfaceLanes& s, int lanes, float lifted[3][kMaxLanes],
                                                       float offset[kMaxLanes]) {
  // The same operations in the same order as the vector forms (glm::dot sums x, y, z in order; std::max takes
  // the first of equals), lane-parallel.
  lanes = std::clamp(lanes, 0, kMaxLanes);
  const auto largest = [](float a, float b) { return a < b ? b : a; };  // std::max
#pragma omp simd
  for (int i = 0; i < lanes; ++i) {
    // The offset: proportional to the largest coordinate magnitude of the triangle; the floor keeps a
    // triangle at the origin (magnitude ≈ 0 and denormal ulps) off its own plane.
    float magnitude = 0.0f;
    for (int k = 0; k < 3; ++k) {
      const float m = largest(largest(std::abs(s.vertex_position[k][0][i]), std::abs(s.vertex_position[k][1][i])),
                              std::abs(s.vertex_position[k][2][i]));
      magnitude = k == 0 ? m : largest(magnitude, m);
    }
    offset[i] = largest(magnitude * kRelativeShadowOffset, 1e-30f);

    // Terminator fix: lift P onto the curved surface the vertex normals describe — the blend of P's
    // projections onto each vertex's tangent plane, taken only where P lies below that plane.
    const float px = s.position[0][i], py = s.position[1][i], pz = s.position[2][i];
    float lx = 0.0f, ly = 0.0f, lz = 0.0f;
    for (int k = 0; k < 3; ++k) {
      const float nx = s.vertex_normal[k][0][i], ny = s.vertex_normal[k][1][i], nz = s.vertex_normal[k][2][i];
      const float d = (px - s.vertex_position[k][0][i]) * nx + (py - s.vertex_position[k][1][i]) * ny +
                      (pz - s.vertex_position[k][2][i]) * nz;
      const float below = d < 0.0f ? d : 0.0f;  // std::min(0, d)
      const float w = s.barycentric[k][i];
      lx += w * (px - below * nx);
      ly += w * (py - below * ny);
      lz += w * (pz - below * nz);
    }
    // Lifting only helps on the side the smooth normals face; never move to the far side. A flat-shaded
    // triangle (shading normal = face normal) is not lifted.
    const float gx = s.geometric_normal[0][i], gy = s.geometric_normal[1][i], gz = s.geometric_normal[2][i];
    // (Bitwise & and |, not && and ||: no branches, so the loop vectorises.)
    const bool flat = (s.shading_normal[0][i] == gx) & (s.shading_normal[1][i] == gy) & (s.shading_normal[2][i] == gz);
    const bool up = (lx - px) * gx + (ly - py) * gy + (lz - pz) * gz > 0.0f;
    const bool lift = !flat & up;
    lifted[0][i] = lift ? lx : px;
    lifted[1][i] = lift ? ly : py;
    lifted[2][i] = lift ? lz : pz;
  }
}

#if PHONGRT_AVX512_KERNELS
PHONGRT_TARGET_AVX512 void shadow_starts_avx512(const SurfaceLanes& s, int lanes, float lifted[3][kMaxLanes],
                                                float offset[kMaxLanes]) {
  shadow_starts_lanes(s, lanes, lifted, offset);
}
#endif

}  // namespace

void shadow_starts(const SurfaceLanes& s, int lanes, float lifted[3][kMaxLanes], float offset[kMaxLanes]) {
#if PHONGRT_AVX512_KERNELS
  if (best_isa() == Isa::avx512) return shadow_starts_avx512(s, lanes, lifted, offset);
#endif
  shadow_starts_lanes(s, lanes, lifted, offset);
}

namespace {

// shadow_starts() of one record.
void shadow_start(const SurfacePoint& sp, Vec3& lifted, float& offset) {
  SurfaceLanes one;
  one.set(0, sp);
  float l[3][kMaxLanes], o[kMaxLanes];
  shadow_starts(one, 1, l, o);
  lifted = Vec3(l[0][0], l[1][0], l[2][0]);
  offset = o[0];
}

}  // namespace

float shadow_offset(const SurfacePoint& sp) {
  Vec3 lifted;
  float offset;
  shadow_start(sp, lifted, offset);
  return offset;
}

Vec3 lifted_position(const SurfacePoint& sp) {
  Vec3 lifted;
  float offset;
  shadow_start(sp, lifted, offset);
  return lifted;
}

Vec3 shadow_ray_origin(const SurfacePoint& sp, Vec3 to_light) {
  Vec3 lifted;
  float offset;
  shadow_start(sp, lifted, offset);
  return shadow_ray_origin(lifted, offset, sp.geometric_normal, to_light);
}

}  // namespace phongrt
