// ceiling.cpp — bare Embree tracing of the renderer's ray pattern (see ceiling.h).
#include "ceiling.h"

#include "phongrt/camera.h"
#include "phongrt/error.h"
#include "phongrt/render.h"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#if defined(__x86_64__)
#include <x86intrin.h>
#endif

namespace phongrt::bench {
namespace {

using Clock = std::chrono::steady_clock;

template <int W>
struct Packet;
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  using RayT = RTCRay16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect16(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayT* r) { rtcOccluded16(valid, s, c, r); }
};
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  using RayT = RTCRay8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect8(valid, s, c, r); }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayT* r) { rtcOccluded8(valid, s, c, r); }
};

struct Counts {
  uint64_t primary = 0, shadow = 0;
  uint64_t tile_ticks = 0, embree_ticks = 0;  // with CeilingOptions::time_embree
  uint64_t blocked = 0;                       // likewise
};

// A cheap, monotonic tick count for the split of a trace into Embree's time and the ceiling's own: the
// time-stamp counter (constant-rate on every CPU Embree's AVX-512 kernels run on), else the steady clock.
inline uint64_t ticks() {
#if defined(__x86_64__)
  return __rdtsc();
#else
  return static_cast<uint64_t>(Clock::now().time_since_epoch().count());
#endif
}

// Runs `call` (an Embree query), adding the ticks it took to `total` when kTimed.
template <bool kTimed, class Call>
inline void embree_call(uint64_t& total, Call&& call) {
  if constexpr (kTimed) {
    const uint64_t start = ticks();
    call();
    total += ticks() - start;
  } else {
    call();
  }
}

template <int W, bool kTimed>
void trace_tile(RTCScene scene, const CameraRays& cam, const Light* light, const CeilingOptions& options, int x0,
                int y0, int x1, int y1, Counts& counts) {
  constexpr int BW = 4, BH = W / 4;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  // Zeroed: lanes a packet leaves inactive hold finite values. Embree's AVX2 kernels split a 16-wide query into
  // 8-wide halves and assert that the rays they take are valid; with garbage in inactive lanes that fired (under
  // valgrind, which offers no AVX-512, it stopped bench/count_work.sh). The renderer writes every lane.
  alignas(64) typename Packet<W>::RayHit rh{};
  // A ray and a hit: the hit is written only by closest-hit shadow queries (CeilingOptions::closest_hit_shadows).
  alignas(64) typename Packet<W>::RayHit shadow_hit{};
  typename Packet<W>::RayT& shadow = shadow_hit.ray;
  alignas(64) int valid[W];
  alignas(64) int shadow_valid[W];
  const int spp = options.offsets ? options.spp : 1;
  for (int by = y0; by < y1; by += BH) {
    for (int bx = x0; bx < x1; bx += BW) {
      for (int s = 0; s < spp; ++s) {
        for (int lane = 0; lane < W; ++lane) {
          const int px = bx + lane % BW, py = by + lane / BW;
          valid[lane] = (px < x1 && py < y1) ? -1 : 0;
          if (!valid[lane]) continue;
          const Vec2 offset = options.offsets
                                  ? (*options.offsets)[(static_cast<size_t>(py) * options.width + px) * spp + s]
                                  : Vec2(0.5f);
          const Ray ray = generate_ray(cam, Vec2(static_cast<float>(px), static_cast<float>(py)) + offset);
          rh.ray.org_x[lane] = ray.origin.x, rh.ray.org_y[lane] = ray.origin.y, rh.ray.org_z[lane] = ray.origin.z;
          rh.ray.dir_x[lane] = ray.direction.x, rh.ray.dir_y[lane] = ray.direction.y;
          rh.ray.dir_z[lane] = ray.direction.z;
          rh.ray.tnear[lane] = ray.tnear;
          rh.ray.tfar[lane] = ray.tfar;
          rh.ray.time[lane] = 0.0f;
          rh.ray.mask[lane] = 0xffffffffu;
          rh.ray.flags[lane] = 0;
          rh.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          ++counts.primary;
        }
        embree_call<kTimed>(counts.embree_ticks, [&] { Packet<W>::intersect(valid, scene, &context, &rh); });
        if (!light) continue;
        bool any = false;
        for (int lane = 0; lane < W; ++lane) {
          shadow_valid[lane] = 0;
          if (!valid[lane] || rh.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
          const Vec3 d(rh.ray.dir_x[lane], rh.ray.dir_y[lane], rh.ray.dir_z[lane]);
          const Vec3 p = Vec3(rh.ray.org_x[lane], rh.ray.org_y[lane], rh.ray.org_z[lane]) + rh.ray.tfar[lane] * d;
          Vec3 ng = glm::normalize(Vec3(rh.hit.Ng_x[lane], rh.hit.Ng_y[lane], rh.hit.Ng_z[lane]));
          if (glm::dot(ng, d) > 0.0f) ng = -ng;
          Vec3 to_light;
          float tfar = kInfinity;
          if (const auto* sun = std::get_if<DirectionalLight>(&light->shape)) {
            to_light = -glm::normalize(sun->direction);
          } else {
            const Vec3 target = std::get<PointLight>(light->shape).position;
            to_light = target - p;
            tfar = 1.0f - 1e-4f;
          }
          if (glm::dot(ng, to_light) <= 0.0f) continue;  // faces away: the renderer traces nothing either
          const Vec3 o = p + ng * (max_abs_component(p) * 0x1.0p-15f);
          shadow.org_x[lane] = o.x, shadow.org_y[lane] = o.y, shadow.org_z[lane] = o.z;
          shadow.dir_x[lane] = to_light.x, shadow.dir_y[lane] = to_light.y, shadow.dir_z[lane] = to_light.z;
          shadow.tnear[lane] = 0.0f;
          shadow.tfar[lane] = tfar;
          shadow.time[lane] = 0.0f;
          shadow.mask[lane] = 0xffffffffu;
          shadow.flags[lane] = 0;
          if (options.closest_hit_shadows) {  // (the any-hit ceiling stays as it was)
            shadow_hit.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
            shadow_hit.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          }
          shadow_valid[lane] = -1;
          any = true;
          ++counts.shadow;
        }
        if (any) {
          embree_call<kTimed>(counts.embree_ticks, [&] {
            if (options.closest_hit_shadows) {
              Packet<W>::intersect(shadow_valid, scene, &context, &shadow_hit);
            } else {
              Packet<W>::occluded(shadow_valid, scene, &context, &shadow);
            }
          });
          if constexpr (kTimed) {  // a blocked ray: a hit (closest-hit), or tfar set to −∞ (any-hit)
            for (int lane = 0; lane < W; ++lane) {
              const bool blocked = options.closest_hit_shadows ? shadow_hit.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID
                                                               : shadow.tfar[lane] < 0.0f;
              counts.blocked += (shadow_valid[lane] != 0 && blocked) ? 1u : 0u;
            }
          }
        }
      }
    }
  }
}

}  // namespace

