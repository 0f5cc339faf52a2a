// raster.cpp — triangle setup, clipping and scan conversion into a visibility buffer of PrimaryHits.
#include "phongrt/raster.h"

#include "phongrt/error.h"
#include "phongrt/surface.h"

#include <chrono>
#include <cmath>
#include <cstdint>

namespace phongrt {
namespace {

// Guard band: vertices are clipped to |x|, |y| ≤ 16 in NDC, so snapped coordinates stay below 2^29 and
// edge-function products fit in 64 bits.
constexpr float kGuardBand = 16.0f;
constexpr int64_t kSubpixel = int64_t(1) << kRasterSubpixelBits;

// A vertex in clip space: NDC·w in x and y, camera depth, the w that divides (depth or 1) and its
// barycentric weights with respect to the original triangle.
struct ClipVertex {
  float x, y, depth, w;
  Vec3 bary;
};

ClipVertex lerp(const ClipVertex& a, const ClipVertex& b, float t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.depth + t * (b.depth - a.depth), a.w + t * (b.w - a.w),
          a.bary + t * (b.bary - a.bary)};
}

// Sutherland-Hodgman against one plane, keeping distance(v) ≥ 0.
template <typename Distance>
int clip_polygon(const ClipVertex* in, int count, ClipVertex* out, Distance distance) {
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % count];
    const float da = distance(a), db = distance(b);
    if (da >= 0.0f) out[n++] = a;
    if ((da >= 0.0f) != (db >= 0.0f)) out[n++] = lerp(a, b, da / (da - db));
  }
  return n;
}

struct Target {
  int width, height;
  std::vector<float> depth;
  std::vector<PrimaryHit> hits;
};

// An edge function (b − a) × (p − a) in fixed point, and whether the pixel on the edge belongs to it.
struct Edge {
  int64_t ax, ay, dx, dy;
  bool top_left;
  int64_t at(int64_t px, int64_t py) const { return dx * (py - ay) - dy * (px - ax); }
};

Edge make_edge(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
  Edge e{ax, ay, bx - ax, by - ay, false};
  // For triangles with positive area (interior where every edge function > 0, y pointing down):
  // a top edge is horizontal with the interior below (dx > 0), a left edge goes up (dy < 0).
  e.top_left = (e.dy == 0 && e.dx > 0) || e.dy < 0;
  return e;
}

void draw_triangle(const Scene& scene, uint32_t instance, uint32_t primitive, const ClipVertex v[3], Target& target) {
  const float half_w = 0.5f * target.width, half_h = 0.5f * target.height;
  float sx[3], sy[3];
  int64_t fx[3], fy[3];
  for (int i = 0; i < 3; ++i) {
    sx[i] = (v[i].x / v[i].w + 1.0f) * half_w;
    sy[i] = (1.0f - v[i].y / v[i].w) * half_h;
    fx[i] = static_cast<int64_t>(std::llround(static_cast<double>(sx[i]) * kSubpixel));
    fy[i] = static_cast<int64_t>(std::llround(static_cast<double>(sy[i]) * kSubpixel));
  }
  // Orient positively (every edge function positive inside); a zero-area triangle covers nothing.
  int order[3] = {0, 1, 2};
  const int64_t area = (fx[1] - fx[0]) * (fy[2] - fy[0]) - (fy[1] - fy[0]) * (fx[2] - fx[0]);
  if (area == 0) return;
  if (area < 0) std::swap(order[1], order[2]);
  const int a = order[0], b = order[1], c = order[2];
  const Edge edges[3] = {make_edge(fx[b], fy[b], fx[c], fy[c]), make_edge(fx[c], fy[c], fx[a], fy[a]),
                         make_edge(fx[a], fy[a], fx[b], fy[b])};  // edge i is opposite vertex order[i]
  // Bounding box of pixel centres inside the image.
  const auto pixel_range = [](int64_t lo, int64_t hi, int size, int& first, int& last) {
    first = static_cast<int>(std::max<int64_t>(0, (lo - kSubpixel / 2 + kSubpixel - 1) >> kRasterSubpixelBits));
    last = static_cast<int>(std::min<int64_t>(size - 1, (hi - kSubpixel / 2) >> kRasterSubpixelBits));
  };
  int x0, x1, y0, y1;
  pixel_range(std::min({fx[0], fx[1], fx[2]}), std::max({fx[0], fx[1], fx[2]}), target.width, x0, x1);
  pixel_range(std::min({fy[0], fy[1], fy[2]}), std::max({fy[0], fy[1], fy[2]}), target.height, y0, y1);
  if (x0 > x1 || y0 > y1) return;

  const Material& material = scene.materials[mesh_of(scene, instance).material];
  const bool alpha_test = material.alpha_mode == AlphaMode::mask;
  // Screen-space barycentrics from the unsnapped positions (the same point the pixel's ray hits).
  const float inv_area = 1.0f / ((sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]));
  for (int y = y0; y <= y1; ++y) {
    const int64_t py = static_cast<int64_t>(y) * kSubpixel + kSubpixel / 2;
    const float cy = static_cast<float>(y) + 0.5f;
    for (int x = x0; x <= x1; ++x) {
      const int64_t px = static_cast<int64_t>(x) * kSubpixel + kSubpixel / 2;
      bool inside = true;
      for (const Edge& e : edges) {
        const int64_t value = e.at(px, py);
        inside = inside && (value > 0 || (value == 0 && e.top_left));
      }
      if (!inside) continue;
      const float cx = static_cast<float>(x) + 0.5f;
      // λ_i: the sub-triangle areas opposite each vertex, then perspective correction by 1/w.
      float lambda[3];
      lambda[0] = ((sx[1] - cx) * (sy[2] - cy) - (sy[1] - cy) * (sx[2] - cx)) * inv_area;
      lambda[1] = ((sx[2] - cx) * (sy[0] - cy) - (sy[2] - cy) * (sx[0] - cx)) * inv_area;
      lambda[2] = 1.0f - lambda[0] - lambda[1];
      float weight_sum = 0.0f;
      float weight[3];
      for (int i = 0; i < 3; ++i) {
        weight[i] = std::max(lambda[i], 0.0f) / v[i].w;
        weight_sum += weight[i];
      }
      if (!(weight_sum > 0.0f)) continue;
      const float inv = 1.0f / weight_sum;
      const float depth = (weight[0] * v[0].depth + weight[1] * v[1].depth + weight[2] * v[2].depth) * inv;
      const size_t p = static_cast<size_t>(y) * target.width + x;
      if (!(depth < target.depth[p])) continue;
      const Vec3 bary = (weight[0] * v[0].bary + weight[1] * v[1].bary + weight[2] * v[2].bary) * inv;
      if (alpha_test && surface_alpha(scene, scene.instances[instance], primitive, Vec2(bary.y, bary.z)) <
                            material.alpha_cutoff) {
        continue;
      }
      target.depth[p] = depth;
      target.hits[p] = {instance, primitive, bary.y, bary.z, depth};
    }
  }
}

}  // namespace

