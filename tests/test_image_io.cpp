// Image output: the sRGB transfer function, PNG and EXR round trips through OpenImageIO, atomic writes
// that leave nothing behind on failure.
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace phongrt {
namespace {
namespace fs = std::filesystem;

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("phongrt_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Film gradient_film(int w, int h) {
  Film film = make_film(w, h, AovSet{}, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) film.beauty[film.index(x, y)] = Vec4(x / float(w - 1), y / float(h - 1), 2.0f, 1.0f);
  }
  return film;
}

TEST(ImageIo, SrgbTransferFunctionIsThePiecewiseCurve) {
  EXPECT_NEAR(srgb_encode(0.0031308f), 12.92f * 0.0031308f, 1e-6f);
  EXPECT_NEAR(srgb_encode(0.5f), 0.735357f, 1e-5f);     // 1.055·0.5^(1/2.4) − 0.055
  EXPECT_NEAR(srgb_encode(0.18f), 0.461356f, 1e-5f);
  EXPECT_NEAR(srgb_decode(srgb_encode(0.3f)), 0.3f, 1e-6f);
  EXPECT_NE(std::round(srgb_encode(0.5f) * 255), std::round(std::pow(0.5f, 1 / 2.2f) * 255));  // not gamma 2.2
  OutputOptions options;
  EXPECT_FLOAT_EQ(display_encode(4.0f, options), 1.0f);  // clamped
  EXPECT_EQ(display_encode(-1.0f, options), 0.0f);
  EXPECT_EQ(display_encode(std::nanf(""), options), 0.0f);
  options.exposure_ev = 1.0f;
  EXPECT_NEAR(display_encode(0.25f, options), srgb_encode(0.5f), 1e-6f);
  options = {};
  options.tone_map = ToneMap::reinhard;
  EXPECT_NEAR(display_encode(1.0f, options), srgb_encode(0.5f), 1e-6f);
}

TEST(ImageIo, PngRoundTripIsSrgbEncodedAndClamped) {
  const fs::path dir = fresh_folder("png");
  const Film film = gradient_film(16, 8);
  const std::string path = (dir / "out.png").string();
  write_image(path, film);
  const Image image = read_image(path);
  ASSERT_EQ(image.width, 16);
  ASSERT_EQ(image.height, 8);
  ASSERT_EQ(image.channels, 3);
  EXPECT_TRUE(image.srgb_encoded);
  for (int x = 0; x < 16; ++x) {
    EXPECT_NEAR(image.at(x, 3, 0), std::round(srgb_encode(x / 15.0f) * 255) / 255, 1e-6f);
    EXPECT_EQ(image.at(x, 3, 2), 1.0f);  // 2.0 clamps to 1
  }
  // Row 0 of the film is row 0 (the top) of the file.
  EXPECT_EQ(image.at(0, 0, 1), 0.0f);
  EXPECT_EQ(image.at(0, 7, 1), 1.0f);
  for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename(), "out.png");
  fs::remove_all(dir);
}

TEST(ImageIo, ReadKeepsStraightAlphaAsStored) {
  // A reference image with alpha (a GPU capture, say) is compared as stored: PNG alpha is straight, so the
  // colour must not come back premultiplied (texel 0 would read half its colour, texel 1 none).
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("phongrt_read_alpha_" + std::to_string(::getpid()) + ".png");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(test::kStraightAlphaPng.data()),
                                              static_cast<std::streamsize>(test::kStraightAlphaPng.size()));
  const Image image = read_image(path.string());
  fs::remove(path);
  ASSERT_EQ(image.channels, 4);
  EXPECT_NEAR(image.at(0, 0, 0), 1.0f, 1e-6f);
  EXPECT_NEAR(image.at(0, 0, 1), 200.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(image.at(0, 0, 3), 128.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(image.at(1, 0, 2), 160.0f / 255.0f, 1e-6f);
  EXPECT_EQ(image.at(1, 0, 3), 0.0f);
}

TEST(ImageIo, ExrKeepsLinearUnclampedValuesAndNamedLayers) {
  const fs::path dir = fresh_folder("exr");
  AovSet aovs;
  aovs.add(Aov::depth).add(Aov::object_id).add(Aov::light_diffuse).add(Aov::light_visibility);
  Film film = make_film(4, 2, aovs, 1);
  film.beauty[5] = Vec4(3.5f, 0.25f, 0.0f, 1.0f);
  film.depth[5] = 7.25f;
  film.object_id[5] = 42;
  film.light_diffuse[5] = Color(0.5f, 2.0f, 4.0f);
  film.light_visibility[5] = 0.75f;
  OutputOptions options;
  options.light_layer_names = {"key"};
  const std::string path = (dir / "out.exr").string();
  write_image(path, film, options);
  const Image image = read_image(path);
  EXPECT_FALSE(image.srgb_encoded);
  const auto channel = [&](const std::string& name) {
    for (int c = 0; c < image.channels; ++c) {
      if (image.channel_names[c] == name) return c;
    }
    ADD_FAILURE() << "missing channel " << name;
    return 0;
  };
  EXPECT_EQ(image.at(1, 1, channel("R")), 3.5f);
  EXPECT_EQ(image.at(1, 1, channel("Z")), 7.25f);
  EXPECT_EQ(image.at(1, 1, channel("light.key.diffuse.B")), 4.0f);
  EXPECT_EQ(image.at(1, 1, channel("light.key.visibility")), 0.75f);
  EXPECT_EQ(image.at(1, 1, channel("object_id")), 42.0f);
  fs::remove_all(dir);
}

TEST(ImageIo, FailedWriteLeavesNoFileAndKeepsTheOldOne) {
  const fs::path dir = fresh_folder("fail");
  const Film film = gradient_film(4, 4);
  // A folder that does not exist, and a "folder" that is a regular file.
  EXPECT_THROW(write_image((dir / "missing" / "out.png").string(), film), Error);
  std::ofstream(dir / "file.txt") << "x";
  EXPECT_THROW(write_image((dir / "file.txt" / "out.png").string(), film), Error);
  // A failure inside the writer keeps an existing output as it was and removes the temporary file.
  const fs::path existing = dir / "keep.png";
  std::ofstream(existing) << "old";
  EXPECT_THROW(write_atomically(existing.string(), [](const std::string& temp) {
                 std::ofstream(temp) << "partial";
                 throw Error("", "", "render failed");
               }),
               Error);
  std::ifstream in(existing);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "old");
  size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2u);  // file.txt and keep.png
  EXPECT_THROW(image_format_for("out.bmpx"), Error);
  fs::remove_all(dir);
}

TEST(ImageIo, LightLayerNamesAreSafeAndUnique) {
  EXPECT_EQ(light_layer_names({"key light", "key.light", "", "fill"}),
            (std::vector<std::string>{"key_light", "key_light_2", "light2", "fill"}));
}

}  // namespace
}  // namespace phongrt
