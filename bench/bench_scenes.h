// bench_scenes.h — procedural benchmark scenes of a chosen size: a tessellated terrain, a field of
// icospheres, and an enclosed hall with pillars (architectural depth complexity); and scene files made into
// benchmark scenes (the real models).
#pragma once

#include "phongrt/scene.h"

#include <cstddef>
#include <string>

namespace phongrt::bench {

/// A rolling heightfield of about `triangles` triangles (smooth normals), a sun, a camera looking over it.
Scene make_terrain(size_t triangles);

/// A grid of separately stored icospheres (no instancing) on a ground plane, about `triangles` in all.
Scene make_sphere_field(size_t triangles);

/// A closed hall (floor, ceiling, walls) with a grid of tessellated pillars, a point light under the
/// ceiling, the camera inside: most rays hit something near, shadows are long.
Scene make_pillared_hall(size_t triangles);

/// Builds a benchmark scene by name: "terrain", "spheres" or "hall", with a triangle budget.
Scene make_bench_scene(const std::string& kind, size_t triangles);

/// A triangle count as the benches take it: 1000, 300k, 1M, 2.5M. Throws Error naming `option` otherwise.
size_t parse_triangle_count(const std::string& text, const std::string& option);

/// A scene file (glTF, OBJ or JSON, as `phongrt render` loads it) made into a benchmark scene: its first camera, or
/// one framing the whole scene at 16:9; its lights replaced by the headlight of that camera, so that it is lit by
/// one directional light like the procedural scenes and the ceiling casts the same shadow rays.
Scene make_file_scene(const std::string& path);

/// make_bench_scene from "KIND:COUNT" (e.g. hall:300k), or make_file_scene from "file:PATH"; errors name `option`.
Scene make_bench_scene(const std::string& spec, const std::string& option);

}  // namespace phongrt::bench