PrimaryHits rasterize_primary_hits(const Scene& scene, const Camera& camera, int width, int height,
                                   bool cull_single_sided) {
  RenderOptions check;
  check.width = width;
  check.height = height;
  validate_render_options(check);
  const CameraRays cam = prepare_camera(camera, width, height);
  const bool perspective = cam.projection == Projection::perspective;
  const Vec3 right_axis = cam.right / glm::dot(cam.right, cam.right);  // dot(d, ·) = x in units of the half-width
  const Vec3 up_axis = cam.up / glm::dot(cam.up, cam.up);

  Target target{width, height, std::vector<float>(static_cast<size_t>(width) * height, kInfinity),
                std::vector<PrimaryHit>(static_cast<size_t>(width) * height)};
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& instance = scene.instances[i];
    const Mesh& mesh = scene.meshes[instance.mesh];
    const bool cull = cull_single_sided && !scene.materials[mesh.material].double_sided;
    for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
      Vec3 p[3];
      for (int k = 0; k < 3; ++k) {
        const Vec3 object = mesh.positions[mesh.indices[3 * t + k]];
        p[k] = instance.identity ? object : transform_point(instance.world_from_object, object);
      }
      // Facing exactly as the ray tracer decides it: the front side's normal against the view ray.
      if (cull) {
        Vec3 face = glm::cross(p[1] - p[0], p[2] - p[0]);
        if (instance.flips_winding) face = -face;
        const Vec3 view = perspective ? p[0] - cam.origin : cam.forward;
        if (glm::dot(face, view) > 0.0f) continue;
      }
      ClipVertex poly[9], scratch[9];
      for (int k = 0; k < 3; ++k) {
        const Vec3 d = p[k] - cam.origin;
        const float depth = glm::dot(d, cam.forward);
        poly[k] = {glm::dot(d, right_axis), glm::dot(d, up_axis), depth, perspective ? depth : 1.0f,
                   Vec3(k == 0, k == 1, k == 2)};
      }
      // Clip: near and far planes along the view axis, then the guard band.
      int n = clip_polygon(poly, 3, scratch, [&](const ClipVertex& c) { return c.depth - cam.znear; });
      if (cam.zfar < kInfinity) n = clip_polygon(scratch, n, poly, [&](const ClipVertex& c) { return cam.zfar - c.depth; });
      else std::copy(scratch, scratch + n, poly);
      n = clip_polygon(poly, n, scratch, [](const ClipVertex& c) { return kGuardBand * c.w - c.x; });
      n = clip_polygon(scratch, n, poly, [](const ClipVertex& c) { return kGuardBand * c.w + c.x; });
      n = clip_polygon(poly, n, scratch, [](const ClipVertex& c) { return kGuardBand * c.w - c.y; });
      n = clip_polygon(scratch, n, poly, [](const ClipVertex& c) { return kGuardBand * c.w + c.y; });
      for (int k = 1; k + 1 < n; ++k) {
        const ClipVertex fan[3] = {poly[0], poly[k], poly[k + 1]};
        draw_triangle(scene, i, t, fan, target);
      }
    }
  }
  PrimaryHits hits;
  hits.width = width;
  hits.height = height;
  hits.spp = 1;
  hits.hits = std::move(target.hits);
  return hits;
}

Film rasterize(const Scene& scene, const Camera& camera, const RenderOptions& options, bool cull_single_sided,
               RenderStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  RenderOptions shading = options;
  shading.spp = 1;
  shading.shading.shadows = false;
  shading.shading.ao_samples = 0;
  const PrimaryHits hits = rasterize_primary_hits(scene, camera, options.width, options.height, cull_single_sided);
  Film film;
  render_hits(scene, nullptr, camera, shading, hits, film, stats);
  if (stats) stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return film;
}

}  // namespace phongrt
