// phongrt/camera.h — perspective and orthographic cameras with glTF/OpenGL conventions (DESIGN.md §2):
// the camera looks down its −Z with +Y up; pixel (x, y) has row 0 at the top and its centre at (x+½, y+½).
#pragma once

#include "phongrt/math.h"

#include <optional>
#include <string>

namespace phongrt {

enum class Projection { perspective, orthographic };

struct Camera {
  std::string name;
  Projection projection = Projection::perspective;
  Mat4 world_from_camera{1.0f};     ///< rigid: rotation and translation (scale is removed)
  float yfov_radians = 0.8f;        ///< perspective: full vertical field of view
  std::optional<float> aspect;      ///< width/height fixed by the file; unset: the image's
  float xmag = 1.0f, ymag = 1.0f;   ///< orthographic: half-extents of the view
  float znear = 0.0f;               ///< primary rays start at this plane along the view axis
  float zfar = kInfinity;           ///< ... and end at this one
};

/// A camera at `eye` looking at `target`, with `up` roughly up.
Camera look_at(Vec3 eye, Vec3 target, Vec3 up, float yfov_radians);

/// Removes scale and shear from a camera's world transform (Gram-Schmidt on its axes), keeping −Z.
Mat4 rigid_camera_transform(const Mat4& world_from_camera);

/// A ray. `direction` need not be unit length: primary rays have camera-space z = −1, so that
/// t is the camera-space depth and the znear plane is exactly at t = znear.
struct Ray {
  Vec3 origin{0.0f};
  Vec3 direction{0.0f, 0.0f, -1.0f};
  float tnear = 0.0f;
  float tfar = kInfinity;
};

/// A camera prepared for one image size: everything generate_ray needs, computed once.
struct CameraRays {
  Projection projection = Projection::perspective;
  Vec3 origin{0.0f};
  Vec3 forward{0.0f, 0.0f, -1.0f};  ///< world −Z of the camera (unit)
  Vec3 right{1.0f, 0.0f, 0.0f};     ///< world +X scaled to the half-width of the image plane at z = −1
  Vec3 up{0.0f, 1.0f, 0.0f};        ///< world +Y scaled to the half-height
  float width = 1.0f, height = 1.0f;  ///< image size in pixels
  float znear = 0.0f, zfar = kInfinity;
};

/// Prepares `camera` for a width × height image (aspect = width/height unless the camera fixes it).
CameraRays prepare_camera(const Camera& camera, int width, int height);

/// The primary rays through `lanes` (≤ kMaxLanes) film positions in pixels, by component: origin[c][lane],
/// direction[c][lane]. (x + ½, y + ½) is pixel (x, y)'s centre, with NDC xn = 2·film.x/W − 1, yn = 1 − 2·film.y/H
/// (computed as (2x − W)/W so that the centre of an odd-sized image is exactly 0). The render loop's packets call
/// it for all their lanes; generate_ray is its one-lane case.
inline void generate_rays(const CameraRays& cam, int lanes, const float* film_x, const float* film_y,
                          float* const origin[3], float* const direction[3]) {
  float xn[kMaxLanes], yn[kMaxLanes];
  const float width = cam.width, height = cam.height;
  PHONGRT_LANE_LOOP
  for (int lane = 0; lane < lanes; ++lane) {
    xn[lane] = (2.0f * film_x[lane] - width) / width;
    yn[lane] = (height - 2.0f * film_y[lane]) / height;
  }
  const bool perspective = cam.projection == Projection::perspective;
  for (int c = 0; c < 3; ++c) {
    const float o = cam.origin[c], f = cam.forward[c], r = cam.right[c], u = cam.up[c];
    float* to_origin = origin[c];
    float* to_direction = direction[c];
    PHONGRT_LANE_LOOP
    for (int lane = 0; lane < lanes; ++lane) {
      to_origin[lane] = perspective ? o : o + xn[lane] * r + yn[lane] * u;
      to_direction[lane] = perspective ? f + xn[lane] * r + yn[lane] * u : f;
    }
  }
}

/// The primary ray through film position `film` in pixels (generate_rays of one lane).
inline Ray generate_ray(const CameraRays& cam, Vec2 film) {
  Ray ray;
  float* const origin[3] = {&ray.origin.x, &ray.origin.y, &ray.origin.z};
  float* const direction[3] = {&ray.direction.x, &ray.direction.y, &ray.direction.z};
  generate_rays(cam, 1, &film.x, &film.y, origin, direction);
  ray.tnear = cam.znear;
  ray.tfar = cam.zfar;
  return ray;
}

/// The viewer as shading sees it: V points from a surface point towards the eye.
struct Viewer {
  Vec3 eye{0.0f};
  Vec3 forward{0.0f, 0.0f, -1.0f};
  bool orthographic = false;

  Vec3 to_viewer(Vec3 point) const {
    return orthographic ? -forward : safe_normalize(eye - point, -forward);
  }
};

inline Viewer viewer_of(const CameraRays& cam) {
  return {cam.origin, cam.forward, cam.projection == Projection::orthographic};
}

}  // namespace phongrt
