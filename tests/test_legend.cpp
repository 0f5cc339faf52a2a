// The colour-mapped image with its legend: 1-2-5 ticks worked out by hand, image, grey and bar pixels
// against the colour map, the canvas beside a narrow image, the caption choice measured with OpenImageIO's
// own text_size, and a strip whose edge columns and last row stay empty (no text cut off).
#include "phongrt/legend.h"
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/math.h"

#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

namespace phongrt {
namespace {
namespace fs = std::filesystem;

// An 8-bit file holds round(255·v): a stored value is within half a level of the value drawn (1e-6 for the
// float arithmetic of that comparison).
constexpr float kHalfLevel = 0.5f / 255.0f + 1e-6f;

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("phongrt_legend_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool font_found(int font_px) { return OIIO::ImageBufAlgo::text_size("0", font_px, kLegendFont).defined(); }

int text_width(const std::string& text, int font_px) {
  return OIIO::ImageBufAlgo::text_size(text, font_px, kLegendFont).width();
}

void expect_ticks(const std::vector<double>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << i;  // exact decimal steps
}

void expect_colour(const Image& image, int x, int y, const float* rgb, float tolerance, const char* what) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.at(x, y, c), rgb[c], tolerance) << what << " at (" << x << ", " << y << ") c" << c;
}

bool is_background(const Image& image, int x, int y) {
  for (int c = 0; c < 3; ++c) {
    if (std::abs(image.at(x, y, c) - kLegendBackground) > kHalfLevel) return false;
  }
  return true;
}

// No text reaches the strip's outer columns (a third of a font size) or its last row: nothing is cut off.
void expect_clear_edges(const Image& image, int image_height, int font_px) {
  int inked = 0;
  for (int y = image_height; y < image.height; ++y) {
    for (int x = 0; x < font_px / 3; ++x) {
      inked += !is_background(image, x, y) + !is_background(image, image.width - 1 - x, y);
    }
  }
  for (int x = 0; x < image.width; ++x) inked += !is_background(image, x, image.height - 1);
  EXPECT_EQ(inked, 0);
}

// Runs of white pixels along the first row under the bar: the tick marks.
int tick_marks(const Image& image, int row) {
  int runs = 0;
  bool in_run = false;
  for (int x = 0; x < image.width; ++x) {
    const bool white = image.at(x, row, 0) > 0.99f && image.at(x, row, 1) > 0.99f && image.at(x, row, 2) > 0.99f;
    runs += white && !in_run;
    in_run = white;
  }
  return runs;
}

TEST(Legend, TicksFollowTheOneTwoFiveRule) {
  // The smallest of 1, 2, 5 × 10^k giving at most six intervals of [0, max]:
  expect_ticks(legend_ticks(8.5), {0, 2, 4, 6, 8});               // 1 gives 8.5 intervals, 2 gives 4.25
  expect_ticks(legend_ticks(1.0), {0, 0.2, 0.4, 0.6, 0.8, 1.0});  // 0.1 gives 10, 0.2 gives 5
  expect_ticks(legend_ticks(6.25), {0, 2, 4, 6});                 // 1 gives 6.25 > 6
  expect_ticks(legend_ticks(6.0), {0, 1, 2, 3, 4, 5, 6});         // 1 gives exactly 6: a tick at max
  expect_ticks(legend_ticks(0.05), {0, 0.01, 0.02, 0.03, 0.04, 0.05});  // 0.005 gives 10, 0.01 gives 5
  expect_ticks(legend_ticks(100.0), {0, 20, 40, 60, 80, 100});          // 10 gives 10, 20 gives 5
  expect_ticks(legend_ticks(1.2), {0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2});   // 1.2 / 0.2 reads 5.999999999999999
  // A maximum from float arithmetic, 0.9f − 0.5f = 0.39999998, still gets its tick at 0.4.
  expect_ticks(legend_ticks(static_cast<double>(0.9f - 0.5f)), {0, 0.1, 0.2, 0.3, 0.4});
  expect_ticks(legend_ticks(8.5, 3), {0, 5});  // 2 gives 4.25 > 3, 5 gives 1.7
  expect_ticks(legend_ticks(0.0), {0});
  expect_ticks(legend_ticks(-1.0), {0});
  expect_ticks(legend_ticks(std::numeric_limits<double>::quiet_NaN()), {0});
}

TEST(Legend, PixelsAreTheColourMapBlendedWithGreyByWeight) {
  const fs::path dir = fresh_folder("pixels");
  const int w = 48, h = 30;  // narrower than the legend: a canvas of 22 font sizes of 11 pixels, 242
  ColorMappedImage image{w, h, std::vector<float>(w * h), std::vector<float>(w * h)};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      image.values[y * w + x] = x / float(w - 1);
      image.weights[y * w + x] = y < 10 ? 1.0f : y < 20 ? 0.5f : 0.0f;  // full, half, excluded
    }
  }
  LegendOptions options;
  options.scale_max = 8.5;
  options.unit = "h";
  options.captions = {"hours"};
  const LegendInfo info = write_color_mapped_image((dir / "map.png").string(), image, options);
  const Image png = read_image((dir / "map.png").string());
  EXPECT_EQ(info.font_px, 11);
  ASSERT_EQ(png.width, 242);
  EXPECT_EQ(info.strip_width, 242 - 2 * 11);

  const std::vector<float> ends = color_map_srgb({0.0f, 1.0f}, ColorMap::viridis);
  for (const int x : {0, 13, 30, w - 1}) {
    const float v = x / float(w - 1);
    const std::vector<float> c = color_map_srgb({v}, ColorMap::viridis);
    const float half[3] = {0.5f * c[0] + 0.25f, 0.5f * c[1] + 0.25f, 0.5f * c[2] + 0.25f};  // 0.5·c + 0.5·0.5
    const float grey[3] = {0.5f, 0.5f, 0.5f};  // docs: excluded pixels are mid grey
    expect_colour(png, x, 5, c.data(), kHalfLevel, "value v");
    expect_colour(png, x, 15, half, kHalfLevel, "half weight");
    expect_colour(png, x, 25, grey, kHalfLevel, "excluded");
  }
  // Beside the narrow image, the canvas is the legend's background, not white.
  const float background[3] = {0.15f, 0.15f, 0.15f};
  for (const int x : {w, 100, png.width - 1}) {
    for (const int y : {0, h / 2, h - 1}) expect_colour(png, x, y, background, kHalfLevel, "beside the image");
  }
  // The bar: half a font size (5 rows) under the image, 11 rows tall, from x = 11 (value 0) to x = 242 − 12 (1).
  const int bar_y = h + 5 + 5;
  expect_colour(png, 11, bar_y, &ends[0], kHalfLevel, "bar left");
  expect_colour(png, png.width - 12, bar_y, &ends[3], kHalfLevel, "bar right");
  expect_colour(png, 10, bar_y, background, kHalfLevel, "left of the bar");
  expect_colour(png, png.width - 11, bar_y, background, kHalfLevel, "right of the bar");
  // One white mark per tick, in the row under the bar.
  EXPECT_EQ(tick_marks(png, h + 5 + 11), static_cast<int>(info.ticks.size()));
  if (!font_found(11)) {
    expect_ticks(info.ticks, legend_ticks(8.5));
    GTEST_SKIP() << "no " << kLegendFont << " font (Debian: fonts-dejavu-core): labels not checked";
  }
  EXPECT_TRUE(info.labels_drawn);
  EXPECT_EQ(info.caption, "hours");
  // At 242 pixels "8.5 h" (tick at x = 230) would overlap "8" (x = 11 + 8/8.5·219 = 217): the 1-2-5 ticks only.
  expect_ticks(info.ticks, {0, 2, 4, 6, 8});
  expect_clear_edges(png, h, info.font_px);
  fs::remove_all(dir);
}

