// Soft shadows and per-light AOVs against geometry derived by hand: the penumbra of a sphere light past
// an edge, umbra visibility exactly 0, occluder ids, the AOV sum invariant, ambient occlusion at a wall,
// spot cones in an image, determinism with area lights.
#include "phongrt/image_io.h"
#include "phongrt/shapes.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>

namespace phongrt {
namespace {

// Visible share of a disc of radius R beyond a chord at signed distance d from its centre (the share
// with x' > d): (acos(d/R) − (d/R)·√(1 − (d/R)²)) / π.
double disc_share_beyond(double d, double r) {
  const double t = std::clamp(d / r, -1.0, 1.0);
  return (std::acos(t) - t * std::sqrt(1.0 - t * t)) / M_PI;
}

// A sphere light of radius R at height H over the ground, a thin plate at height h covering x < 0.
struct PenumbraSetup {
  static constexpr float R = 0.5f, H = 10.0f, h = 5.0f;
  Scene scene;
  Camera camera;
  PenumbraSetup() {
    scene.ambient = Color(0.0f);
    scene.materials.push_back(test::plain_material(Color(0.5f)));
    add_mesh_object(scene, make_plane(40, 40, 1), Mat4(1.0f), "ground");
    add_mesh_object(scene, make_box(Vec3(20.0f, 0.01f, 20.0f)), glm::translate(Mat4(1.0f), Vec3(-10.0f, h, 0)), "plate");
    Light light;
    light.name = "bulb";
    light.shape = PointLight{Vec3(0, H, 0), R};
    light.shadow_samples = 64;
    scene.lights.push_back(light);
    // Orthographic, between plate and ground, looking down: sees the ground only.
    camera = test::ortho_camera(Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 1.5f, 0.15f);
  }
};

TEST(LightsAov, SphereLightPenumbraMatchesTheEdgeGeometry) {
  PenumbraSetup setup;
  RenderOptions options;
  options.width = 300;
  options.height = 30;
  options.spp = 4;
  options.aovs.add(Aov::light_visibility);
  const Film film = test::render_scene(setup.scene, setup.camera, options);
  // A ground point at x sees the plate edge (0, h) against the light plane at x_L = x(1 − H/h): the
  // umbra ends at x = −R·h/(H−h), full light starts at +R·h/(H−h) (half-width 0.5 here).
  const float half_width = PenumbraSetup::R * PenumbraSetup::h / (PenumbraSetup::H - PenumbraSetup::h);
  const CameraRays rays = prepare_camera(setup.camera, options.width, options.height);
  double worst = 0.0;
  for (int x = 0; x < options.width; ++x) {
    const float wx = generate_ray(rays, Vec2(x + 0.5f, 15.5f)).origin.x;
    double mean = 0.0;
    for (int y = 0; y < options.height; ++y) {
      const float v = film.light_visibility[film.index(x, y)];
      ASSERT_GE(v, 0.0f);
      ASSERT_LE(v, 1.0f);
      mean += v;
    }
    mean /= options.height;
    if (wx < -half_width - 0.02f) {
      EXPECT_EQ(mean, 0.0) << "umbra at x = " << wx;
    }
    if (wx > half_width + 0.02f) {
      EXPECT_EQ(mean, 1.0) << "full light at x = " << wx;
    }
    // Light point x' is visible from ground point x when x' > x_L = x(1 − H/h): the share of the light's
    // disc beyond that chord.
    const double expected = disc_share_beyond(wx * (1.0 - PenumbraSetup::H / PenumbraSetup::h), PenumbraSetup::R);
    worst = std::max(worst, std::abs(mean - expected));
  }
  // 64 stratified shadow samples × 4 pixel samples × 30 rows: noise well under 0.03.
  EXPECT_LT(worst, 0.03);
}

// Two boxes over a plane, lit from straight above by a point light far away.
Scene two_occluders() {
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f), Color(0.2f), 16));
  add_mesh_object(scene, make_plane(20, 20, 1), Mat4(1.0f), "ground");
  add_mesh_object(scene, make_box(Vec3(1.0f)), glm::translate(Mat4(1.0f), Vec3(-2, 2, 0)), "A");
  add_mesh_object(scene, make_box(Vec3(1.0f)), glm::translate(Mat4(1.0f), Vec3(2, 3, 0)), "B");
  // B's lower twin under A's shadow footprint: where both block, the nearer (lower) one is named.
  add_mesh_object(scene, make_box(Vec3(0.6f)), glm::translate(Mat4(1.0f), Vec3(-2, 1, 0)), "C");
  scene.lights.push_back(test::directional_light(Vec3(0, -1, 0)));
  return scene;
}

