// PNG textures and compared images decoded by libpng (src/png_read.cpp): the values OpenImageIO's reader gives, for
// every layout PNG has, and errors that print nothing to stderr besides phongrt's own line.
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/texture_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace phongrt {
namespace {

// What a test PNG holds: its IHDR's colour type, bit depth and interlacing, a palette and tRNS where given.
struct Layout {
  std::string name;
  int colour_type = PNG_COLOR_TYPE_RGB, bit_depth = 8;
  bool interlaced = false, transparency = false;
};

int samples_per_pixel(int colour_type) {
  switch (colour_type) {
    case PNG_COLOR_TYPE_GRAY: return 1;
    case PNG_COLOR_TYPE_GRAY_ALPHA: return 2;
    case PNG_COLOR_TYPE_RGB: return 3;
    case PNG_COLOR_TYPE_RGB_ALPHA: return 4;
    default: return 1;  // palette indices
  }
}

void append(png_structp png, png_bytep data, size_t size) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + size);
}

// A 7×5 image of `layout` (odd sizes: Adam7's passes are uneven) whose samples run through their whole range.
std::vector<uint8_t> encode(const Layout& layout) {
  constexpr int kWidth = 7, kHeight = 5;
  std::vector<uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    ADD_FAILURE() << "libpng could not write " << layout.name;
    return {};
  }
  png_set_write_fn(png, &out, append, nullptr);
  png_set_IHDR(png, info, kWidth, kHeight, layout.bit_depth, layout.colour_type,
               layout.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  const int levels = 1 << layout.bit_depth;
  if (layout.colour_type == PNG_COLOR_TYPE_PALETTE) {
    std::vector<png_color> palette(levels);
    for (int i = 0; i < levels; ++i) {
      palette[i] = {static_cast<png_byte>(37 * i + 5), static_cast<png_byte>(255 - 11 * i), static_cast<png_byte>(i * i)};
    }
    png_set_PLTE(png, info, palette.data(), levels);
    if (layout.transparency) {
      std::vector<png_byte> alpha(levels);
      for (int i = 0; i < levels; ++i) alpha[i] = static_cast<png_byte>(255 - 40 * i);
      png_set_tRNS(png, info, alpha.data(), std::min(levels, 3), nullptr);  // entries past the list stay opaque
    }
  } else if (layout.transparency) {  // one colour (grey level) is transparent
    png_color_16 key{};
    key.gray = 1, key.red = 1, key.green = 2, key.blue = 3;
    png_set_tRNS(png, info, nullptr, 0, &key);
  }
  png_write_info(png, info);
  if (layout.bit_depth == 16) png_set_swap(png);  // the rows below are in native (little-endian) order
  // Packed rows: sample k of the image is (7 k + 3) mod levels.
  const int samples = samples_per_pixel(layout.colour_type);
  const size_t row_bytes = (static_cast<size_t>(kWidth) * samples * layout.bit_depth + 7) / 8;
  std::vector<std::vector<uint8_t>> rows(kHeight, std::vector<uint8_t>(row_bytes, 0));
  int k = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int s = 0; s < kWidth * samples; ++s, ++k) {
      int value = (7 * k + 3) % levels;
      if (layout.transparency && layout.colour_type != PNG_COLOR_TYPE_PALETTE && s % samples == 0 && s % 5 == 0) {
        value = 1;  // some pixels take the transparent key's first sample
      }
      if (layout.bit_depth == 16) {
        rows[y][2 * s] = static_cast<uint8_t>(value & 0xff), rows[y][2 * s + 1] = static_cast<uint8_t>(value >> 8);
      } else if (layout.bit_depth == 8) {
        rows[y][s] = static_cast<uint8_t>(value);
      } else {  // packed from the high bits
        const int bit = s * layout.bit_depth;
        rows[y][bit / 8] |= static_cast<uint8_t>(value << (8 - layout.bit_depth - bit % 8));
      }
    }
  }
  std::vector<png_bytep> pointers;
  for (auto& row : rows) pointers.push_back(row.data());
  png_write_image(png, pointers.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

// OpenImageIO's reading of `bytes`: its channel count and FLOAT samples (straight alpha, as texture_io asks).
std::vector<float> read_with_openimageio(const std::vector<uint8_t>& bytes, int& channels) {
  OIIO::Filesystem::IOMemReader reader(const_cast<uint8_t*>(bytes.data()), bytes.size());
  OIIO::Filesystem::IOProxy* proxy = &reader;
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  auto in = OIIO::ImageInput::open("memory.png", &config, proxy);
  if (!in) {
    ADD_FAILURE() << OIIO::geterror();
    return {};
  }
  const OIIO::ImageSpec& spec = in->spec();
  channels = spec.nchannels;
  std::vector<float> raw(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) << in->geterror();
  return raw;
}

TEST(PngTexture, EveryLayoutDecodesToOpenImageIosValues) {
  const std::vector<Layout> layouts = {
      {"grey 1-bit", PNG_COLOR_TYPE_GRAY, 1},          {"grey 2-bit", PNG_COLOR_TYPE_GRAY, 2},
      {"grey 4-bit", PNG_COLOR_TYPE_GRAY, 4},          {"grey 8-bit", PNG_COLOR_TYPE_GRAY, 8},
      {"grey 16-bit", PNG_COLOR_TYPE_GRAY, 16},        {"grey 8-bit, tRNS", PNG_COLOR_TYPE_GRAY, 8, false, true},
      {"grey+alpha 8-bit", PNG_COLOR_TYPE_GRAY_ALPHA, 8}, {"grey+alpha 16-bit", PNG_COLOR_TYPE_GRAY_ALPHA, 16},
      {"RGB 8-bit", PNG_COLOR_TYPE_RGB, 8},            {"RGB 16-bit", PNG_COLOR_TYPE_RGB, 16},
      {"RGB 8-bit, tRNS", PNG_COLOR_TYPE_RGB, 8, false, true},
      {"RGBA 8-bit", PNG_COLOR_TYPE_RGB_ALPHA, 8},     {"RGBA 16-bit", PNG_COLOR_TYPE_RGB_ALPHA, 16},
      {"palette 2-bit", PNG_COLOR_TYPE_PALETTE, 2},    {"palette 8-bit", PNG_COLOR_TYPE_PALETTE, 8},
      {"palette 4-bit, tRNS", PNG_COLOR_TYPE_PALETTE, 4, false, true},
      {"RGB 8-bit, Adam7", PNG_COLOR_TYPE_RGB, 8, true},
      {"palette 8-bit, tRNS, Adam7", PNG_COLOR_TYPE_PALETTE, 8, true, true},
  };
  for (const Layout& layout : layouts) {
    SCOPED_TRACE(layout.name);
    const std::vector<uint8_t> bytes = encode(layout);
    int channels = 0;
    const std::vector<float> raw = read_with_openimageio(bytes, channels);
    ASSERT_FALSE(raw.empty());
    const TextureSize size = probe_texture(bytes, "t");
    EXPECT_EQ(size.width, 7);
    EXPECT_EQ(size.height, 5);
    EXPECT_EQ(size.channels, channels);
    const Texture texture = decode_texture(bytes, "t", false);
    ASSERT_EQ(texture.texels.size(), raw.size() / channels);
    // texture_io's layouts: grey is (v, v, v), grey+alpha's alpha is channel 1, RGBA's channel 3; bit for bit.
    for (size_t i = 0; i < texture.texels.size(); ++i) {
      const float* p = &raw[i * channels];
      const bool grey = channels <= 2;
      const Vec4 expected(p[0], grey ? p[0] : p[1], grey ? p[0] : p[2],
                          channels == 2 ? p[1] : (channels == 4 ? p[3] : 1.0f));
      ASSERT_EQ(texture.texels[i], expected) << "texel " << i;
    }
  }
}

// `bytes` with a chunk inserted after IHDR (8-byte signature, then IHDR's 25 bytes): length, type, data, CRC.
std::vector<uint8_t> with_chunk_after_header(const std::vector<uint8_t>& bytes, const char* type,
                                              const std::vector<uint8_t>& data) {
  std::vector<uint8_t> chunk(12 + data.size());
  const auto put32 = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) chunk[at + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
  };
  put32(0, static_cast<uint32_t>(data.size()));
  std::copy_n(type, 4, chunk.begin() + 4);
  std::copy(data.begin(), data.end(), chunk.begin() + 8);
  put32(8 + data.size(), static_cast<uint32_t>(crc32(0, chunk.data() + 4, static_cast<uInt>(4 + data.size()))));
  std::vector<uint8_t> out(bytes.size() + chunk.size());
  std::copy_n(bytes.begin(), 33, out.begin());
  std::copy(chunk.begin(), chunk.end(), out.begin() + 33);
  std::copy(bytes.begin() + 33, bytes.end(), out.begin() + 33 + static_cast<std::ptrdiff_t>(chunk.size()));
  return out;
}

