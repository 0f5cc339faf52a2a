// accel.cpp — the Embree device, the BVH build and the ray queries. Meshes placed once are baked into
// the top-level scene in world space; meshes placed several times get one BVH and Embree instances.
#include "phongrt/accel.h"

#include "phongrt/error.h"
#include "phongrt/surface.h"
#include "isa_target.h"

#include <embree3/rtcore.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace phongrt {
namespace {

template <int W, typename EmbreeRayHit>
constexpr bool same_layout() {
  using P = RayPacket<W>;
  return sizeof(P) == sizeof(EmbreeRayHit) && alignof(P) == alignof(EmbreeRayHit) &&
         offsetof(P, org_x) == offsetof(EmbreeRayHit, ray.org_x) &&
         offsetof(P, tnear) == offsetof(EmbreeRayHit, ray.tnear) &&
         offsetof(P, tfar) == offsetof(EmbreeRayHit, ray.tfar) &&
         offsetof(P, flags) == offsetof(EmbreeRayHit, ray.flags) &&
         offsetof(P, ng_x) == offsetof(EmbreeRayHit, hit.Ng_x) &&
         offsetof(P, u) == offsetof(EmbreeRayHit, hit.u) &&
         offsetof(P, prim_id) == offsetof(EmbreeRayHit, hit.primID) &&
         offsetof(P, geom_id) == offsetof(EmbreeRayHit, hit.geomID) &&
         offsetof(P, inst_id) == offsetof(EmbreeRayHit, hit.instID);
}
static_assert(same_layout<16, RTCRayHit16>(), "RayPacket<16> must mirror RTCRayHit16");
static_assert(same_layout<8, RTCRayHit8>(), "RayPacket<8> must mirror RTCRayHit8");
static_assert(RTC_MAX_INSTANCE_LEVEL_COUNT == 1, "RayPacket holds one instance level");

// Our intersection context: Embree's, followed by what our filters need to know about the query.
struct QueryContext {
  RTCIntersectContext embree;
  bool cull_back_faces = false;
};

// What a geometry's filter function reads.
struct GeometryData {
  const Scene* scene = nullptr;
  uint32_t instance = 0;  // a representative instance (any: alpha does not depend on placement)
  bool alpha_test = false;
  bool cull_back_faces = false;  // single-sided material and cull_single_sided requested
  bool flips_winding = false;    // front faces are clockwise (mirrored transform)
};

// Rejects candidate hits that are cut out by alpha or are culled back faces.
void filter_hits(const RTCFilterFunctionNArguments* args) {
  const auto* data = static_cast<const GeometryData*>(args->geometryUserPtr);
  const auto* context = reinterpret_cast<const QueryContext*>(args->context);
  const bool cull = data->cull_back_faces && context->cull_back_faces;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (cull) {
      // Embree's Ng is (v1 − v0) × (v2 − v0) in the geometry's space, as is the ray inside an instance.
      const Vec3 ng(RTCHitN_Ng_x(args->hit, args->N, i), RTCHitN_Ng_y(args->hit, args->N, i),
                    RTCHitN_Ng_z(args->hit, args->N, i));
      const Vec3 dir(RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                     RTCRayN_dir_z(args->ray, args->N, i));
      const float facing = glm::dot(ng, dir);
      if (data->flips_winding ? facing < 0.0f : facing > 0.0f) {
        args->valid[i] = 0;
        continue;
      }
    }
    if (data->alpha_test) {
      const Vec2 bary(RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i));
      const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
      const Instance& instance = data->scene->instances[data->instance];
      const Material& material = data->scene->materials[data->scene->meshes[instance.mesh].material];
      if (surface_alpha(*data->scene, instance, prim, bary) < material.alpha_cutoff) args->valid[i] = 0;
    }
  }
}

RTCBuildQuality embree_quality(BvhQuality quality) {
  switch (quality) {
    case BvhQuality::low: return RTC_BUILD_QUALITY_LOW;
    case BvhQuality::high: return RTC_BUILD_QUALITY_HIGH;
    case BvhQuality::medium:
    default: return RTC_BUILD_QUALITY_MEDIUM;
  }
}

}  // namespace

