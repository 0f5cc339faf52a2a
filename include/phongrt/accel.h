// phongrt/accel.h — ray queries against the scene's triangles: the only module that talks to Embree.
// Rays travel in packets of W lanes (16 on AVX-512, 8 on AVX2: see native_packet_width()); a packet's
// memory layout is Embree's RTCRayHitW, so queries need no conversion. No Embree type is visible here.
#pragma once

#include "phongrt/camera.h"
#include "phongrt/scene.h"

#include <cstdint>
#include <memory>

namespace phongrt {

/// Embree's BVH build quality (DESIGN.md §8: medium builds 2.5–3× faster than high, traces as fast).
enum class BvhQuality { low, medium, high };

struct AccelOptions {
  BvhQuality quality = BvhQuality::medium;
  bool compact = false;  ///< RTC_SCENE_FLAG_COMPACT: about a third less BVH memory, about 20% slower
  bool robust = true;    ///< RTC_SCENE_FLAG_ROBUST: no rays slipping through shared edges
  /// Lets primary rays skip back faces of single-sided materials (what a rasterizer with culling shows).
  bool cull_single_sided = false;
};

/// W rays and their hits, laid out exactly as Embree's RTCRayHitW (static_asserts in accel.cpp).
template <int W>
struct alignas(4 * W) RayPacket {
  // Ray (RTCRayW).
  float org_x[W], org_y[W], org_z[W], tnear[W];
  float dir_x[W], dir_y[W], dir_z[W], time[W];
  float tfar[W];  ///< on return: the hit distance; after an occlusion query −∞ when blocked
  uint32_t mask[W], id[W], flags[W];
  // Hit (RTCHitW).
  float ng_x[W], ng_y[W], ng_z[W];
  float u[W], v[W];  ///< barycentrics: P = (1−u−v)·p0 + u·p1 + v·p2
  uint32_t prim_id[W], geom_id[W], inst_id[W];

  void set_ray(int lane, const Ray& ray) {
    org_x[lane] = ray.origin.x, org_y[lane] = ray.origin.y, org_z[lane] = ray.origin.z;
    dir_x[lane] = ray.direction.x, dir_y[lane] = ray.direction.y, dir_z[lane] = ray.direction.z;
    tnear[lane] = ray.tnear;
    tfar[lane] = ray.tfar;
    time[lane] = 0.0f;
    mask[lane] = 0xffffffffu;
    id[lane] = static_cast<uint32_t>(lane);
    flags[lane] = 0;
    geom_id[lane] = kNoId;
    inst_id[lane] = kNoId;
  }
  bool hit(int lane) const { return geom_id[lane] != kNoId; }
  bool occluded(int lane) const { return tfar[lane] < 0.0f; }
  Vec3 origin(int lane) const { return {org_x[lane], org_y[lane], org_z[lane]}; }
  Vec3 direction(int lane) const { return {dir_x[lane], dir_y[lane], dir_z[lane]}; }
};

/// Lane activity for a query: −1 = active, 0 = inactive (Embree's convention).
template <int W>
struct alignas(4 * W) LaneMask {
  int32_t lanes[W] = {};
  bool any() const {
    for (int i = 0; i < W; ++i) {
      if (lanes[i]) return true;
    }
    return false;
  }
};

/// What a hit refers to in the Scene.
struct HitRef {
  uint32_t instance = kNoId;
  uint32_t primitive = kNoId;
  Vec2 barycentric{0.0f};
};

/// The scene's BVH. Move-only; owns the Embree device. Queries are thread-safe.
class Accel {
 public:
  /// Builds the BVH of `scene`, which must outlive the Accel and keep its meshes unchanged: filters read its
  /// materials, and Embree reads its indices and (has_embree_padding) world-space positions in place.
  Accel(const Scene& scene, const AccelOptions& options = {});
  ~Accel();
  Accel(Accel&&) noexcept;
  Accel& operator=(Accel&&) noexcept;
  Accel(const Accel&) = delete;
  Accel& operator=(const Accel&) = delete;

  /// 16 when the CPU runs Embree's 16-wide packets natively (AVX-512), else 8.
  static int native_packet_width();

  /// Closest hits for the active lanes. `primary` enables back-face culling of single-sided
  /// materials when the Accel was built with cull_single_sided.
  void intersect(RayPacket<16>& packet, const LaneMask<16>& active, bool primary = false) const;
  void intersect(RayPacket<8>& packet, const LaneMask<8>& active, bool primary = false) const;
  /// Any-hit queries for the active lanes: tfar becomes −∞ for rays that are blocked.
  void occluded(RayPacket<16>& packet, const LaneMask<16>& active) const;
  void occluded(RayPacket<8>& packet, const LaneMask<8>& active) const;

  /// Single-ray closest hit (tests, tools); returns the hit distance or kInfinity.
  float intersect(const Ray& ray, HitRef* hit = nullptr) const;
  /// Single-ray occlusion test.
  bool occluded(const Ray& ray) const;

  /// Maps a lane's Embree ids to the scene's instance index.
  uint32_t instance_of(uint32_t geom_id, uint32_t inst_id) const;
  /// instance_of for every lane of a queried packet: kNoId where the lane was inactive or hit nothing.
  void instances_of(const RayPacket<16>& packet, const LaneMask<16>& active, uint32_t* instance) const;
  void instances_of(const RayPacket<8>& packet, const LaneMask<8>& active, uint32_t* instance) const;

  double build_seconds() const;
  /// Bytes Embree holds (BVH and its vertex copies), as its memory monitor reported.
  int64_t memory_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace phongrt
