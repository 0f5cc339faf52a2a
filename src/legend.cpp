// legend.cpp — the colour-mapped image with its legend strip: canvas layout, the colour bar, 1-2-5 ticks,
// label placement that never overlaps or leaves the canvas, the caption choice, text through OpenImageIO's
// render_text, and the atomic PNG / EXR write.
#include "phongrt/legend.h"

#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/math.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace phongrt {
namespace {

// Relative slack of the 1-2-5 rule's divisions: max / step is computed in floating point, so 1.2 / 0.2 reads
// 5.999999999999999; 1e-9 is far above that rounding and far below any real difference of two steps.
constexpr double kStepSlack = 1e-9;
// A tick sits at max when max is within this share of a multiple of the step: a maximum taken from floats
// (0.9f − 0.5f = 0.39999998) still gets its tick at 0.4. Float rounding is 6e-8; 1e-6 covers it.
constexpr double kTickAtMaxSlack = 1e-6;

// The label font size: grows with the image, 11 to 20 pixels (readable at 320 px, not huge at 4K).
int legend_font_px(int image_width) { return std::clamp(image_width / 48, 11, 20); }

// A step of the 1-2-5 rule: mantissa × 10^exponent.
struct TickStep {
  int mantissa = 1;  // 1, 2 or 5
  int exponent = 0;
  double value() const { return mantissa * std::pow(10.0, exponent); }
  // i steps, computed so that 3 × 0.2 is 0.6 and not 0.6000000000000001.
  double times(int i) const {
    return exponent >= 0 ? i * mantissa * std::pow(10.0, exponent) : (i * mantissa) / std::pow(10.0, -exponent);
  }
};

std::optional<TickStep> tick_step(double max, int max_intervals) {
  if (!(max > 0.0) || !std::isfinite(max)) return std::nullopt;
  max_intervals = std::clamp(max_intervals, 1, 1000);  // a legend has a handful of ticks, never millions
  TickStep step{1, static_cast<int>(std::floor(std::log10(max / max_intervals)))};
  for (;;) {
    for (const int m : {1, 2, 5}) {
      step.mantissa = m;
      if (max / step.value() <= max_intervals * (1.0 + kStepSlack)) return step;
    }
    ++step.exponent;
  }
}

// Decimal text of a value without trailing zeros ("0.2", "6.25", "10"); the shortest general form for
// magnitudes where fixed notation would run long.
std::string format_tick(double value, int decimals) {
  if (value != 0.0 && (std::abs(value) >= 1e9 || decimals > 9)) return fmt::format("{:.4g}", value);
  std::string text = fmt::format("{:.{}f}", value, std::max(decimals, 0));
  if (text.find('.') != std::string::npos) {
    while (text.back() == '0') text.pop_back();
    if (text.back() == '.') text.pop_back();
  }
  return text == "-0" ? "0" : text;
}

// The ink extent of a text in the legend font: left edge and width relative to the pen position.
struct TextBox {
  int xbegin = 0, width = 0, yend = 0;
};

std::optional<TextBox> measure(const std::string& text, int font_px) {
  const OIIO::ROI roi = OIIO::ImageBufAlgo::text_size(text, font_px, kLegendFont);
  if (!roi.defined()) return std::nullopt;
  return TextBox{roi.xbegin, roi.width(), roi.yend};
}

// One tick label placed in the strip: its number centred on the tick, the unit (if any) after it.
struct Label {
  double value = 0.0;
  int tick_x = 0;
  std::string text;
  TextBox box;
  int left = 0;  // ink's left edge in the canvas
};

// The horizontal frame of the strip, in canvas pixels.
struct Strip {
  int canvas_width = 0, bar_left = 0, bar_width = 0, font_px = 0;
  double scale_max = 1.0;
  int tick_x(double value) const {
    const int x = bar_left + static_cast<int>(std::lround(value / scale_max * (bar_width - 1)));
    return std::clamp(x, bar_left, bar_left + bar_width - 1);
  }
  int label_margin() const { return font_px / 3; }  // labels keep this far from the canvas edges
  int label_gap() const { return font_px / 2; }     // and this far from each other
};

std::optional<Label> make_label(const Strip& strip, double value, const std::string& number, const std::string& unit) {
  const std::string text = unit.empty() ? number : number + " " + unit;
  const std::optional<TextBox> number_box = measure(number, strip.font_px);
  const std::optional<TextBox> text_box = measure(text, strip.font_px);
  if (!number_box || !text_box) return std::nullopt;
  Label label{value, strip.tick_x(value), text, *text_box, 0};
  label.left = label.tick_x - number_box->width / 2;
  const int lowest = strip.label_margin(), highest = strip.canvas_width - strip.label_margin() - text_box->width;
  label.left = std::clamp(label.left, lowest, std::max(lowest, highest));
  return label;
}

// True when the labels lie inside the canvas, in order, each at least the gap after the previous one.
bool labels_fit(const Strip& strip, const std::vector<Label>& labels) {
  int previous_end = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    const Label& l = labels[i];
    if (l.left < strip.label_margin() || l.left + l.box.width > strip.canvas_width - strip.label_margin()) return false;
    if (i > 0 && l.left < previous_end + strip.label_gap()) return false;
    previous_end = l.left + l.box.width;
  }
  return true;
}

