// Rendered images against values derived by hand: a head-on lit sphere, a plane under an occluder,
// the Phong-vs-Gouraud highlight, flat shading's one colour per triangle, depth at pixel centres,
// no shadow acne far from the origin, and determinism across thread counts.
#include "phongrt/default_scene.h"
#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/shapes.h"
#include "phongrt/error.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <map>
#include <set>
#include <utility>

namespace phongrt {
namespace {

using test::pixel;

RenderOptions small_options(int w, int h) {
  RenderOptions options;
  options.width = w;
  options.height = h;
  return options;
}

// The tile kernel writes a tile's rows as whole cache lines only where each layer starts on one (16-pixel rows:
// 256 bytes of beauty, 64 of a float layer); a film's copies keep that, as do the films render() makes.
TEST(Film, EveryLayerStartsOnACacheLine) {
  const auto check = [](const Film& film, const char* which) {
    const auto aligned = [](const auto& layer) { return reinterpret_cast<uintptr_t>(layer.data()) % 64 == 0; };
    EXPECT_TRUE(aligned(film.beauty)) << which;
    for (const auto* layer : {&film.ambient, &film.emission, &film.normal, &film.position, &film.albedo,
                              &film.light_diffuse, &film.light_specular}) {
      EXPECT_TRUE(aligned(*layer)) << which;
    }
    for (const auto* layer : {&film.depth, &film.light_visibility}) EXPECT_TRUE(aligned(*layer)) << which;
    for (const auto* layer : {&film.object_id, &film.primitive_id, &film.material_id, &film.light_occluder}) {
      EXPECT_TRUE(aligned(*layer)) << which;
    }
  };
  const Film made = make_film(37, 5, AovSet::all(), 2);  // odd sizes: no layer's byte count is a multiple of 64
  check(made, "make_film");
  const Film copy = made;
  check(copy, "a copy");
  RenderOptions options = small_options(19, 7);
  options.aovs = AovSet::all();
  const Scene scene = make_default_scene();
  check(test::render_scene(scene, scene.cameras[0], options), "render");
}

// By hand: beauty RGBA 16 bytes; ambient, emission, N, P and albedo 12 each; Z and three ids 4 each; a light's
// diffuse and specular 12 each, visibility and occluder 4 each. The --max-memory estimates rest on this count.
TEST(Film, PixelBytesCountEveryLayer) {
  EXPECT_EQ(film_pixel_bytes(AovSet{}, 3), 16u);  // beauty only: no per-light layer, whatever the lights
  EXPECT_EQ(film_pixel_bytes(AovSet::all(), 0), 16u + 5 * 12 + 4 * 4);
  EXPECT_EQ(film_pixel_bytes(AovSet::all(), 1), 16u + 5 * 12 + 4 * 4 + 32);
  EXPECT_EQ(film_pixel_bytes(AovSet::all(), 3), 16u + 5 * 12 + 4 * 4 + 3 * 32);
  AovSet visibility;
  visibility.add(Aov::light_visibility);
  EXPECT_EQ(film_pixel_bytes(visibility, 2), 16u + 2 * 4);
  EXPECT_EQ(film_pixel_bytes(AovSet::all(), size_t{1} << 32), 92u + (uint64_t{32} << 32));  // counted, not allocated
}

TEST(Render, SphereLitHeadOnMatchesTheModelAtTheCentrePixel) {
  // A vertex of the icosphere faces the camera exactly; the light comes from the camera's direction.
  Scene scene;
  scene.ambient = Color(0.1f);
  const Color kd(0.2f, 0.4f, 0.6f);
  scene.materials.push_back(test::plain_material(kd, Color(0.2f), 16));
  Mesh sphere = make_icosphere(3, 1.0f);
  const Mat3 pose = rotation_between(glm::normalize(sphere.positions[0]), Vec3(0, 0, 1));
  add_mesh_object(scene, std::move(sphere), Mat4(pose), "sphere");
  scene.lights.push_back(test::directional_light(Vec3(0, 0, -1)));
  const Camera camera = look_at(Vec3(0, 0, 5), Vec3(0), Vec3(0, 1, 0), glm::radians(30.0f));

  const Film film = test::render_scene(scene, camera, small_options(63, 63));
  // N = L = V = +Z at the vertex: ka·ia + kd·(N·L) + ks·(N·H)^n = 0.1·kd + kd + 0.2.
  const Color expected = 0.1f * kd + kd + Color(0.2f);
  const Color got = pixel(film, 31, 31);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(got[c], expected[c], 1.0f / 255.0f);
    EXPECT_NEAR(std::round(display_encode(got[c], {}) * 255), std::round(srgb_encode(expected[c]) * 255), 1.0f);
  }
}

// A floating slab over a plane, lit by a directional light at 45°, seen straight down (orthographic).
struct ShadowSetup {
  Scene scene;
  Camera camera;
  float kd = 0.5f;
  ShadowSetup() {
    scene.ambient = Color(0.1f);
    scene.materials.push_back(test::plain_material(Color(kd)));
    scene.materials.push_back(test::plain_material(Color(0.9f, 0.2f, 0.1f)));
    add_mesh_object(scene, make_plane(20, 20, 4), Mat4(1.0f), "ground");
    Mesh slab = make_box(Vec3(1.0f, 0.2f, 1.0f));
    slab.material = 1;
    add_mesh_object(scene, std::move(slab), glm::translate(Mat4(1.0f), Vec3(0, 2, 0)), "slab");
    scene.lights.push_back(test::directional_light(Vec3(1, -1, 0)));
    camera = test::ortho_camera(Vec3(0, 10, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 5, 5);
  }
};

TEST(Render, PlaneUnderAnOccluderShowsAmbientInShadowAndLambertInLight) {
  ShadowSetup setup;
  const RenderOptions options = small_options(100, 100);
  const Film film = test::render_scene(setup.scene, setup.camera, options);
  const CameraRays rays = prepare_camera(setup.camera, options.width, options.height);
  // Light travels along (1, −1, 0)/√2: N·L = cos 45°. The slab (y from 1.9 to 2.1, x and z in ±0.5)
  // casts its shadow on x ∈ [1.4, 2.6], z ∈ [−0.5, 0.5].
  const float shadowed = setup.kd * 0.1f;
  const float lit = shadowed + setup.kd * std::cos(glm::radians(45.0f));
  int in_shadow = 0, in_light = 0;
  for (int y = 0; y < options.height; ++y) {
    for (int x = 0; x < options.width; ++x) {
      const Vec3 at = generate_ray(rays, Vec2(x + 0.5f, y + 0.5f)).origin;
      const float value = pixel(film, x, y).r;
      if (at.x > 1.55f && at.x < 2.45f && std::abs(at.z) < 0.4f) {
        EXPECT_NEAR(value, shadowed, 1e-5f) << "pixel " << x << "," << y;
        ++in_shadow;
      } else if ((at.x > 2.75f || at.x < -0.65f || std::abs(at.z) > 0.65f)) {
        EXPECT_NEAR(value, lit, 1e-5f) << "pixel " << x << "," << y;
        ++in_light;
      }
    }
  }
  EXPECT_GT(in_shadow, 50);
  EXPECT_GT(in_light, 5000);
}

TEST(Render, AnOrthographicViewSeesOneSpecularValueAcrossAPlaneUnderTheSun) {
  // Every view ray of an orthographic camera runs along its forward axis, so V = +y at every point of the ground;
  // with a directional light L is the same everywhere too, and Blinn-Phong's N·H = cos 22.5° (L at 45° from N, H
  // halfway to V) at every pixel. Viewed from the eye instead (a perspective's V), the image's corners would be
  // 2.5 m off the axis under an eye 10 m up, and their (N·H)^32 would be 0.11 to 2.6 times this value.
  Scene scene;
  scene.ambient = Color(0.0f);
  scene.materials.push_back(test::plain_material(Color(0.0f), Color(1.0f), 32));
  add_mesh_object(scene, make_plane(20, 20, 4), Mat4(1.0f), "ground");
  scene.lights.push_back(test::directional_light(Vec3(1, -1, 0)));
  const Camera camera = test::ortho_camera(Vec3(0, 10, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 2.5f, 2.5f);
  const RenderOptions options = small_options(48, 48);
  const Film film = test::render_scene(scene, camera, options);
  const float expected = std::pow(std::cos(glm::radians(22.5f)), 32.0f);
  for (int y = 0; y < options.height; ++y) {
    for (int x = 0; x < options.width; ++x) {
      const Color got = pixel(film, x, y);
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[c], expected, 1e-4f * expected) << "pixel " << x << "," << y;
    }
  }
}

TEST(Render, PhongDrawsTheHighlightInsideACoarseTriangleThatGouraudLoses) {
  // An 80-triangle icosphere, posed so the point mirroring the light into the eye is a face centre.
  Scene scene;
  scene.ambient = Color(0.0f);
  scene.materials.push_back(test::plain_material(Color(0.0f), Color(1.0f), 100));
  const Vec3 eye(0, 0, 4), light_position(0.6f, 0.4f, 4.0f);
  Mesh sphere = make_icosphere(1, 1.0f);
  const Vec3 highlight = sphere_highlight_normal(Vec3(0), 1.0f, light_position, eye);
  add_mesh_object(scene, sphere, Mat4(face_centre_rotation(sphere, highlight)), "sphere");
  scene.lights.push_back(test::point_light(light_position));
  const Camera camera = look_at(eye, Vec3(0), Vec3(0, 1, 0), glm::radians(30.0f));
  RenderOptions options = small_options(201, 201);
  options.shading.shadows = false;

  const auto peak = [&](ShadingMode mode) {
    options.shading.mode = mode;
    const Film film = test::render_scene(scene, camera, options);
    float best = 0.0f;
    for (const Vec4& p : film.beauty) best = std::max(best, p.r);
    return best;
  };
  // Analytic peak: somewhere in the face the interpolated normal equals H, so ks·1^n = 1.
  const float phong_peak = peak(ShadingMode::phong);
  const float gouraud_peak = peak(ShadingMode::gouraud);
  EXPECT_NEAR(phong_peak, 1.0f, 0.05f);
  // The vertices are ~20° from H: cos(20°)^100 ≈ 0.002 each, so Gouraud shows almost nothing
  // (measured: gouraud/phong ≈ 0.01).
  EXPECT_LT(gouraud_peak, 0.05f * phong_peak);
  EXPECT_GT(gouraud_peak, 0.0f);
}

TEST(Render, FlatShadingGivesOneColourPerVisibleTriangle) {
  Scene scene;
  scene.ambient = Color(0.05f);
  scene.materials.push_back(test::plain_material(Color(0.7f, 0.5f, 0.3f), Color(0.3f), 20));
  add_mesh_object(scene, make_icosphere(1, 1.0f), Mat4(1.0f), "sphere");
  scene.lights.push_back(test::point_light(Vec3(2.1f, 3.3f, 4.7f)));
  const Camera camera = look_at(Vec3(0.3f, 0.5f, 4.0f), Vec3(0), Vec3(0, 1, 0), glm::radians(35.0f));
  RenderOptions options = small_options(160, 160);
  options.shading.mode = ShadingMode::flat;
  options.aovs.add(Aov::primitive_id);
  const Film film = test::render_scene(scene, camera, options);

  std::map<uint32_t, std::set<std::array<float, 3>>> colours_of_triangle;
  for (size_t p = 0; p < film.pixel_count(); ++p) {
    if (film.primitive_id[p] == kNoId) continue;
    colours_of_triangle[film.primitive_id[p]].insert({film.beauty[p].r, film.beauty[p].g, film.beauty[p].b});
  }
  // About half of the 80 faces face the camera; each shows exactly one colour.
  EXPECT_GE(colours_of_triangle.size(), 30u);
  EXPECT_LE(colours_of_triangle.size(), 50u);
  // Faces turned from the light all show ambient only (0.05·kd); every lit face has its own colour.
  const std::array<float, 3> unlit = {0.05f * 0.7f, 0.05f * 0.5f, 0.05f * 0.3f};
  std::set<std::array<float, 3>> lit_colours;
  size_t lit_triangles = 0;
  for (const auto& [triangle, set] : colours_of_triangle) {
    ASSERT_EQ(set.size(), 1u) << "triangle " << triangle;
    const std::array<float, 3> c = *set.begin();
    if (std::abs(c[0] - unlit[0]) < 1e-6f && std::abs(c[1] - unlit[1]) < 1e-6f) continue;
    lit_colours.insert(c);
    ++lit_triangles;
  }
  EXPECT_GE(lit_triangles, 20u);
  EXPECT_EQ(lit_colours.size(), lit_triangles);
}

TEST(Render, OneSampleIsExactlyThePixelCentre) {
  // A plane tilted towards the camera: its depth differs across a pixel, so only the centre ray gives
  // the analytic depth of the centre ray.
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  const Mat4 tilt = glm::rotate(glm::translate(Mat4(1.0f), Vec3(0, 0, -5)), glm::radians(60.0f), Vec3(1, 0, 0));
  add_mesh_object(scene, make_plane(40, 40, 1), tilt, "plane");
  const Camera camera = look_at(Vec3(0), Vec3(0, 0, -1), Vec3(0, 1, 0), glm::radians(45.0f));
  RenderOptions options = small_options(31, 17);
  options.aovs.add(Aov::depth);
  const Film film = test::render_scene(scene, camera, options);
  const CameraRays rays = prepare_camera(camera, options.width, options.height);
  const Vec3 n = glm::normalize(Mat3(tilt) * Vec3(0, 1, 0)), p0 = Vec3(tilt[3]);
  for (int y = 0; y < options.height; y += 4) {
    for (int x = 0; x < options.width; x += 5) {
      const Ray ray = generate_ray(rays, Vec2(x + 0.5f, y + 0.5f));
      const float t = glm::dot(p0 - ray.origin, n) / glm::dot(ray.direction, n);  // z = −1 camera space: t = depth
      EXPECT_NEAR(film.depth[film.index(x, y)], t, 1e-4f * t);
    }
  }
}

TEST(Render, NoShadowAcneFarFromTheOrigin) {
  // A lone plane 1e4 units away, lit at a grazing 20°: any pixel darker than the lit value is acne.
  for (const Vec3 offset : {Vec3(1e4f, 0, 1e4f), Vec3(0, 1e4f, 0), Vec3(-7e3f, -1e4f, 3e3f)}) {
    Scene scene;
    scene.ambient = Color(0.1f);
    scene.materials.push_back(test::plain_material(Color(0.5f)));
    add_mesh_object(scene, make_plane(40, 40, 8), glm::translate(Mat4(1.0f), offset), "plane");
    const float elevation = glm::radians(20.0f);
    scene.lights.push_back(test::directional_light(Vec3(std::cos(elevation), -std::sin(elevation), 0.3f)));
    const Vec3 light_dir = glm::normalize(Vec3(std::cos(elevation), -std::sin(elevation), 0.3f));
    const Camera camera = look_at(offset + Vec3(0, 6, 8), offset, Vec3(0, 1, 0), glm::radians(50.0f));
    RenderOptions options = small_options(120, 80);
    const Film film = test::render_scene(scene, camera, options);
    const float lit = 0.5f * 0.1f + 0.5f * -light_dir.y;
    int plane_pixels = 0;
    for (const Vec4& p : film.beauty) {
      if (p.a == 0.0f) continue;
      ++plane_pixels;
      EXPECT_NEAR(p.r, lit, 1e-4f);
    }
    EXPECT_GT(plane_pixels, 5000);
  }
}

TEST(Render, ImagesAreBitIdenticalForAnyThreadCount) {
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options = small_options(150, 90);
  options.spp = 4;
  options.aovs = AovSet::all();
  options.threads = 1;
  const Film one = render(scene, accel, scene.cameras[0], options);
  options.threads = 2;
  options.tile_size = 8;  // a different schedule, too
  const Film two = render(scene, accel, scene.cameras[0], options);
  ASSERT_EQ(one.beauty.size(), two.beauty.size());
  EXPECT_EQ(std::memcmp(one.beauty.data(), two.beauty.data(), one.beauty.size() * sizeof(Vec4)), 0);
  EXPECT_EQ(one.light_visibility, two.light_visibility);
  EXPECT_EQ(one.object_id, two.object_id);
}

TEST(Render, TilesWrittenStraightToTheFilmMatchTilesAveragedFromSums) {
  // At one sample per pixel a tile made of whole blocks of pixels (4×4 for packets of 16, 4×2 for 8) writes its
  // samples straight into the film (with AOVs, a block row at a time, streamed out of a stage); any other tile adds
  // them to its sums and averages those into the film. Every layer must get the same bits either way. Tiles of 16
  // at 96×64 are all written straight, each row of a layer in whole cache lines; at 98×66 the film's rows start
  // inside a line, and the tiles at the right and bottom edges (2 pixels wide or tall) take the sums; tiles of 12
  // start inside a line in every layer; tiles of 64 (the default) at 96×64 are a 64×64 and a 32×64 one; tiles of
  // 13 never divide into blocks.
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  for (const int packet_width : {8, 16}) {
    for (const auto& [w, h] : {std::pair{96, 64}, std::pair{98, 66}}) {
      RenderOptions options = small_options(w, h);
      options.aovs = AovSet::all();
      options.packet_width = packet_width;
      options.tile_size = 13;
      const Film summed = render(scene, accel, scene.cameras[0], options);
      for (const int tile : {16, 12, 64}) {
        options.tile_size = tile;
        const Film straight = render(scene, accel, scene.cameras[0], options);
        EXPECT_EQ(test::first_difference(straight, summed), "")
            << "packets of " << packet_width << ", " << w << "x" << h << ", tiles of " << tile;
      }
      options.tile_size = 16;
      const Film straight = render(scene, accel, scene.cameras[0], options);
      // What the comparison covers: sky and surfaces, and shadows cast by other objects.
      const auto sky = std::count_if(straight.beauty.begin(), straight.beauty.end(), [](Vec4 p) { return p.a == 0.0f; });
      EXPECT_GT(sky, 0);
      EXPECT_LT(sky, static_cast<long>(straight.beauty.size()));
      size_t cast = 0;
      for (size_t p = 0; p < straight.light_occluder.size(); ++p) {
        const uint32_t own = straight.object_id[p % straight.pixel_count()];
        cast += straight.light_occluder[p] != kNoId && straight.light_occluder[p] != own;
      }
      EXPECT_GT(cast, 0u);
    }
  }
}

TEST(Render, PositionsSharedWithEmbreeOrCopiedGiveTheSameImage) {
  // The default scene is baked: every mesh leaves room for Embree's 16-byte load, so Embree reads the
  // positions in place. Without that room, Accel copies them: the same BVH input, the same image.
  const Scene shared = make_default_scene();
  for (const Mesh& mesh : shared.meshes) EXPECT_TRUE(has_embree_padding(mesh)) << mesh.name;
  Scene copied = shared;
  for (Mesh& mesh : copied.meshes) {
    mesh.positions = std::vector<Vec3>(mesh.positions.begin(), mesh.positions.end());  // exact capacity
  }
  ASSERT_FALSE(has_embree_padding(copied.meshes[0]));
  RenderOptions options = small_options(120, 68);
  options.spp = 2;
  options.aovs = AovSet::all();
  const Accel shared_accel(shared), copied_accel(copied);
  const Film a = render(shared, shared_accel, shared.cameras[0], options);
  const Film b = render(copied, copied_accel, copied.cameras[0], options);
  ASSERT_EQ(a.beauty.size(), b.beauty.size());
  EXPECT_EQ(std::memcmp(a.beauty.data(), b.beauty.data(), a.beauty.size() * sizeof(Vec4)), 0);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.primitive_id, b.primitive_id);
}

TEST(Render, BakingMovesLargeArraysWithTheirValuesAndPadding) {
  // bake_single_instances moves arrays of 4 MiB or more to huge pages: a 700×700 plane's 491k positions (5.9 MB),
  // normals, uvs and 2.9M indices must come out with the same values, and the positions with room for Embree's
  // 16-byte load. Baking an identity instance changes nothing else.
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  add_mesh_object(scene, make_plane(10.0f, 10.0f, 700), Mat4(1.0f), "plane");
  const Mesh before = scene.meshes[0];
  ASSERT_GE(before.positions.size() * sizeof(Vec3), size_t(4) << 20);
  bake_single_instances(scene);
  const Mesh& after = scene.meshes[0];
  EXPECT_TRUE(has_embree_padding(after));
  EXPECT_EQ(after.positions, before.positions);
  EXPECT_EQ(after.normals, before.normals);
  EXPECT_EQ(after.uvs[0], before.uvs[0]);
  EXPECT_EQ(after.indices, before.indices);
}

// instances_of maps every lane's Embree ids to the scene's instance, for any number of geometries (the accel attaches
// each instance's geometry by the instance's index; earlier forms looked ids up in a table, by a permute or a
// gather): an empty mesh comes first and gets no geometry (so sequential ids would differ from instance indices), two
// instances share a mesh (an Embree instance: inst_id is set), one lane misses and one is inactive.
TEST(Accel, InstancesOfAPacketNameEachLanesInstanceForAnyNumberOfGeometries) {
  for (const int own : {1, 13, 14, 15, 30}) {  // with the two shared instances: 3, 15, 16, 17 and 32 geometries
    Scene scene;
    scene.materials.push_back(test::plain_material(Color(0.5f)));
    add_mesh_object(scene, Mesh{}, Mat4(1.0f), "empty");  // instance 0: no triangles, no geometry
    for (int j = 0; j < own; ++j) {
      add_mesh_object(scene, make_plane(1.0f, 1.0f), glm::translate(Mat4(1.0f), Vec3(2.0f * j, 0.0f, 0.0f)),
                      "quad" + std::to_string(j));
    }
    scene.meshes.push_back(make_plane(1.0f, 1.0f));
    const auto shared = static_cast<uint32_t>(scene.meshes.size() - 1);
    for (int k = 0; k < 2; ++k) {
      scene.objects.push_back("shared" + std::to_string(k));
      scene.instances.push_back(make_instance(shared, static_cast<uint32_t>(scene.objects.size() - 1),
                                              glm::translate(Mat4(1.0f), Vec3(2.0f * (own + k), 0.0f, 0.0f))));
    }
    bake_single_instances(scene);
    const Accel accel(scene);
    const int targets = own + 2;  // instance 1 + j sits at x = 2j
    RayPacket<16> packet;
    LaneMask<16> active;
    uint32_t expected[16];
    for (int lane = 0; lane < 16; ++lane) {
      const int j = (lane * 7) % targets;
      const float x = lane == 5 ? -10.0f : 2.0f * j;  // lane 5 misses
      packet.set_ray(lane, Ray{Vec3(x, 5.0f, 0.1f), Vec3(0.0f, -1.0f, 0.0f), 0.0f, kInfinity});
      active.lanes[lane] = lane == 9 ? 0 : -1;  // lane 9 is inactive
      expected[lane] = lane == 5 || lane == 9 ? kNoId : static_cast<uint32_t>(1 + j);
    }
    accel.intersect(packet, active);
    uint32_t got[16];
    accel.instances_of(packet, active, got);
    for (int lane = 0; lane < 16; ++lane) {
      EXPECT_EQ(got[lane], expected[lane]) << own + 2 << " geometries, lane " << lane;
      if (lane == 5 || lane == 9) continue;
      EXPECT_EQ(got[lane], accel.instance_of(packet.geom_id[lane], packet.inst_id[lane])) << lane;
      // Both kinds of id were looked up: the baked quads' geometry ids, the shared mesh's instance ids.
      const bool instanced = (lane * 7) % targets >= own;
      EXPECT_EQ(packet.inst_id[lane] != kNoId, instanced) << own + 2 << " geometries, lane " << lane;
    }
  }
}

TEST(Render, PacketWidthsGiveTheSameImage) {
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options = small_options(97, 61);
  options.spp = 2;
  options.packet_width = 8;
  const Film eight = render(scene, accel, scene.cameras[0], options);
  options.packet_width = 16;
  const Film sixteen = render(scene, accel, scene.cameras[0], options);
  EXPECT_EQ(std::memcmp(eight.beauty.data(), sixteen.beauty.data(), eight.beauty.size() * sizeof(Vec4)), 0);
}

TEST(Render, RejectsAbsurdOptions) {
  RenderOptions options;
  options.width = 0;
  EXPECT_THROW(validate_render_options(options), Error);
  options.width = 1000000;
  options.height = 1000000;
  EXPECT_THROW(validate_render_options(options), Error);
  options = RenderOptions{};
  options.spp = 0;
  EXPECT_THROW(validate_render_options(options), Error);
}

}  // namespace
}  // namespace phongrt