std::vector<Vec2> sample_offsets(int width, int height, int spp) {
  RenderOptions render;
  render.width = width;
  render.height = height;
  render.spp = spp;
  std::vector<Vec2> offsets(static_cast<size_t>(width) * height * spp);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int s = 0; s < spp; ++s) {
        offsets[(static_cast<size_t>(y) * width + x) * spp + s] =
            pixel_sample_offset(render, static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(s));
      }
    }
  }
  return offsets;
}

CeilingScene::CeilingScene(const Scene& scene, const CeilingOptions& options) {
  const auto start = Clock::now();
  RTCDevice device = rtcNewDevice("verbose=0");
  RTCScene top = rtcNewScene(device);
  int flags = RTC_SCENE_FLAG_NONE;
  if (options.robust) flags |= RTC_SCENE_FLAG_ROBUST;
  if (options.compact) flags |= RTC_SCENE_FLAG_COMPACT;
  rtcSetSceneFlags(top, static_cast<RTCSceneFlags>(flags));
  rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_MEDIUM);
  for (const Instance& instance : scene.instances) {
    const Mesh& mesh = scene.meshes[instance.mesh];
    if (mesh.triangle_count() == 0) continue;
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_MEDIUM);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          sizeof(Vec3), mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const Vec3 p = transform_point(instance.world_from_object, mesh.positions[i]);
      v[3 * i] = p.x, v[3 * i + 1] = p.y, v[3 * i + 2] = p.z;
    }
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(), 0,
                               3 * sizeof(uint32_t), mesh.triangle_count());
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(top, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(top);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw Error("", "ceiling", "Embree failed to build the scene");
  device_ = device;
  scene_ = top;
  build_seconds_ = std::chrono::duration<double>(Clock::now() - start).count();
}

CeilingScene::~CeilingScene() {
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

CeilingResult CeilingScene::trace(const Scene& scene, const Camera& camera, const CeilingOptions& options) const {
  const CameraRays cam = prepare_camera(camera, options.width, options.height);
  const Light* light = options.shadows && !scene.lights.empty() ? &scene.lights.front() : nullptr;
  const int tile = options.tile;
  const int tiles_x = (options.width + tile - 1) / tile, tiles_y = (options.height + tile - 1) / tile;
  tbb::enumerable_thread_specific<Counts> counts;
  const auto start = Clock::now();
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, static_cast<size_t>(tiles_x) * tiles_y, 1),
        [&](const tbb::blocked_range<size_t>& range) {
          for (size_t t = range.begin(); t != range.end(); ++t) {
            const int x0 = static_cast<int>(t % tiles_x) * tile, y0 = static_cast<int>(t / tiles_x) * tile;
            const int x1 = std::min(x0 + tile, options.width), y1 = std::min(y0 + tile, options.height);
            Counts& local = counts.local();
            const auto run = [&]<int W, bool kTimed>() {
              trace_tile<W, kTimed>(static_cast<RTCScene>(scene_), cam, light, options, x0, y0, x1, y1, local);
            };
            if (!options.time_embree) {
              options.packet_width == 16 ? run.template operator()<16, false>() : run.template operator()<8, false>();
            } else {
              const uint64_t tile_start = ticks();
              options.packet_width == 16 ? run.template operator()<16, true>() : run.template operator()<8, true>();
              local.tile_ticks += ticks() - tile_start;
            }
          }
        },
        tbb::simple_partitioner());
  });
  CeilingResult result;
  result.trace_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.build_seconds = build_seconds_;
  uint64_t tile_ticks = 0, embree_ticks = 0;
  for (const Counts& c : counts) {
    result.primary_rays += c.primary;
    result.shadow_rays += c.shadow;
    tile_ticks += c.tile_ticks;
    embree_ticks += c.embree_ticks;
    result.blocked_shadow_rays += c.blocked;
  }
  result.embree_share = tile_ticks ? static_cast<double>(embree_ticks) / static_cast<double>(tile_ticks) : 0.0;
  return result;
}

}  // namespace phongrt::bench