// The labelled ticks: the 1-2-5 ticks of the finest step (at most six intervals) whose labels all fit, the
// maximum as one more tick when it is not a multiple and its label fits after the others, the unit on the
// last label. Coarser steps are tried until the labels fit; with none, the labels that fit are kept.
std::vector<Label> layout_labels(const Strip& strip, const std::string& unit) {
  const double max = strip.scale_max;
  std::vector<Label> best;
  for (int intervals = 6; intervals >= 1; --intervals) {
    const std::optional<TickStep> step = tick_step(max, intervals);
    if (!step) break;
    const int decimals = -step->exponent;
    std::vector<Label> nice;
    for (const double value : legend_ticks(max, intervals)) {
      const std::optional<Label> label = make_label(strip, value, format_tick(value, decimals), "");
      if (!label) return {};
      nice.push_back(*label);
    }
    const bool max_is_tick = std::abs(nice.back().value - max) <= kTickAtMaxSlack * max;
    std::vector<Label> candidates[2];  // with the maximum as its own tick; with the unit on the last nice tick
    if (!max_is_tick) {
      if (const std::optional<Label> top = make_label(strip, max, format_tick(max, decimals + 2), unit)) {
        candidates[0] = nice;
        candidates[0].push_back(*top);
      }
    }
    const std::optional<Label> last = make_label(strip, nice.back().value, nice.back().text, unit);
    if (last) {
      candidates[1] = nice;
      candidates[1].back() = *last;
    }
    for (const std::vector<Label>& labels : candidates) {
      if (!labels.empty() && labels_fit(strip, labels)) return labels;
    }
    if (best.empty()) best = candidates[1];
  }
  // Nothing fits (a canvas far too narrow for its numbers): keep the last label, then those that fit.
  if (best.empty()) return best;
  std::vector<Label> kept;
  const Label final_label = best.back();
  for (size_t i = 0; i + 1 < best.size(); ++i) {
    std::vector<Label> trial = kept;
    trial.push_back(best[i]);
    trial.push_back(final_label);
    if (labels_fit(strip, trial)) kept.push_back(best[i]);
  }
  kept.push_back(final_label);
  if (!labels_fit(strip, kept)) kept.clear();
  return kept;
}