// Runs `read`, which must throw, with stderr captured: its Error names `file`, says "cannot decode PNG: …" on one
// line, and nothing else reaches stderr.
template <class Read>
void expect_one_line_png_error(Read read, const std::string& file) {
  testing::internal::CaptureStderr();
  try {
    read();
    ADD_FAILURE() << "decoded";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.message().rfind("cannot decode PNG: ", 0), 0u) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(PngTexture, CorruptAndDubiousFilesPrintNothingToStderr) {
  const std::vector<uint8_t> good = encode({"RGBA 8-bit", PNG_COLOR_TYPE_RGB_ALPHA, 8});
  std::vector<uint8_t> bad_data = good;
  bad_data[bad_data.size() - 20] ^= 0x5a;  // inside IDAT (its CRC no longer matches)
  std::vector<uint8_t> truncated(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2));
  std::vector<uint8_t> bad_header = good;
  bad_header[16] = 0xff;  // the width's top byte: IHDR's CRC fails, and the width would be absurd
  std::vector<uint8_t> bad_signature = good;
  bad_signature[5] ^= 0xff;  // "\x89PNG" kept, the rest of the signature broken
  for (const auto& input : std::vector<std::pair<std::string, std::vector<uint8_t>>>{
           {"corrupt data", bad_data}, {"truncated", truncated}, {"corrupt header", bad_header},
           {"bad signature", bad_signature}}) {
    SCOPED_TRACE(input.first);
    expect_one_line_png_error([&] { decode_texture(input.second, "tex.png", true); }, "tex.png");
  }
  // An ICC profile libpng rejects (too short) is a warning: the image decodes, silently.
  std::vector<uint8_t> profile(40, 7);
  std::vector<uint8_t> compressed(compressBound(profile.size()));
  uLongf compressed_size = compressed.size();
  ASSERT_EQ(compress(compressed.data(), &compressed_size, profile.data(), profile.size()), Z_OK);
  std::vector<uint8_t> iccp(3 + compressed_size, 0);  // profile name "x", its terminator, compression method 0
  iccp[0] = 'x';
  std::copy_n(compressed.begin(), compressed_size, iccp.begin() + 3);
  const std::vector<uint8_t> dubious = with_chunk_after_header(good, "iCCP", iccp);
  testing::internal::CaptureStderr();
  const Texture texture = decode_texture(dubious, "tex.png", false);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(texture.texels, decode_texture(good, "tex.png", false).texels);
  // From a file: the same one line, naming the file.
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("phongrt_corrupt_" + std::to_string(::getpid()) + ".png");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bad_data.data()),
                                              static_cast<std::streamsize>(bad_data.size()));
  expect_one_line_png_error([&] { load_texture(path.string(), true); }, path.string());
  fs::remove(path);
}