struct Accel::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> prototypes;          // one per instanced mesh
  uint32_t instance_count = 0;               // top-level geometry ids are the scene's instance indices
  std::vector<GeometryData> geometry_data;   // stable storage for filter user data
  std::string error;                         // first error the device reported
  std::mutex error_mutex;
  std::atomic<int64_t> memory{0};
  double build_seconds = 0.0;

  ~Impl() {
    if (top) rtcReleaseScene(top);
    for (RTCScene s : prototypes) rtcReleaseScene(s);
    if (device) rtcReleaseDevice(device);
  }

  // Turns an error the device reported since the last check into an exception.
  void check(const char* step) {
    std::string message;
    {
      std::lock_guard lock(error_mutex);
      message.swap(error);
    }
    if (message.empty() && device && rtcGetDeviceError(device) != RTC_ERROR_NONE) message = "unknown Embree error";
    if (!message.empty()) throw Error("", std::string("embree: ") + step, message);
  }

  RTCScene new_scene(const AccelOptions& options) {
    RTCScene scene = rtcNewScene(device);
    int flags = RTC_SCENE_FLAG_NONE;
    if (options.robust) flags |= RTC_SCENE_FLAG_ROBUST;
    if (options.compact) flags |= RTC_SCENE_FLAG_COMPACT;
    rtcSetSceneFlags(scene, static_cast<RTCSceneFlags>(flags));
    rtcSetSceneBuildQuality(scene, embree_quality(options.quality));
    return scene;
  }

  // Creates a triangle geometry for `mesh`, with vertices transformed by `transform`, attached to `scene` as
  // geometry `id`.
  void attach_mesh(RTCScene scene, unsigned id, const Scene& source, const Mesh& mesh, const Mat4& transform,
                   bool identity, GeometryData* data, const AccelOptions& options) {
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geometry, embree_quality(options.quality));
    // Indices are shared; so are positions in world space whose allocation allows Embree's 16-byte load of the
    // last vertex (saves a copy: 12 bytes a vertex). Others are copied (transformed) into Embree's padded buffer.
    if (identity && has_embree_padding(mesh)) {
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, mesh.positions.data(), 0,
                                 sizeof(Vec3), mesh.positions.size());
    } else {
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                                   RTC_FORMAT_FLOAT3, sizeof(Vec3),
                                                                   mesh.positions.size()));
      for (size_t v = 0; v < mesh.positions.size(); ++v) {
        const Vec3 p = identity ? mesh.positions[v] : transform_point(transform, mesh.positions[v]);
        vertices[3 * v + 0] = p.x, vertices[3 * v + 1] = p.y, vertices[3 * v + 2] = p.z;
      }
    }
    check("vertex buffer");
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(), 0,
                               3 * sizeof(uint32_t), mesh.triangle_count());
    const Material& material = source.materials[mesh.material];
    data->alpha_test = material.alpha_mode == AlphaMode::mask;
    data->cull_back_faces = options.cull_single_sided && !material.double_sided;
    if (data->alpha_test || data->cull_back_faces) {
      rtcSetGeometryUserData(geometry, data);
      rtcSetGeometryIntersectFilterFunction(geometry, filter_hits);
      rtcSetGeometryOccludedFilterFunction(geometry, filter_hits);
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(scene, geometry, id);
    rtcReleaseGeometry(geometry);
    check("geometry");
  }
};