TEST(Legend, TheMaximumIsATickWhenItsLabelFits) {
  if (!font_found(20)) GTEST_SKIP() << "no " << kLegendFont << " font (Debian: fonts-dejavu-core)";
  const fs::path dir = fresh_folder("max_tick");
  const int w = 960, h = 4;  // font 960 / 48 = 20 px, bar 920 px wide
  ColorMappedImage image{w, h, std::vector<float>(w * h, 0.5f), {}};
  LegendOptions options;
  options.scale_max = 9.0;  // ticks 0, 2, .., 8 (at x = 20 + 8/9·919 = 837) and "9 h" at the bar's end (939)
  options.unit = "h";
  const LegendInfo info = write_color_mapped_image((dir / "map.png").string(), image, options);
  expect_ticks(info.ticks, {0, 2, 4, 6, 8, 9});
  const Image png = read_image((dir / "map.png").string());
  EXPECT_EQ(png.width, w);  // wide enough already
  EXPECT_EQ(tick_marks(png, h + 10 + 20), 6);
  expect_clear_edges(png, h, info.font_px);
  fs::remove_all(dir);
}

TEST(Legend, TheWidestCaptionThatFitsIsDrawnAndTheCanvasWidensForTheNarrowest) {
  if (!font_found(11)) GTEST_SKIP() << "no " << kLegendFont << " font (Debian: fonts-dejavu-core)";
  const fs::path dir = fresh_folder("caption");
  const int w = 40, h = 20;
  const ColorMappedImage image{w, h, std::vector<float>(w * h, 0.25f), {}};
  LegendOptions options;
  options.captions = {"a caption far too long for a strip of two hundred and twenty pixels at eleven",
                      "a caption that fits", "short"};
  LegendInfo info = write_color_mapped_image((dir / "a.png").string(), image, options);
  Image png = read_image((dir / "a.png").string());
  EXPECT_EQ(png.width, 242);
  EXPECT_EQ(info.strip_width, png.width - 2 * info.font_px);
  // The rule, measured independently: the widest candidate no wider than the strip.
  std::string expected;
  for (const std::string& c : options.captions) {
    const int width = text_width(c, info.font_px);
    if (width <= info.strip_width && (expected.empty() || width > text_width(expected, info.font_px))) expected = c;
  }
  EXPECT_EQ(expected, "a caption that fits");  // ~380 px and ~100 px against 220 px
  EXPECT_EQ(info.caption, expected);
  EXPECT_LE(text_width(info.caption, info.font_px), info.strip_width);
  expect_clear_edges(png, h, info.font_px);

  // No candidate fits 242 pixels: the canvas widens until the narrowest does, and that one is drawn.
  options.captions = {"this caption is too long for the narrowest canvas there is",
                      "and so is this one, by a good many pixels still"};
  info = write_color_mapped_image((dir / "b.png").string(), image, options);
  png = read_image((dir / "b.png").string());
  const int narrowest = std::min(text_width(options.captions[0], 11), text_width(options.captions[1], 11));
  ASSERT_GT(narrowest, 220);
  EXPECT_EQ(png.width, narrowest + 2 * info.font_px);
  EXPECT_EQ(text_width(info.caption, info.font_px), narrowest);
  EXPECT_LE(text_width(info.caption, info.font_px), info.strip_width);
  expect_clear_edges(png, h, info.font_px);
  fs::remove_all(dir);
}