namespace phongrt {
namespace {

TEST(Render, CachedPrimaryHitsReproduceTheRender) {
  // Tracing the primary hits once (with or without their surface records) and shading them gives the
  // very image render() gives: the same samples, the same shading, the same shadow rays.
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options;
  options.width = 96;
  options.height = 54;
  options.spp = 2;
  options.aovs = AovSet::all();
  const Film direct = render(scene, accel, scene.cameras[0], options);
  for (const bool keep_surfaces : {false, true}) {
    const PrimaryHits hits = trace_primary_hits(scene, accel, scene.cameras[0], options, keep_surfaces);
    EXPECT_EQ(hits.surfaces.size(), keep_surfaces ? hits.hits.size() : 0u);
    Film film;
    render_hits(scene, &accel, scene.cameras[0], options, hits, film);
    EXPECT_EQ(std::memcmp(direct.beauty.data(), film.beauty.data(), film.beauty.size() * sizeof(Vec4)), 0);
    EXPECT_EQ(direct.depth, film.depth);
    EXPECT_EQ(direct.light_occluder, film.light_occluder);
  }
  // Hits for another size are refused.
  const PrimaryHits hits = trace_primary_hits(scene, accel, scene.cameras[0], options);
  options.width = 80;
  Film film;
  EXPECT_THROW(render_hits(scene, &accel, scene.cameras[0], options, hits, film), Error);
}

}  // namespace
}  // namespace phongrt