Accel::Accel(const Scene& scene, const AccelOptions& options) : impl_(std::make_unique<Impl>()) {
  const auto start = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  im.device = rtcNewDevice("verbose=0");
  if (!im.device) throw Error("", "embree", "cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceErrorFunction(
      im.device,
      [](void* user, RTCError, const char* message) {
        auto* impl = static_cast<Impl*>(user);
        std::lock_guard lock(impl->error_mutex);
        if (impl->error.empty()) impl->error = message ? message : "unknown Embree error";
      },
      &im);
  rtcSetDeviceMemoryMonitorFunction(
      im.device,
      [](void* user, ssize_t bytes, bool) {
        static_cast<Impl*>(user)->memory.fetch_add(bytes, std::memory_order_relaxed);
        return true;
      },
      &im);

  // How often each mesh is placed: once → baked into the top level, more → one BVH, many instances.
  std::vector<uint32_t> uses(scene.meshes.size(), 0);
  for (const Instance& instance : scene.instances) ++uses[instance.mesh];

  im.geometry_data.resize(scene.instances.size() + scene.meshes.size());
  im.top = im.new_scene(options);
  std::vector<RTCScene> prototype_of(scene.meshes.size(), nullptr);
  // Each instance is the top-level geometry whose id is its index (ids of meshes without triangles stay unused):
  // a hit's geometry id names its instance without a table (a gather per packet).
  if (scene.instances.size() >= RTC_INVALID_GEOMETRY_ID) {
    const std::string count = std::to_string(scene.instances.size());
    throw Error("", "embree", count + " instances: more than Embree's geometry ids can name");
  }
  im.instance_count = static_cast<uint32_t>(scene.instances.size());
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& instance = scene.instances[i];
    const Mesh& mesh = scene.meshes[instance.mesh];
    if (mesh.triangle_count() == 0) continue;
    if (uses[instance.mesh] == 1) {
      GeometryData* data = &im.geometry_data[i];
      *data = {&scene, i, false, false, instance.flips_winding};
      const bool identity = instance.world_from_object == Mat4(1.0f);
      im.attach_mesh(im.top, i, scene, mesh, instance.world_from_object, identity, data, options);
    } else {
      RTCScene& prototype = prototype_of[instance.mesh];
      if (!prototype) {
        prototype = im.new_scene(options);
        im.prototypes.push_back(prototype);
        GeometryData* data = &im.geometry_data[scene.instances.size() + instance.mesh];
        *data = {&scene, i, false, false, false};  // object space: the mesh's own winding
        im.attach_mesh(prototype, 0, scene, mesh, Mat4(1.0f), true, data, options);
        rtcCommitScene(prototype);
        im.check("instanced mesh build");
      }
      RTCGeometry geometry = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(geometry, prototype);
      rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &instance.world_from_object[0][0]);
      rtcCommitGeometry(geometry);
      rtcAttachGeometryByID(im.top, geometry, i);
      rtcReleaseGeometry(geometry);
      im.check("instance");
    }
  }
  rtcCommitScene(im.top);
  im.check("scene build");
  im.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Accel::~Accel() = default;
Accel::Accel(Accel&&) noexcept = default;
Accel& Accel::operator=(Accel&&) noexcept = default;

int Accel::native_packet_width() {
  static const int width = [] {
    RTCDevice device = rtcNewDevice("verbose=0");
    const bool native16 = device && rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
    if (device) rtcReleaseDevice(device);
    return native16 ? 16 : 8;
  }();
  return width;
}

namespace {

QueryContext make_context(bool cull) {
  QueryContext context;
  rtcInitIntersectContext(&context.embree);
  context.embree.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  context.cull_back_faces = cull;
  return context;
}

}  // namespace

void Accel::intersect(RayPacket<16>& packet, const LaneMask<16>& active, bool primary) const {
  QueryContext context = make_context(primary);
  rtcIntersect16(active.lanes, impl_->top, &context.embree, reinterpret_cast<RTCRayHit16*>(&packet));
}

void Accel::intersect(RayPacket<8>& packet, const LaneMask<8>& active, bool primary) const {
  QueryContext context = make_context(primary);
  rtcIntersect8(active.lanes, impl_->top, &context.embree, reinterpret_cast<RTCRayHit8*>(&packet));
}

void Accel::occluded(RayPacket<16>& packet, const LaneMask<16>& active) const {
  QueryContext context = make_context(false);
  rtcOccluded16(active.lanes, impl_->top, &context.embree, reinterpret_cast<RTCRay16*>(&packet));
}

void Accel::occluded(RayPacket<8>& packet, const LaneMask<8>& active) const {
  QueryContext context = make_context(false);
  rtcOccluded8(active.lanes, impl_->top, &context.embree, reinterpret_cast<RTCRay8*>(&packet));
}