void check_image(const std::string& path, const ColorMappedImage& image, const LegendOptions& options) {
  const size_t pixels = static_cast<size_t>(std::max(image.width, 0)) * static_cast<size_t>(std::max(image.height, 0));
  if (pixels == 0 || image.values.size() != pixels || (!image.weights.empty() && image.weights.size() != pixels)) {
    throw Error(path, "", "the false-colour image has no pixels, or its size, values and weights disagree",
                ErrorKind::output);
  }
  if (!(options.scale_max > 0.0) || !std::isfinite(options.scale_max)) {
    throw Error(path, "", "the legend's scale maximum must be a finite number > 0", ErrorKind::output);
  }
  for (size_t p = 0; p < pixels; ++p) {
    const float w = image.weights.empty() ? 1.0f : image.weights[p];
    if (!std::isfinite(image.values[p]) || !(w >= 0.0f && w <= 1.0f)) {
      throw Error(path, fmt::format("pixel ({}, {})", p % image.width, p / image.width),
                  "value not finite or weight outside [0, 1]", ErrorKind::output);
    }
  }
}

}  // namespace

std::vector<double> legend_ticks(double max, int max_intervals) {
  const std::optional<TickStep> step = tick_step(max, max_intervals);
  if (!step) return {0.0};
  const int count = static_cast<int>(std::floor(max / step->value() * (1.0 + kTickAtMaxSlack)));
  std::vector<double> ticks;
  for (int i = 0; i <= count; ++i) ticks.push_back(step->times(i));
  return ticks;
}

