// phongrt/legend.h — false-colour images with a legend: per-pixel values through a colour map (colormap.h),
// blended with grey by a per-pixel weight, above a strip holding the colour bar, 1-2-5 ticks in the caller's
// unit and the widest caption that fits. The compare heatmap and the sun-hours map are both drawn by it.
#pragma once

#include "phongrt/colormap.h"

#include <string>
#include <utility>
#include <vector>

namespace phongrt {

/// The font the legend is labelled with (Debian: fonts-dejavu-core); OpenImageIO finds it in the system's
/// font folders.
inline constexpr const char* kLegendFont = "DejaVuSans";

/// Display-encoded (sRGB) grey levels of the canvas: the legend strip and any canvas beside a narrow image,
/// and the pixels of weight 0 ("not compared", "sees no surface").
inline constexpr float kLegendBackground = 0.15f;
inline constexpr float kExcludedGrey = 0.5f;

/// The image part: row-major values and weights, row 0 at the top.
struct ColorMappedImage {
  int width = 0, height = 0;
  std::vector<float> values;   ///< the colour-map coordinate: 0 = the map's first colour, 1 its last (clamped)
  std::vector<float> weights;  ///< in [0, 1]: weight·colour + (1 − weight)·grey, 0 = excluded; empty = all 1
};

struct LegendOptions {
  ColorMap color_map = ColorMap::viridis;
  double scale_max = 1.0;  ///< the value, in the caller's unit, that 1 (the bar's right end) stands for; > 0
  std::string unit;        ///< appended to the last tick label ("h"); "" = none
  std::vector<std::string> captions;  ///< candidates: the widest that fits the strip is drawn under the bar
  std::vector<std::pair<std::string, std::string>> metadata;  ///< header attributes (PNG text chunks, EXR)
};

struct LegendInfo {
  bool labels_drawn = false;  ///< false when the font is missing: bar and tick marks only, no text
  int font_px = 0;            ///< the labels' nominal font size
  int strip_width = 0;        ///< room for the caption: the canvas width less a font size on each side
  std::string caption;        ///< the caption drawn; "" when none
  std::vector<double> ticks;  ///< the values marked under the bar, in the caller's unit, left to right
};

/// Tick values for [0, max]: the multiples of the smallest step of 1, 2 or 5 × 10^k that splits max into
/// at most `max_intervals` (1..1000) intervals, from 0 up to max (a tick at max when it is a multiple); {0}
/// for max ≤ 0.
std::vector<double> legend_ticks(double max, int max_intervals = 6);

/// Writes `image` through the colour map with the legend strip below it, atomically: 8-bit sRGB for PNG,
/// JPEG and TIFF, the same colours as linear floats for EXR. The image keeps its pixel coordinates (top left
/// of the canvas); a canvas widened for the legend is filled with the legend background. Throws Error.
LegendInfo write_color_mapped_image(const std::string& path, const ColorMappedImage& image,
                                    const LegendOptions& options);

}  // namespace phongrt
