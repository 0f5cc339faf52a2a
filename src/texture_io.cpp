// texture_io.cpp — texture decoding, from files or memory: PNG by libpng (png_read.h), every other format through
// OpenImageIO.
#include "phongrt/texture_io.h"

#include "phongrt/error.h"
#include "png_read.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <memory>

namespace phongrt {
namespace {

// OpenImageIO chooses a reader by file name; for bytes in memory, name them by their magic number.
std::string name_for_bytes(std::span<const uint8_t> b) {
  const auto starts = [&](std::initializer_list<uint8_t> magic) {
    if (b.size() < magic.size()) return false;
    size_t i = 0;
    for (uint8_t m : magic) {
      if (b[i++] != m) return false;
    }
    return true;
  };
  if (starts({0x89, 'P', 'N', 'G'})) return "memory.png";
  if (starts({0xff, 0xd8, 0xff})) return "memory.jpg";
  if (starts({'R', 'I', 'F', 'F'})) return "memory.webp";
  if (starts({'B', 'M'})) return "memory.bmp";
  if (starts({'G', 'I', 'F'})) return "memory.gif";
  if (starts({'I', 'I', '*', 0}) || starts({'M', 'M', 0, '*'})) return "memory.tif";
  if (starts({0x76, 0x2f, 0x31, 0x01})) return "memory.exr";
  return "";
}

bool is_png_name(const std::string& filename) { return filename == "memory.png"; }

void check_size(const std::string& label, int64_t width, int64_t height) {
  if (width * height > kMaxTextureTexels) {
    throw Error(label, "", "texture of " + std::to_string(width) + "x" + std::to_string(height) +
                               " texels exceeds the limit of " + std::to_string(kMaxTextureTexels));
  }
}

std::unique_ptr<OIIO::ImageInput> open_input(const std::string& label, const std::string& filename,
                                             OIIO::Filesystem::IOProxy* proxy) {
  // Texels as stored: PNG (and glTF) alpha is straight, and OpenImageIO would otherwise premultiply the colour by it.
  // (With a configuration, OpenImageIO 2.4 takes the proxy from it: the argument alone is not used.)
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  if (proxy) config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  auto in = OIIO::ImageInput::open(filename, &config, proxy);
  if (!in) throw Error(label, "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1) {
    throw Error(label, "", "unsupported image layout");
  }
  check_size(label, spec.width, spec.height);
  return in;
}

// The texture of `raw`, `channels` floats a texel as OpenImageIO converts them (integers scaled to [0, 1]).
// `alpha_channel` < 0: the alpha of grey+alpha and RGBA layouts.
Texture make_texture(const std::string& label, int width, int height, int channels, int alpha_channel,
                     const std::vector<float>& raw, bool srgb) {
  Texture texture;
  texture.name = label;
  texture.width = width;
  texture.height = height;
  texture.texels.resize(static_cast<size_t>(width) * height);
  // Grey, grey+alpha, RGB, RGBA (more channels: the first four). Alpha is never sRGB-encoded.
  const int alpha = alpha_channel >= 0 ? alpha_channel : (channels == 2 ? 1 : (channels >= 4 ? 3 : -1));
  const auto decode = [srgb](float v) { return srgb ? srgb_decode(std::clamp(v, 0.0f, 1.0f)) : v; };
  for (size_t i = 0; i < texture.texels.size(); ++i) {
    const float* p = &raw[i * channels];
    const bool grey = channels <= 2;
    const float r = p[0], g = grey ? p[0] : p[1], b = grey ? p[0] : p[2];
    texture.texels[i] = Vec4(decode(r), decode(g), decode(b), alpha >= 0 ? p[alpha] : 1.0f);
  }
  return texture;
}

Texture read_texels(OIIO::ImageInput& in, const std::string& label, bool srgb) {
  const OIIO::ImageSpec& spec = in.spec();
  std::vector<float> raw(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, raw.data())) {
    throw Error(label, "", "cannot decode image: " + in.geterror());
  }
  return make_texture(label, spec.width, spec.height, spec.nchannels, spec.alpha_channel, raw, srgb);
}

TextureSize probe_png(const png_read::Input& input) {
  const png_read::Header header = png_read::read_header(input);
  check_size(input.label, header.width, header.height);
  return {header.width, header.height, header.channels};
}

// A PNG by libpng, with the values OpenImageIO's reader gives.
Texture decode_png(const png_read::Input& input, bool srgb) {
  probe_png(input);  // the size limit, before the samples are allocated
  const png_read::Samples samples = png_read::read_samples(input);
  std::vector<float> raw(static_cast<size_t>(samples.width) * samples.height * samples.channels);
  png_read::convert_to_float(samples, raw.data());
  return make_texture(input.label, samples.width, samples.height, samples.channels, -1, raw, srgb);
}

}  // namespace

Texture load_texture(const std::string& path, bool srgb) {
  if (png_read::is_png_file(path)) return decode_png({{}, path, path}, srgb);
  auto in = open_input(path, path, nullptr);
  return read_texels(*in, path, srgb);
}

Texture decode_texture(std::span<const uint8_t> bytes, const std::string& name, bool srgb) {
  const std::string filename = name_for_bytes(bytes);
  if (filename.empty()) throw Error(name, "", "unrecognised image data (not PNG, JPEG, ...)");
  if (is_png_name(filename)) return decode_png({bytes, "", name}, srgb);
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = open_input(name, filename, &reader);
  return read_texels(*in, name, srgb);
}

TextureSize probe_texture(const std::string& path) {
  if (png_read::is_png_file(path)) return probe_png({{}, path, path});
  auto in = open_input(path, path, nullptr);
  return {in->spec().width, in->spec().height, in->spec().nchannels};
}

TextureSize probe_texture(std::span<const uint8_t> bytes, const std::string& name) {
  const std::string filename = name_for_bytes(bytes);
  if (filename.empty()) throw Error(name, "", "unrecognised image data (not PNG, JPEG, ...)");
  if (is_png_name(filename)) return probe_png({bytes, "", name});
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = open_input(name, filename, &reader);
  return {in->spec().width, in->spec().height, in->spec().nchannels};
}

}  // namespace phongrt
