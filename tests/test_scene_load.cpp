// Shared loader pieces: memory estimates, auto-framing, the headlight, texture decoding from memory.
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/scene_load.h"
#include "phongrt/shapes.h"
#include "phongrt/texture_io.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace phongrt {
namespace {

TEST(SceneLoad, AllocationEstimateNamesTheLargestItem) {
  AllocationEstimate estimate;
  estimate.add("accessor 3 (POSITION)", 100 << 20);
  estimate.add("image 0", 300 << 20);
  estimate.add("indices", 50 << 20);
  EXPECT_EQ(estimate.total(), uint64_t(450) << 20);
  EXPECT_NO_THROW(estimate.check("f.gltf", uint64_t(1) << 30));
  try {
    estimate.check("f.gltf", uint64_t(400) << 20);
    FAIL() << "expected the estimate to exceed the limit";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "f.gltf");
    EXPECT_NE(std::string(e.what()).find("image 0"), std::string::npos) << e.what();
  }
  EXPECT_GT(default_memory_limit(), uint64_t(64) << 20);
}

TEST(SceneLoad, AutoFrameKeepsTheBoundingSphereInView) {
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  add_mesh_object(scene, make_box(Vec3(4, 1, 2)), glm::translate(Mat4(1.0f), Vec3(10, 0, -3)), "box");
  for (const float aspect : {0.5f, 1.0f, 2.0f}) {
    const Camera camera = auto_frame_camera(scene, aspect);
    const CameraRays rays = prepare_camera(camera, 200, static_cast<int>(200 / aspect));
    const Bounds b = world_bounds(scene);
    const float radius = 0.5f * glm::length(b.extent());
    const Vec3 to_centre = b.center() - rays.origin;
    EXPECT_NEAR(glm::dot(glm::normalize(to_centre), rays.forward), 1.0f, 1e-5f);
    // The sphere's angular radius is below the half field of view in both directions, by ≈ 5%.
    const float angular = std::asin(radius / glm::length(to_centre));
    const float half_y = std::atan(glm::length(rays.up)), half_x = std::atan(glm::length(rays.right));
    EXPECT_LT(angular, std::min(half_x, half_y));
    EXPECT_GT(angular, 0.9f * std::min(half_x, half_y));
  }
}

TEST(SceneLoad, HeadlightComesFromOverTheLeftShoulder) {
  const Camera camera = look_at(Vec3(0, 0, 5), Vec3(0), Vec3(0, 1, 0), 0.8f);
  const Light light = headlight(camera);
  const Vec3 travel = std::get<DirectionalLight>(light.shape).direction;
  EXPECT_LT(travel.z, 0.0f);  // away from the camera, into the scene
  EXPECT_GT(travel.x, 0.0f);  // from the left
  EXPECT_LT(travel.y, 0.0f);  // from above
  EXPECT_NEAR(glm::length(travel), 1.0f, 1e-6f);
}

TEST(SceneLoad, TextureDecodesFromMemoryAndFileAlike) {
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("phongrt_tex_" + std::to_string(::getpid()) + ".png");
  Film film = make_film(3, 2, AovSet{}, 0);
  film.beauty[1] = Vec4(1.0f, 0.5f, 0.0f, 1.0f);
  write_image(path.string(), film);
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  const Texture from_memory = decode_texture(bytes, "memory", true);
  const Texture from_file = load_texture(path.string(), true);
  ASSERT_EQ(from_memory.width, 3);
  ASSERT_EQ(from_memory.height, 2);
  EXPECT_EQ(from_memory.texels, from_file.texels);
  // sRGB decode: the stored 8-bit value of linear 0.5 decodes back to ≈ 0.5.
  EXPECT_NEAR(from_memory.texels[1].g, 0.5f, 0.003f);
  EXPECT_EQ(from_memory.texels[1].a, 1.0f);
  EXPECT_EQ(probe_texture(bytes, "memory").width, 3);
  EXPECT_THROW(decode_texture(std::vector<uint8_t>{1, 2, 3}, "junk", true), Error);
  fs::remove(path);
}

TEST(SceneLoad, TextureKeepsStraightAlpha) {
  // The colour is what the file stores, whatever the alpha: premultiplying would give texel 0 half its colour
  // and texel 1 none (glTF's base-colour alpha, like PNG's, is straight).
  const Texture linear = decode_texture(test::kStraightAlphaPng, "straight", false);
  ASSERT_EQ(linear.width, 2);
  ASSERT_EQ(linear.height, 1);
  const float tolerance = 1e-6f;
  EXPECT_NEAR(linear.texels[0].r, 1.0f, tolerance);
  EXPECT_NEAR(linear.texels[0].g, 200.0f / 255.0f, tolerance);
  EXPECT_NEAR(linear.texels[0].b, 100.0f / 255.0f, tolerance);
  EXPECT_NEAR(linear.texels[0].a, 128.0f / 255.0f, tolerance);
  EXPECT_NEAR(linear.texels[1].r, 40.0f / 255.0f, tolerance);
  EXPECT_NEAR(linear.texels[1].g, 80.0f / 255.0f, tolerance);
  EXPECT_NEAR(linear.texels[1].b, 160.0f / 255.0f, tolerance);
  EXPECT_EQ(linear.texels[1].a, 0.0f);
  // sRGB-encoded colour decodes by the sRGB curve, ((c + 0.055) / 1.055)^2.4 above 0.04045; alpha stays linear.
  const Texture srgb = decode_texture(test::kStraightAlphaPng, "straight", true);
  const auto curve = [](float c) { return std::pow((c + 0.055f) / 1.055f, 2.4f); };
  EXPECT_NEAR(srgb.texels[0].r, 1.0f, 1e-5f);
  EXPECT_NEAR(srgb.texels[0].g, curve(200.0f / 255.0f), 1e-5f);
  EXPECT_NEAR(srgb.texels[1].b, curve(160.0f / 255.0f), 1e-5f);
  EXPECT_NEAR(srgb.texels[0].a, 128.0f / 255.0f, tolerance);
  // From a file: the same texels.
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("phongrt_alpha_" + std::to_string(::getpid()) + ".png");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(test::kStraightAlphaPng.data()),
                                              static_cast<std::streamsize>(test::kStraightAlphaPng.size()));
  EXPECT_EQ(load_texture(path.string(), false).texels, linear.texels);
  fs::remove(path);
}