namespace {

RTCRayHit single_ray(const Ray& ray) {
  RTCRayHit rh{};
  rh.ray.org_x = ray.origin.x, rh.ray.org_y = ray.origin.y, rh.ray.org_z = ray.origin.z;
  rh.ray.dir_x = ray.direction.x, rh.ray.dir_y = ray.direction.y, rh.ray.dir_z = ray.direction.z;
  rh.ray.tnear = ray.tnear;
  rh.ray.tfar = ray.tfar;
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

float Accel::intersect(const Ray& ray, HitRef* hit) const {
  RTCRayHit rh = single_ray(ray);
  QueryContext context = make_context(false);
  rtcIntersect1(impl_->top, &context.embree, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return kInfinity;
  if (hit) *hit = {instance_of(rh.hit.geomID, rh.hit.instID[0]), rh.hit.primID, Vec2(rh.hit.u, rh.hit.v)};
  return rh.ray.tfar;
}

bool Accel::occluded(const Ray& ray) const {
  RTCRayHit rh = single_ray(ray);
  QueryContext context = make_context(false);
  rtcOccluded1(impl_->top, &context.embree, &rh.ray);
  return rh.ray.tfar < 0.0f;
}

uint32_t Accel::instance_of(uint32_t geom_id, uint32_t inst_id) const {
  // Inside an Embree instance, instID names the top-level geometry; otherwise geomID does.
  const uint32_t top_id = inst_id != RTC_INVALID_GEOMETRY_ID ? inst_id : geom_id;
  return top_id < impl_->instance_count ? top_id : kNoId;
}

namespace {

template <int W>
void map_instances(const RayPacket<W>& packet, const LaneMask<W>& active, uint32_t instance_count, uint32_t* instance) {
  for (int lane = 0; lane < W; ++lane) {
    const uint32_t top_id = packet.inst_id[lane] != RTC_INVALID_GEOMETRY_ID ? packet.inst_id[lane] : packet.geom_id[lane];
    const bool hit = active.lanes[lane] && packet.geom_id[lane] != RTC_INVALID_GEOMETRY_ID;
    instance[lane] = hit && top_id < instance_count ? top_id : kNoId;
  }
}

#if PHONGRT_AVX512_KERNELS
// map_instances of a packet of 16 in AVX-512: selects by masks, no branch per lane.
PHONGRT_TARGET_AVX512 void map_instances_avx512(const RayPacket<16>& packet, const LaneMask<16>& active,
                                                uint32_t instance_count, uint32_t* instance) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __m512i inst = _mm512_loadu_si512(packet.inst_id), geom = _mm512_loadu_si512(packet.geom_id);
  const __m512i top = _mm512_mask_mov_epi32(inst, _mm512_cmpeq_epi32_mask(inst, invalid), geom);
  const __mmask16 on = _mm512_cmpneq_epi32_mask(_mm512_loadu_si512(active.lanes), _mm512_setzero_si512());
  const __mmask16 hit = _mm512_mask_cmpneq_epi32_mask(on, geom, invalid) &
                        _mm512_cmplt_epu32_mask(top, _mm512_set1_epi32(static_cast<int>(instance_count)));
  _mm512_storeu_si512(instance, _mm512_mask_mov_epi32(_mm512_set1_epi32(static_cast<int>(kNoId)), hit, top));
}
#endif

}  // namespace

void Accel::instances_of(const RayPacket<16>& packet, const LaneMask<16>& active, uint32_t* instance) const {
#if PHONGRT_AVX512_KERNELS
  if (best_isa() == Isa::avx512) return map_instances_avx512(packet, active, impl_->instance_count, instance);
#endif
  map_instances(packet, active, impl_->instance_count, instance);
}

void Accel::instances_of(const RayPacket<8>& packet, const LaneMask<8>& active, uint32_t* instance) const {
  map_instances(packet, active, impl_->instance_count, instance);
}

double Accel::build_seconds() const { return impl_->build_seconds; }

int64_t Accel::memory_bytes() const { return impl_->memory.load(std::memory_order_relaxed); }

}  // namespace phongrt
