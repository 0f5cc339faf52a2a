// colormap.cpp — colour maps through OpenImageIO, encoded for display.
#include "phongrt/colormap.h"

#include "phongrt/error.h"
#include "phongrt/math.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <string>

namespace phongrt {

std::string_view color_map_name(ColorMap map) {
  switch (map) {
    case ColorMap::magma:
      return "magma";
    case ColorMap::inferno:
      return "inferno";
    case ColorMap::turbo:
      return "turbo";
    case ColorMap::viridis:
    default:
      return "viridis";
  }
}

std::vector<float> color_map_srgb(const std::vector<float>& values, ColorMap map) {
  if (values.empty()) return {};
  std::vector<float> clamped(values.size());
  std::transform(values.begin(), values.end(), clamped.begin(), [](float v) { return std::clamp(v, 0.0f, 1.0f); });
  OIIO::ImageBuf src(OIIO::ImageSpec(static_cast<int>(values.size()), 1, 1, OIIO::TypeDesc::FLOAT));
  src.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, clamped.data());
  const OIIO::ImageBuf mapped = OIIO::ImageBufAlgo::color_map(src, 0, std::string(color_map_name(map)));
  if (mapped.has_error() || mapped.nchannels() != 3) {
    throw Error("", "colour map", "cannot apply the colour map: " + mapped.geterror());
  }
  std::vector<float> rgb(values.size() * 3);
  mapped.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, rgb.data());
  for (float& v : rgb) v = srgb_encode(std::clamp(v, 0.0f, 1.0f));
  return rgb;
}

}  // namespace phongrt