TEST(SceneLoad, ErrorsReadOnOneLine) {
  // A library's multi-line report (OpenImageIO's, one line per layer) keeps its distinct lines, joined by "; ";
  // control characters in a hostile file name are escaped.
  const Error error("scene\nname.gltf", "images[0]", "cannot decode image: read error\nPNG read error\n\nPNG read error\n");
  EXPECT_STREQ(error.what(), "scene\\x0aname.gltf: images[0]: cannot decode image: read error; PNG read error");
  EXPECT_EQ(error.message(), "cannot decode image: read error; PNG read error");
  EXPECT_EQ(error.file(), "scene\nname.gltf");  // the name itself is kept
  // A corrupt embedded texture: its error is one line too.
  std::vector<uint8_t> corrupt = test::kStraightAlphaPng;
  corrupt[45] ^= 0xff;  // inside IDAT's compressed data
  try {
    decode_texture(corrupt, "corrupt", false);
    ADD_FAILURE() << "a corrupt PNG decoded";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("corrupt: ", 0), 0u) << e.what();
  }
}

TEST(SceneLoad, DispatchesByExtension) {
  const LoadedScene builtin = load_scene("default");
  EXPECT_EQ(builtin.source, "default");
  EXPECT_EQ(builtin.scene.objects, (std::vector<std::string>{"ground", "sphere", "box"}));
  EXPECT_FALSE(builtin.settings.width.has_value());
  const std::string data = PHONGRT_TEST_DATA;
  // .obj (any case of the extension) and .json go to their loaders.
  EXPECT_EQ(load_scene(data + "/obj/polygons.obj").scene.objects.size(), 3u);
  EXPECT_EQ(load_scene(data + "/scene/lights.json").scene.lights.size(), 7u);
  const auto fails = [](const std::string& path, const std::string& words) {
    try {
      load_scene(path);
      ADD_FAILURE() << path << " loaded";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(e.message().find(words), std::string::npos) << e.what();
    }
  };
  fails(data + "/obj/none.obj", "no such file");
  fails(data + "/obj/checker.png", "unknown scene type '.png'");
  fails(data + "/obj", "not a regular file");
}

TEST(SceneLoad, ReferencesStayInsideTheFilesFolder) {
  EXPECT_EQ(resolve_reference("models/a.obj", "b.mtl", false), "models/b.mtl");
  EXPECT_EQ(resolve_reference("models/a.obj", "tex/../b.png", false), "models/b.png");
  EXPECT_EQ(resolve_reference("a.obj", "b.mtl", false), "b.mtl");
  EXPECT_FALSE(resolve_reference("models/a.obj", "../b.mtl", false).has_value());
  EXPECT_FALSE(resolve_reference("models/a.obj", "tex/../../b.mtl", false).has_value());
  EXPECT_FALSE(resolve_reference("models/a.obj", "/etc/passwd", false).has_value());
  EXPECT_EQ(resolve_reference("models/a.obj", "../b.mtl", true), "b.mtl");
  EXPECT_EQ(resolve_reference("models/a.obj", "/etc/passwd", true), "/etc/passwd");
}

TEST(SceneLoad, AspectMismatchIsReportedNotPrinted) {
  Camera camera = look_at(Vec3(0, 0, 5), Vec3(0), Vec3(0, 1, 0), 0.8f);
  EXPECT_FALSE(aspect_mismatch(camera, 960, 540).has_value());  // no fixed aspect: the image's
  camera.aspect = 1.5f;
  EXPECT_FALSE(aspect_mismatch(camera, 300, 200).has_value());
  const std::optional<std::string> message = aspect_mismatch(camera, 960, 540);
  ASSERT_TRUE(message.has_value());
  EXPECT_NE(message->find("1.5"), std::string::npos) << *message;
  EXPECT_NE(message->find("960x540"), std::string::npos) << *message;
  camera.projection = Projection::orthographic;  // xmag/ymag fix the aspect of an orthographic view
  camera.xmag = 2.0f;
  camera.ymag = 1.0f;
  EXPECT_FALSE(aspect_mismatch(camera, 200, 100).has_value());
  EXPECT_TRUE(aspect_mismatch(camera, 100, 100).has_value());
}

}  // namespace
}  // namespace phongrt