TEST(PngImage, ReadImageGivesOpenImageIosPixelsAndCorruptFilesOneLine) {
  // read_image (phongrt compare's reader): libpng's samples, OpenImageIO's metadata and conversion.
  namespace fs = std::filesystem;
  const fs::path path = fs::temp_directory_path() / ("phongrt_read_" + std::to_string(::getpid()) + ".png");
  const auto write = [&](const std::vector<uint8_t>& bytes) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                static_cast<std::streamsize>(bytes.size()));
  };
  for (const Layout& layout : std::vector<Layout>{{"RGBA 8-bit", PNG_COLOR_TYPE_RGB_ALPHA, 8},
                                                  {"grey 16-bit", PNG_COLOR_TYPE_GRAY, 16},
                                                  {"grey+alpha 8-bit", PNG_COLOR_TYPE_GRAY_ALPHA, 8},
                                                  {"palette 4-bit, tRNS", PNG_COLOR_TYPE_PALETTE, 4, false, true}}) {
    SCOPED_TRACE(layout.name);
    const std::vector<uint8_t> bytes = encode(layout);
    write(bytes);
    int channels = 0;
    const std::vector<float> expected = read_with_openimageio(bytes, channels);
    const Image image = read_image(path.string());
    EXPECT_EQ(image.width, 7);
    EXPECT_EQ(image.height, 5);
    EXPECT_EQ(image.channels, channels);
    EXPECT_EQ(image.channel_names.size(), static_cast<size_t>(channels));
    EXPECT_TRUE(image.srgb_encoded);
    EXPECT_EQ(image.pixels, expected);
  }
  std::vector<uint8_t> corrupt = encode({"RGB 8-bit", PNG_COLOR_TYPE_RGB, 8});
  corrupt[corrupt.size() - 20] ^= 0x5a;  // inside IDAT
  write(corrupt);
  expect_one_line_png_error([&] { read_image(path.string()); }, path.string());
  fs::remove(path);
}

}  // namespace
}  // namespace phongrt