LegendInfo write_color_mapped_image(const std::string& path, const ColorMappedImage& image,
                                    const LegendOptions& options) {
  const ImageFormat format = image_format_for(path);
  check_image(path, image, options);
  const int width = image.width, height = image.height;
  LegendInfo info;
  info.font_px = legend_font_px(width);
  const int font_px = info.font_px;
  info.labels_drawn = measure("0", font_px).has_value();

  // Canvas width: the image, at least 22 font sizes (five labels and a short caption), and wide enough for
  // the narrowest caption. The bar and the caption keep a font size from either edge.
  std::vector<std::optional<TextBox>> caption_boxes;
  int canvas_width = std::max(width, 22 * font_px);
  if (info.labels_drawn) {
    int narrowest = -1;
    for (const std::string& caption : options.captions) {
      caption_boxes.push_back(measure(caption, font_px));
      if (caption_boxes.back() && (narrowest < 0 || caption_boxes.back()->width < narrowest)) {
        narrowest = caption_boxes.back()->width;
      }
    }
    if (narrowest >= 0) canvas_width = std::max(canvas_width, narrowest + 2 * font_px);
  }
  info.strip_width = canvas_width - 2 * font_px;

  // The widest caption that fits the strip.
  std::optional<TextBox> caption_box;
  for (size_t i = 0; i < caption_boxes.size(); ++i) {
    const std::optional<TextBox>& box = caption_boxes[i];
    if (box && box->width <= info.strip_width && (!caption_box || box->width > caption_box->width)) {
      caption_box = box;
      info.caption = options.captions[i];
    }
  }

  // Rows of the strip, in font sizes: half a gap, the bar, the tick marks, the labels, the caption.
  const int gap = font_px / 2, bar_top = height + gap, bar_height = font_px, tick_length = font_px / 3;
  const int label_baseline = bar_top + bar_height + tick_length + font_px + 1;
  const int caption_baseline = label_baseline + font_px * 3 / 2;
  int canvas_height = (caption_box ? caption_baseline : label_baseline) + gap + font_px / 3;
  if (caption_box) canvas_height = std::max(canvas_height, caption_baseline + caption_box->yend + 1);
  const Strip strip{canvas_width, font_px, canvas_width - 2 * font_px, font_px, options.scale_max};

  // Everything is drawn in display-encoded values: colour-map output is sRGB-encoded already.
  std::vector<float> canvas(static_cast<size_t>(canvas_width) * canvas_height * 3, kLegendBackground);
  const auto put = [&](int x, int y, const float* rgb) {
    std::copy(rgb, rgb + 3, &canvas[(static_cast<size_t>(y) * canvas_width + x) * 3]);
  };

  // The image: weight·colour + (1 − weight)·grey, at its own pixel coordinates.
  const std::vector<float> colours = color_map_srgb(image.values, options.color_map);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t p = static_cast<size_t>(y) * width + x;
      const float w = image.weights.empty() ? 1.0f : image.weights[p];
      float rgb[3];
      for (int c = 0; c < 3; ++c) rgb[c] = w * colours[p * 3 + c] + (1.0f - w) * kExcludedGrey;
      put(x, y, rgb);
    }
  }

  // The colour bar: the map over [0, 1] from left to right.
  std::vector<float> ramp(strip.bar_width);
  for (int i = 0; i < strip.bar_width; ++i) ramp[i] = strip.bar_width > 1 ? i / float(strip.bar_width - 1) : 0.0f;
  const std::vector<float> bar = color_map_srgb(ramp, options.color_map);
  for (int y = bar_top; y < bar_top + bar_height; ++y) {
    for (int i = 0; i < strip.bar_width; ++i) put(strip.bar_left + i, y, &bar[static_cast<size_t>(i) * 3]);
  }

  // Ticks: labelled ones when the font is there, else the plain 1-2-5 ticks.
  std::vector<Label> labels;
  if (info.labels_drawn) labels = layout_labels(strip, options.unit);
  if (labels.empty()) {
    for (const double value : legend_ticks(options.scale_max)) labels.push_back(Label{value, strip.tick_x(value), "", {}, 0});
  }
  const float white[3] = {1.0f, 1.0f, 1.0f};
  const int tick_width = std::max(1, font_px / 10);
  for (const Label& label : labels) {
    info.ticks.push_back(label.value);
    const int x0 = std::clamp(label.tick_x - tick_width / 2, strip.bar_left, strip.bar_left + strip.bar_width - tick_width);
    for (int y = bar_top + bar_height; y < bar_top + bar_height + tick_length; ++y) {
      for (int x = x0; x < x0 + tick_width; ++x) put(x, y, white);
    }
  }

  // The text, placed by its ink: render_text's pen goes at (ink left − xbegin, baseline).
  OIIO::ImageBuf canvas_buf(OIIO::ImageSpec(canvas_width, canvas_height, 3, OIIO::TypeDesc::FLOAT), canvas.data());
  const auto draw = [&](int ink_left, const TextBox& box, int baseline, const std::string& text) {
    return OIIO::ImageBufAlgo::render_text(canvas_buf, ink_left - box.xbegin, baseline, text, font_px, kLegendFont,
                                           white);
  };
  if (info.labels_drawn) {
    for (const Label& label : labels) {
      if (!label.text.empty()) info.labels_drawn &= draw(label.left, label.box, label_baseline, label.text);
    }
    if (caption_box) info.labels_drawn &= draw(strip.bar_left, *caption_box, caption_baseline, info.caption);
  }
  if (!info.labels_drawn) info.caption.clear();
  OIIO::geterror();  // a failed font lookup leaves a global error message: clear it

  const bool is_float = format == ImageFormat::exr;
  if (is_float) {
    for (float& v : canvas) v = srgb_decode(v);
  }
  write_atomically(path, [&](const std::string& temp) {
    OIIO::ImageSpec spec(canvas_width, canvas_height, 3, is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", is_float ? "Linear" : "sRGB");
    spec.attribute("Software", "phongrt");
    for (const auto& [name, value] : options.metadata) spec.attribute(name, value);
    auto out = OIIO::ImageOutput::create(temp);
    if (!out) throw Error(path, "", "cannot create an image writer: " + OIIO::geterror(), ErrorKind::output);
    if (!out->open(temp, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, canvas.data()) || !out->close()) {
      throw Error(path, "", "cannot write: " + out->geterror(), ErrorKind::output);
    }
  });
  return info;
}

}  // namespace phongrt
