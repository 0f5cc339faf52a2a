// phongrt/colormap.h — the perceptually ordered colour maps of the false-colour outputs (the compare heatmap,
// the sun-hours map), through OpenImageIO's ImageBufAlgo::color_map.
#pragma once

#include <string_view>
#include <vector>

namespace phongrt {

enum class ColorMap { viridis, magma, inferno, turbo };

/// OpenImageIO's name of the map: "viridis", "magma", "inferno", "turbo".
std::string_view color_map_name(ColorMap map);

/// The map's colours for `values` in [0, 1] (clamped), sRGB-encoded, three floats per value. OpenImageIO
/// gives the maps in linear light (viridis starts at 0.058, the linear value of 0.267): they are encoded here
/// so that a PNG shows the published colours. Throws Error when OpenImageIO cannot apply the map.
std::vector<float> color_map_srgb(const std::vector<float>& values, ColorMap map);

}  // namespace phongrt