TEST(Legend, ExrHoldsTheSameColoursAsLinearFloats) {
  const fs::path dir = fresh_folder("exr");
  const int w = 16, h = 8;
  ColorMappedImage image{w, h, std::vector<float>(w * h, 0.75f), std::vector<float>(w * h, 1.0f)};
  image.weights[3] = 0.0f;  // pixel (3, 0)
  write_color_mapped_image((dir / "map.exr").string(), image, {});
  const Image exr = read_image((dir / "map.exr").string());
  EXPECT_FALSE(exr.srgb_encoded);
  const std::vector<float> c = color_map_srgb({0.75f}, ColorMap::viridis);
  const float linear[3] = {srgb_decode(c[0]), srgb_decode(c[1]), srgb_decode(c[2])};
  const float grey[3] = {srgb_decode(0.5f), srgb_decode(0.5f), srgb_decode(0.5f)};
  expect_colour(exr, 5, 5, linear, 1e-6f, "value 0.75");  // float file: only float rounding
  expect_colour(exr, 3, 0, grey, 1e-6f, "excluded");
  fs::remove_all(dir);
}

TEST(Legend, BadInputIsAnErrorAndLeavesNoFile) {
  const fs::path dir = fresh_folder("errors");
  const ColorMappedImage good{4, 4, std::vector<float>(16, 0.5f), {}};
  EXPECT_THROW(write_color_mapped_image((dir / "a.bmpx").string(), good, {}), Error);
  LegendOptions zero;
  zero.scale_max = 0.0;
  EXPECT_THROW(write_color_mapped_image((dir / "a.png").string(), good, zero), Error);
  ColorMappedImage short_values = good;
  short_values.values.pop_back();
  EXPECT_THROW(write_color_mapped_image((dir / "a.png").string(), short_values, {}), Error);
  ColorMappedImage heavy = good;
  heavy.weights.assign(16, 1.5f);
  EXPECT_THROW(write_color_mapped_image((dir / "a.png").string(), heavy, {}), Error);
  ColorMappedImage nan = good;
  nan.values[7] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(write_color_mapped_image((dir / "a.png").string(), nan, {}), Error);
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace phongrt
