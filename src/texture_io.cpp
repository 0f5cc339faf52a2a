// texture_io.cpp — texture decoding through OpenImageIO, from files or memory.
#include "phongrt/texture_io.h"

#include "phongrt/error.h"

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
  if (int64_t(spec.width) * spec.height > kMaxTextureTexels) {
    throw Error(label, "", "texture of " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                               " texels exceeds the limit of " + std::to_string(kMaxTextureTexels));
  }
  return in;
}

Texture read_texels(OIIO::ImageInput& in, const std::string& label, bool srgb) {
  const OIIO::ImageSpec& spec = in.spec();
  const int channels = spec.nchannels;
  std::vector<float> raw(static_cast<size_t>(spec.width) * spec.height * channels);
  if (!in.read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) {
    throw Error(label, "", "cannot decode image: " + in.geterror());
  }
  Texture texture;
  texture.name = label;
  texture.width = spec.width;
  texture.height = spec.height;
  texture.texels.resize(static_cast<size_t>(spec.width) * spec.height);
  // Grey, grey+alpha, RGB, RGBA (more channels: the first four). Alpha is never sRGB-encoded.
  const int alpha = spec.alpha_channel >= 0 ? spec.alpha_channel : (channels == 2 ? 1 : (channels >= 4 ? 3 : -1));
  const auto decode = [srgb](float v) { return srgb ? srgb_decode(std::clamp(v, 0.0f, 1.0f)) : v; };
  for (size_t i = 0; i < texture.texels.size(); ++i) {
    const float* p = &raw[i * channels];
    const bool grey = channels <= 2;
    const float r = p[0], g = grey ? p[0] : p[1], b = grey ? p[0] : p[2];
    texture.texels[i] = Vec4(decode(r), decode(g), decode(b), alpha >= 0 ? p[alpha] : 1.0f);
  }
  return texture;
}

}  // namespace

Texture load_texture(const std::string& path, bool srgb) {
  auto in = open_input(path, path, nullptr);
  return read_texels(*in, path, srgb);
}

Texture decode_texture(std::span<const uint8_t> bytes, const std::string& name, bool srgb) {
  const std::string filename = name_for_bytes(bytes);
  if (filename.empty()) throw Error(name, "", "unrecognised image data (not PNG, JPEG, ...)");
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = open_input(name, filename, &reader);
  return read_texels(*in, name, srgb);
}

TextureSize probe_texture(const std::string& path) {
  auto in = open_input(path, path, nullptr);
  return {in->spec().width, in->spec().height, in->spec().nchannels};
}

TextureSize probe_texture(std::span<const uint8_t> bytes, const std::string& name) {
  const std::string filename = name_for_bytes(bytes);
  if (filename.empty()) throw Error(name, "", "unrecognised image data (not PNG, JPEG, ...)");
  OIIO::Filesystem::IOMemReader reader(bytes.data(), bytes.size());
  auto in = open_input(name, filename, &reader);
  return {in->spec().width, in->spec().height, in->spec().nchannels};
}

}  // namespace phongrt