TEST(LightsAov, OccluderNamesTheNearestBlockingObject) {
  const Scene scene = two_occluders();
  // Camera below the boxes' bottoms? They sit above y = 0.7: look up at the ground's shadows from
  // between, orthographic from y = 0.5 down.
  const Camera camera = test::ortho_camera(Vec3(0, 0.5f, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 4, 2);
  RenderOptions options;
  options.width = 160;
  options.height = 80;
  options.aovs.add(Aov::light_occluder).add(Aov::light_visibility).add(Aov::position);
  const Film film = test::render_scene(scene, camera, options);
  int seen_a = 0, seen_b = 0, seen_c = 0, seen_none = 0;
  for (size_t p = 0; p < film.pixel_count(); ++p) {
    const Vec3 at = film.position[p];
    const uint32_t occluder = film.light_occluder[p];
    // A covers |x + 2|, |z| < 0.5; C (inside A's shadow) covers < 0.3. Keep 0.05 away from the edges.
    const bool under_c = std::abs(at.x + 2) < 0.25f && std::abs(at.z) < 0.25f;
    const bool under_a = std::abs(at.x + 2) < 0.45f && std::abs(at.z) < 0.45f &&
                         (std::abs(at.x + 2) > 0.35f || std::abs(at.z) > 0.35f);
    const bool under_b = std::abs(at.x - 2) < 0.45f && std::abs(at.z) < 0.45f;
    const bool clear = std::abs(at.x + 2) > 0.55f && std::abs(at.x - 2) > 0.55f;
    if (under_a || under_b || under_c) {
      EXPECT_EQ(film.light_visibility[p], 0.0f);  // the nearest-hit query blocks
    }
    if (under_c) {
      EXPECT_EQ(occluder, 3u);  // C (object 3) is nearer to the ground than A
      ++seen_c;
    } else if (under_a) {
      EXPECT_EQ(occluder, 1u);
      ++seen_a;
    } else if (under_b) {
      EXPECT_EQ(occluder, 2u);
      ++seen_b;
    } else if (clear) {
      EXPECT_EQ(occluder, kNoId);
      EXPECT_EQ(film.light_visibility[p], 1.0f);
      ++seen_none;
    }
  }
  EXPECT_GT(seen_a, 20);
  EXPECT_GT(seen_b, 50);
  EXPECT_GT(seen_c, 20);
  EXPECT_GT(seen_none, 1000);
}

TEST(LightsAov, VisibilityIsTracedWhereTheLightGivesNothing) {
  // A black ground reflects none of the light, so the beauty needs no shadow rays from it; the visibility layer
  // still needs them: 0 under the boxes, 1 beside them.
  Scene scene = two_occluders();
  scene.materials[0] = test::plain_material(Color(0.0f), Color(0.0f));
  const Camera camera = test::ortho_camera(Vec3(0, 0.5f, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 4, 2);
  RenderOptions options;
  options.width = 160;
  options.height = 80;
  options.aovs.add(Aov::light_visibility).add(Aov::position);
  const Film film = test::render_scene(scene, camera, options);
  int shadowed = 0, lit = 0;
  for (size_t p = 0; p < film.pixel_count(); ++p) {
    const Vec3 at = film.position[p];
    if (std::abs(at.x - 2) < 0.45f && std::abs(at.z) < 0.45f) {  // under B
      EXPECT_EQ(film.light_visibility[p], 0.0f);
      ++shadowed;
    } else if (std::abs(at.x + 2) > 0.55f && std::abs(at.x - 2) > 0.55f) {
      EXPECT_EQ(film.light_visibility[p], 1.0f);
      ++lit;
    }
  }
  EXPECT_GT(shadowed, 50);
  EXPECT_GT(lit, 1000);
}

TEST(LightsAov, BeautyIsTheSumOfItsParts) {
  Scene scene = two_occluders();
  scene.ambient = Color(0.07f, 0.08f, 0.09f);
  scene.materials[0].emission = Color(0.01f, 0.0f, 0.02f);
  Light sphere;
  sphere.name = "sphere";
  sphere.shape = PointLight{Vec3(3, 6, 2), 0.7f};
  sphere.shadow_samples = 8;
  sphere.attenuation = Attenuation::inverse_square;
  sphere.intensity = 30.0f;
  scene.lights.push_back(sphere);
  const Camera camera = look_at(Vec3(0, 7, 9), Vec3(0, 1, 0), Vec3(0, 1, 0), glm::radians(45.0f));
  RenderOptions options;
  options.width = 96;
  options.height = 64;
  options.spp = 3;
  options.aovs = AovSet::all();
  const Film film = test::render_scene(scene, camera, options);
  const size_t n = film.pixel_count();
  double worst = 0.0;
  for (size_t p = 0; p < n; ++p) {
    Color sum = film.ambient[p] + film.emission[p];
    for (size_t l = 0; l < film.light_count; ++l) sum += film.light_diffuse[l * n + p] + film.light_specular[l * n + p];
    // Background samples add no parts: the beauty of a partly covered pixel is background × (1 − A).
    const Color beauty = Color(film.beauty[p]) - scene.background * (1.0f - film.beauty[p].a);
    for (int c = 0; c < 3; ++c) worst = std::max(worst, static_cast<double>(std::abs(beauty[c] - sum[c])));
  }
  EXPECT_LT(worst, 1e-5);
}

Film render_ambient_occlusion(bool with_wall, const Camera& camera, int width) {
  Scene scene;
  scene.ambient = Color(1.0f);
  scene.materials.push_back(test::plain_material(Color(1.0f)));
  add_mesh_object(scene, make_plane(200, 200, 1), Mat4(1.0f), "floor");
  // A wall 100 high whose face is the plane x = 0, facing −X.
  if (with_wall) add_mesh_object(scene, make_box(Vec3(0.2f, 200.0f, 200.0f)), glm::translate(Mat4(1.0f), Vec3(0.1f, 0, 0)), "wall");
  RenderOptions options;
  options.width = width;
  options.height = 4;
  options.shading.ao_samples = 256;
  options.shading.ao_distance = 1e4f;
  options.aovs.add(Aov::ambient);
  return test::render_scene(scene, camera, options);
}

TEST(LightsAov, AmbientOcclusionIsOneInTheOpenAndAboutHalfAtTheFootOfAWall) {
  // No occluder: every cosine-distributed ray escapes, AO = 1 exactly.
  const Camera open_camera = test::ortho_camera(Vec3(0, 5, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 10, 1);
  const Film open = render_ambient_occlusion(false, open_camera, 100);
  for (const Color& a : open.ambient) EXPECT_EQ(a.r, 1.0f);
  // At distance d from a wall of height 100, the wall blocks the half-space towards it except above
  // atan(100/d) ≈ 90°: by symmetry the cosine-weighted unoccluded share is ½ (to O(d/100)).
  const Camera camera = test::ortho_camera(Vec3(-1, 5, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 1, 0.01f);
  const int width = 400;
  const Film film = render_ambient_occlusion(true, camera, width);
  const CameraRays rays = prepare_camera(camera, width, 4);
  double near_wall = 0.0;
  int near_count = 0;
  for (int x = 0; x < width; ++x) {
    const float wx = generate_ray(rays, Vec2(x + 0.5f, 2.0f)).origin.x;
    if (wx <= -0.15f || wx >= -0.05f) continue;
    for (int y = 0; y < 4; ++y) {
      near_wall += film.ambient[film.index(x, y)].r;
      ++near_count;
    }
  }
  ASSERT_GT(near_count, 50);
  EXPECT_NEAR(near_wall / near_count, 0.5, 0.02);
}

TEST(LightsAov, SpotConeInAnImage) {
  // A spot straight down onto a plane: the factor is 1 inside the inner cone and 0 outside the outer.
  Scene scene;
  scene.ambient = Color(0.0f);
  scene.materials.push_back(test::plain_material(Color(1.0f)));
  add_mesh_object(scene, make_plane(40, 40, 1), Mat4(1.0f), "floor");
  Light spot;
  spot.shape = SpotLight{Vec3(0, 4, 0), Vec3(0, -1, 0), glm::radians(20.0f), glm::radians(30.0f), SpotFalloff::gltf};
  scene.lights.push_back(spot);
  const Camera camera = test::ortho_camera(Vec3(0, 3, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 4, 4);
  RenderOptions options;
  options.width = options.height = 200;
  const Film film = test::render_scene(scene, camera, options);
  const CameraRays rays = prepare_camera(camera, options.width, options.height);
  for (int y = 0; y < options.height; y += 7) {
    for (int x = 0; x < options.width; x += 3) {
      const Vec3 at = generate_ray(rays, Vec2(x + 0.5f, y + 0.5f)).origin;
      const float r = std::hypot(at.x, at.z), theta = std::atan2(r, 4.0f);
      const float lambert = std::cos(theta);  // N·L, no distance falloff (attenuation none)
      const float value = film.beauty[film.index(x, y)].r;
      if (theta < glm::radians(19.5f)) {
        EXPECT_NEAR(value, lambert, 1e-4f);
      } else if (theta > glm::radians(30.5f)) {
        EXPECT_EQ(value, 0.0f);
      }
    }
  }
}

TEST(LightsAov, AreaLightImagesAreIdenticalForAnyThreadCount) {
  PenumbraSetup setup;
  setup.scene.lights.push_back(test::directional_light(Vec3(0.3f, -1, 0.2f)));
  std::get<DirectionalLight>(setup.scene.lights.back().shape).angular_diameter_radians = 0.05f;
  setup.scene.lights.back().shadow_samples = 5;
  const Accel accel(setup.scene);
  RenderOptions options;
  options.width = 120;
  options.height = 40;
  options.spp = 3;
  options.filter = PixelFilter::gaussian;
  options.aovs = AovSet::all();
  options.shading.ao_samples = 3;
  options.threads = 1;
  const Film one = render(setup.scene, accel, setup.camera, options);
  options.threads = 2;
  options.tile_size = 8;
  const Film two = render(setup.scene, accel, setup.camera, options);
  EXPECT_EQ(std::memcmp(one.beauty.data(), two.beauty.data(), one.beauty.size() * sizeof(Vec4)), 0);
  EXPECT_EQ(one.light_visibility, two.light_visibility);
}

TEST(LightsAov, ExrHoldsEveryChannelWithStandardNames) {
  Scene scene = two_occluders();
  scene.lights[0].name = "key light";
  const Camera camera = look_at(Vec3(0, 7, 9), Vec3(0, 1, 0), Vec3(0, 1, 0), glm::radians(45.0f));
  RenderOptions options;
  options.width = 32;
  options.height = 24;
  options.aovs = AovSet::all();
  const Film film = test::render_scene(scene, camera, options);
  OutputOptions output;
  output.light_layer_names = light_layer_names({scene.lights[0].name});
  const std::string path =
      (std::filesystem::temp_directory_path() / ("phongrt_aov_" + std::to_string(::getpid()) + ".exr")).string();
  write_image(path, film, output);
  const Image image = read_image(path);
  std::filesystem::remove(path);
  for (const std::string name :
       {"R", "G", "B", "A", "ambient.R", "emission.G", "albedo.B", "N.X", "N.Y", "N.Z", "P.X", "P.Z", "Z", "object_id",
        "primitive_id", "material_id", "light.key_light.diffuse.R", "light.key_light.specular.B",
        "light.key_light.visibility", "light.key_light.occluder"}) {
    EXPECT_NE(std::find(image.channel_names.begin(), image.channel_names.end(), name), image.channel_names.end())
        << "missing " << name;
  }
  // Values survive the round trip: compare the beauty red channel and the object ids.
  const auto channel = [&](const std::string& name) {
    return static_cast<int>(std::find(image.channel_names.begin(), image.channel_names.end(), name) -
                            image.channel_names.begin());
  };
  for (int y = 0; y < 24; y += 5) {
    for (int x = 0; x < 32; x += 5) {
      EXPECT_EQ(image.at(x, y, channel("R")), film.beauty[film.index(x, y)].r);
      const uint32_t id = film.object_id[film.index(x, y)];
      EXPECT_EQ(image.at(x, y, channel("object_id")), id == kNoId ? 4294967296.0f : static_cast<float>(id));
    }
  }
}

}  // namespace
}  // namespace phongrt

namespace phongrt {
namespace {

TEST(LightsAov, SplitLightImagesAndSidecarDescribeTheRender) {
  Scene scene = two_occluders();
  scene.lights[0].name = "top";
  const Camera camera = look_at(Vec3(0, 7, 9), Vec3(0, 1, 0), Vec3(0, 1, 0), glm::radians(45.0f));
  RenderOptions options;
  options.width = 40;
  options.height = 30;
  options.aovs.add(Aov::light_diffuse).add(Aov::light_specular).add(Aov::light_visibility);
  const Film film = test::render_scene(scene, camera, options);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("phongrt_split_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<std::string> written =
      write_light_images((dir / "out.png").string(), film, light_layer_names({"top"}), {});
  ASSERT_EQ(written.size(), 2u);
  EXPECT_EQ(std::filesystem::path(written[0]).filename(), "out.light.top.png");
  EXPECT_EQ(std::filesystem::path(written[1]).filename(), "out.light.top.shadow.png");
  const Image lit = read_image(written[0]), mask = read_image(written[1]);
  for (int y = 0; y < 30; y += 3) {
    for (int x = 0; x < 40; x += 3) {
      const size_t p = film.index(x, y);
      const float v = film.light_visibility[p];
      EXPECT_NEAR(mask.at(x, y, 0), std::round(v * 255) / 255, 1e-6f);  // linear, not sRGB
      const float expected = display_encode(film.light_diffuse[p].g + film.light_specular[p].g, {});
      EXPECT_NEAR(lit.at(x, y, 1), std::round(expected * 255) / 255, 1e-6f);
    }
  }
  RenderRecord record{&scene, &camera, &options, "two-occluders", (dir / "out.exr").string()};
  const nlohmann::json sidecar = nlohmann::json::parse(render_sidecar(record));
  ASSERT_EQ(sidecar["objects"].size(), 4u);
  EXPECT_EQ(sidecar["objects"][3]["name"], "C");
  EXPECT_EQ(sidecar["objects"][3]["id"], 3);
  EXPECT_EQ(sidecar["lights"][0]["layer"], "top");
  EXPECT_EQ(sidecar["lights"][0]["type"], "directional");
  EXPECT_EQ(sidecar["no_id"], kNoId);
  EXPECT_EQ(sidecar["settings"]["width"], 40);
  const auto metadata = render_metadata(record);
  EXPECT_EQ(metadata[1].second, "two-occluders");
  std::filesystem::remove_all(dir);
}

// 13 hits spread over a smooth unit sphere (one packet, three lanes short of full) and a viewer in front of it.
constexpr int kSphereLanes = 13;
struct SphereHits {
  Scene scene;
  SurfacePoint sp[kSphereLanes];
  Viewer viewer;
  SphereHits() {
    scene.materials.push_back(test::plain_material(Color(0.5f), Color(0.3f)));
    add_mesh_object(scene, make_icosphere(2, 1.0f), Mat4(1.0f), "ball");
    const uint32_t triangles = scene.meshes[0].triangle_count();
    for (int i = 0; i < kSphereLanes; ++i) {
      const uint32_t primitive = (37u * static_cast<uint32_t>(i) + 5u) % triangles;
      make_surface_point(scene, 0, primitive, Vec2(0.2f + 0.05f * static_cast<float>(i % 4), 0.3f), Vec3(0, 0, -1), sp[i]);
    }
    viewer.eye = Vec3(0.0f, 0.5f, 4.0f);
  }
};

TEST(LightsAov, IlluminatePacketGivesEachLanesIlluminate) {
  // 13 hits on a smooth sphere (one packet, three lanes short of full), each with its own material values,
  // under a point light and a spot: the lane-parallel evaluation must give every lane's illuminate() bit
  // for bit, in each shading mode.
  const SphereHits hits;
  const SurfacePoint* const sp = hits.sp;
  const Viewer& viewer = hits.viewer;
  constexpr int kLanes = kSphereLanes;
  ReflectionParams params[kLanes];
  Vec2 u[kLanes];
  for (int i = 0; i < kLanes; ++i) {
    params[i].kd = Color(0.1f + 0.05f * static_cast<float>(i), 0.4f, 0.7f);
    params[i].ks = Color(0.5f);
    params[i].shininess = 4.0f + 9.0f * static_cast<float>(i);
    params[i].model = i % 3 ? ReflectionModel::blinn_phong : ReflectionModel::phong;
    u[i] = Vec2(0.5f);
  }
  Light lamp;
  lamp.shape = PointLight{Vec3(2.0f, 3.0f, 2.5f), 0.0f};
  Light spot;
  spot.shape = SpotLight{Vec3(0.0f, 4.0f, 1.0f), Vec3(0.0f, -1.0f, -0.2f), 0.2f, 0.7f};
  int lit = 0;
  for (const Light* light : {&lamp, &spot}) {
    for (const ShadingMode mode : {ShadingMode::phong, ShadingMode::gouraud, ShadingMode::flat}) {
      SurfaceLanes lanes;
      for (int i = 0; i < kLanes; ++i) lanes.set(i, sp[i]);
      LightContribution packet[kLanes];
      illuminate_packet(kLanes, lanes, params, *light, u, viewer, mode, packet);
      for (int i = 0; i < kLanes; ++i) {
        LightContribution alone;
        illuminate(sp[i], params[i], *light, u[i], viewer, mode, alone);
        EXPECT_EQ(packet[i].diffuse, alone.diffuse) << "lane " << i;
        EXPECT_EQ(packet[i].specular, alone.specular) << "lane " << i;
        EXPECT_EQ(packet[i].at_hit.to_light, alone.at_hit.to_light) << "lane " << i;
        EXPECT_EQ(packet[i].facing, alone.facing) << "lane " << i;
        lit += alone.diffuse.g > 0.0f ? 1 : 0;
      }
    }
  }
  EXPECT_GT(lit, 10);  // the lanes are not all dark
}

TEST(LightsAov, PreparedLanesGiveEachLanesIlluminateUnderEverySun) {
  // The same 13 hits, prepared once, then lit by several suns (directional lights without a disc) in turn, as a
  // sun study's steps do: every lane must get its own illuminate()'s diffuse and specular bit for bit, in each
  // shading mode and normalisation, with the material terms set once and the rest of `in` reused.
  const SphereHits hits;
  const SurfacePoint* const sp = hits.sp;
  const Viewer& viewer = hits.viewer;
  constexpr int kLanes = kSphereLanes;
  std::vector<Light> suns;
  for (const Vec3 direction : {Vec3(-0.3f, -1.0f, -0.4f), Vec3(0.8f, -0.5f, 0.1f), Vec3(0.0f, 0.2f, 1.0f)}) {
    Light sun;
    sun.shape = DirectionalLight{glm::normalize(direction), 0.0f};
    sun.color = Color(1.0f, 0.9f, 0.8f);
    sun.intensity = 2.5f;
    suns.push_back(sun);
  }
  int32_t active[kMaxLanes] = {};
  for (int i = 0; i < kLanes; ++i) active[i] = -1;
  int lit = 0;
  for (const LobeNormalization normalization :
       {LobeNormalization::classic, LobeNormalization::normalized, LobeNormalization::three}) {
    ReflectionParams params[kMaxLanes];
    for (int i = 0; i < kMaxLanes; ++i) {
      params[i].kd = Color(0.1f + 0.05f * static_cast<float>(i), 0.4f, 0.7f);
      params[i].ks = Color(0.5f, 0.2f, 0.9f);
      params[i].shininess = 4.0f + 9.0f * static_cast<float>(i);
      params[i].model = i % 3 ? ReflectionModel::blinn_phong : ReflectionModel::phong;
      params[i].normalization = normalization;
    }
    for (const ShadingMode mode : {ShadingMode::phong, ShadingMode::gouraud, ShadingMode::flat}) {
      SurfaceLanes lanes{};
      for (int i = 0; i < kLanes; ++i) lanes.set(i, sp[i]);
      PreparedPoint prepared[3];
      ASSERT_LE(evaluation_points(mode), 3);
      prepare_lanes(active, lanes, params, viewer, mode, prepared);
      ReflectionLanes in{};
      for (int i = 0; i < kLanes; ++i) set_material_lane(in, i, params[i]);
      for (const Light& sun : suns) {
        int32_t all[kMaxLanes];
        std::fill(all, all + kMaxLanes, -1);
        const float origin[3][kMaxLanes] = {};
        Vec2 u[kMaxLanes];
        std::fill(u, u + kMaxLanes, Vec2(0.5f));
        LightSampleLanes sample;
        sample_light_lanes(sun, kMaxLanes, all, origin, u, sample);
        ReflectionLanesResult out;
        illuminate_prepared(evaluation_points(mode), prepared, normalization, sample, in, out);
        for (int i = 0; i < kLanes; ++i) {
          LightContribution alone;
          illuminate(sp[i], params[i], sun, Vec2(0.5f), viewer, mode, alone);
          EXPECT_EQ(Color(out.diffuse[0][i], out.diffuse[1][i], out.diffuse[2][i]), alone.diffuse) << "lane " << i;
          EXPECT_EQ(Color(out.specular[0][i], out.specular[1][i], out.specular[2][i]), alone.specular) << "lane " << i;
          lit += alone.specular.b > 0.0f ? 1 : 0;
        }
      }
    }
  }
  EXPECT_GT(lit, 30);  // highlights in many lanes, not only dark ones
}

}  // namespace
}  // namespace phongrt
