// compare.cpp — image comparison: channel selection and conversion to the comparison space, per-region
// error metrics through OpenImageIO's ImageBufAlgo::compare, SSIM (Wang et al. 2004), threshold checks,
// the JSON report and the error heatmap (drawn by legend.h).
#include "phongrt/compare.h"

#include "phongrt/error.h"
#include "phongrt/legend.h"
#include "phongrt/math.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <fmt/core.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>

namespace phongrt {
namespace {

// 8-bit values read as floats carry a rounding error of up to 2^-25 each, so an exact 2-level difference
// may read as 2/255 + 6e-8: an error counts as over the threshold only when it exceeds it by more than
// this. It is far below a 16-bit level (1.5e-5), so no real difference of stored values is lost.
constexpr double kThresholdSlack = 1e-6;

// Region codes of a pixel: not compared, in the lit (or only) region, in the shadowed region.
constexpr uint8_t kExcluded = 0, kLit = 1, kShadowed = 2;

std::string size_text(const Image& image) { return fmt::format("{}x{}", image.width, image.height); }

// An Image whose fields agree with each other (read_image's always do; hand-built ones may not).
void check_layout(const Image& image, const std::string& file) {
  const size_t pixels = static_cast<size_t>(std::max(image.width, 0)) * static_cast<size_t>(std::max(image.height, 0));
  if (pixels == 0 || image.channels <= 0 || image.pixels.size() != pixels * image.channels ||
      image.channel_names.size() != static_cast<size_t>(image.channels)) {
    throw Error(file, "", "image has no pixels, or its size, channels and data disagree");
  }
}

int find_channel(const Image& image, const std::string& name) {
  for (int c = 0; c < static_cast<int>(image.channel_names.size()); ++c) {
    if (image.channel_names[c] == name) return c;
  }
  return -1;
}

// The image's channel names for an error message, at most 16 of them.
std::string channel_list(const Image& image) {
  std::string text;
  const size_t shown = std::min<size_t>(image.channel_names.size(), 16);
  for (size_t c = 0; c < shown; ++c) text += (c ? ", " : "") + image.channel_names[c];
  if (image.channel_names.size() > shown) text += fmt::format(", ... ({} in all)", image.channel_names.size());
  return text;
}

bool is_default_selection(const ChannelSelection& selection) {
  return selection.layer.empty() && selection.channels == std::vector<std::string>{"R", "G", "B"};
}

// The indices of the selected channels in `image`; throws naming `file` when one is missing.
std::vector<int> resolve_channels(const Image& image, const ChannelSelection& selection, const std::string& file) {
  if (!selection.layer.empty()) {
    const int whole = find_channel(image, selection.layer);  // a one-channel layer such as "light.key.visibility"
    if (whole >= 0) return {whole};
  }
  std::vector<int> indices;
  for (const std::string& name : selection.channels) {
    const std::string full = selection.layer.empty() ? name : selection.layer + "." + name;
    const int index = find_channel(image, full);
    if (index >= 0) {
      indices.push_back(index);
      continue;
    }
    // A grey image (one colour channel, perhaps with alpha) is compared on that channel by default.
    if (is_default_selection(selection)) {
      std::vector<int> colour;
      for (int c = 0; c < image.channels; ++c) {
        if (image.channel_names[c] != "A") colour.push_back(c);
      }
      if (colour.size() == 1) return colour;
    }
    throw Error(file, "", "no channel '" + full + "' (channels: " + channel_list(image) + ")");
  }
  return indices;
}

// The selected channels of one image in the comparison space, and their linear luminance for SSIM.
struct Planes {
  std::vector<float> values;     // pixel-major, one value per selected channel
  std::vector<float> luminance;  // one per pixel, linear light
};

Planes prepare_planes(const Image& image, const std::vector<int>& channels, CompareSpace space,
                      const std::string& file) {
  const size_t pixels = static_cast<size_t>(image.width) * image.height;
  const size_t k = channels.size();
  Planes planes;
  planes.values.resize(pixels * k);
  planes.luminance.resize(pixels);
  const OutputOptions display;  // no exposure, no tone map: exactly what phongrt's PNG writer stores
  for (size_t p = 0; p < pixels; ++p) {
    float linear[3] = {0.0f, 0.0f, 0.0f};
    for (size_t c = 0; c < k; ++c) {
      const float stored = image.pixels[p * image.channels + channels[c]];
      if (!std::isfinite(stored)) {
        throw Error(file, fmt::format("pixel ({}, {}) channel {}", p % image.width, p / image.width,
                                      image.channel_names[channels[c]]),
                    "value is not finite");
      }
      // sRGB-encoded files decode with the piecewise curve; linear files encode as a PNG writer would.
      linear[c] = image.srgb_encoded ? srgb_decode(stored) : stored;
      const float encoded = image.srgb_encoded ? stored : display_encode(stored, display);
      planes.values[p * k + c] = space == CompareSpace::linear ? linear[c] : encoded;
    }
    planes.luminance[p] = k == 3 ? luminance(Color(linear[0], linear[1], linear[2])) : linear[0];
  }
  return planes;
}

// Alpha of pixel p, 1 when the image has no alpha channel; throws when it is not finite.
float alpha_at(const Image& image, int channel, size_t p, const std::string& file) {
  if (channel < 0) return 1.0f;
  const float a = image.pixels[p * image.channels + channel];
  if (!std::isfinite(a)) {
    throw Error(file, fmt::format("pixel ({}, {}) channel A", p % image.width, p / image.width), "value is not finite");
  }
  return a;
}

// Which channel of the mask image holds the mask (see MaskSource::channel).
int mask_channel_index(const Image& mask, const std::string& wanted, const std::string& file) {
  if (!wanted.empty()) {
    const int index = find_channel(mask, wanted);
    if (index < 0) throw Error(file, "", "no channel '" + wanted + "' (channels: " + channel_list(mask) + ")");
    return index;
  }
  if (mask.channels == 1) return 0;
  std::vector<int> visibility;
  for (int c = 0; c < mask.channels; ++c) {
    const std::string& name = mask.channel_names[c];
    if (name.size() >= 10 && name.compare(name.size() - 10, 10, "visibility") == 0) visibility.push_back(c);
  }
  if (visibility.size() == 1) return visibility.front();
  if (visibility.empty()) {
    if (const int y = find_channel(mask, "Y"); y >= 0) return y;
    if (const int r = find_channel(mask, "R"); r >= 0) return r;
  }
  throw Error(file, "", "name the mask channel as " + file + ":<channel> (channels: " + channel_list(mask) + ")");
}

// SSIM's 1-D Gaussian weights; the 2-D window is their outer product, so it sums to 1 as well.
std::array<double, kSsimWindowSide> ssim_weights() {
  std::array<double, kSsimWindowSide> w{};
  const int radius = kSsimWindowSide / 2;
  double sum = 0.0;
  for (int i = 0; i < kSsimWindowSide; ++i) {
    const double d = i - radius;
    w[i] = std::exp(-d * d / (2.0 * kSsimSigmaPixels * kSsimSigmaPixels));
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

// SSIM sums by region code of each window's centre pixel.
struct SsimSums {
  std::array<double, 3> sum{};
  std::array<int64_t, 3> count{};
};

// Wang et al. 2004, eq. (13) with the Gaussian-weighted statistics of eqs. (14)–(16), over every window
// position that lies wholly inside the image ("valid" filtering, as in the authors' ssim_index.m). The
// window is separable: a horizontal pass per row feeds a ring of 11 rows, a vertical pass each output row.
SsimSums ssim_sums(const std::vector<float>& x, const std::vector<float>& y, int width, int height,
                   const std::vector<uint8_t>& code) {
  SsimSums sums;
  const int side = kSsimWindowSide, radius = side / 2;
  if (width < side || height < side) return sums;
  const std::array<double, kSsimWindowSide> w = ssim_weights();
  const double c1 = (kSsimK1 * 1.0) * (kSsimK1 * 1.0), c2 = (kSsimK2 * 1.0) * (kSsimK2 * 1.0);  // L = 1
  const size_t out_width = static_cast<size_t>(width - side + 1);
  // Ring of horizontally filtered rows: [slot][quantity][x] for μx, μy, E[x²], E[y²], E[xy].
  std::vector<double> ring(static_cast<size_t>(side) * 5 * out_width);
  const auto at = [&](int slot, int quantity) { return ring.data() + (static_cast<size_t>(slot) * 5 + quantity) * out_width; };
  const auto filter_row = [&](int row) {
    const int slot = row % side;
    const float* xr = x.data() + static_cast<size_t>(row) * width;
    const float* yr = y.data() + static_cast<size_t>(row) * width;
    double *mx = at(slot, 0), *my = at(slot, 1), *xx = at(slot, 2), *yy = at(slot, 3), *xy = at(slot, 4);
    for (size_t ox = 0; ox < out_width; ++ox) {
      double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
      for (int k = 0; k < side; ++k) {
        const double xv = xr[ox + k], yv = yr[ox + k], wk = w[k];
        sx += wk * xv;
        sy += wk * yv;
        sxx += wk * xv * xv;  // the same expression shapes for x and y: identical inputs give identical sums
        syy += wk * yv * yv;
        sxy += wk * xv * yv;
      }
      mx[ox] = sx, my[ox] = sy, xx[ox] = sxx, yy[ox] = syy, xy[ox] = sxy;
    }
  };
  for (int row = 0; row < side - 1; ++row) filter_row(row);
  for (int oy = 0; oy + side <= height; ++oy) {
    filter_row(oy + side - 1);
    for (size_t ox = 0; ox < out_width; ++ox) {
      double q[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k < side; ++k) {
        const int slot = (oy + k) % side;
        for (int i = 0; i < 5; ++i) q[i] += w[k] * at(slot, i)[ox];
      }
      const double mu_x = q[0], mu_y = q[1];
      const double var_x = q[2] - mu_x * mu_x, var_y = q[3] - mu_y * mu_y, cov_xy = q[4] - mu_x * mu_y;
      const double ssim = ((2.0 * mu_x * mu_y + c1) * (2.0 * cov_xy + c2)) /
                          ((mu_x * mu_x + mu_y * mu_y + c1) * (var_x + var_y + c2));
      const uint8_t centre = code[static_cast<size_t>(oy + radius) * width + ox + radius];
      sums.sum[centre] += ssim;
      ++sums.count[centre];
    }
  }
  return sums;
}

// Every metric over the pixels whose code is in `wanted` (a bit set over the codes). Pixels outside the
// region are zeroed in both images, so they add nothing to ImageBufAlgo::compare's sums; its means over
// all pixels are then rescaled to the region's pixel count.
RegionMetrics measure_region(Planes& reference, Planes& test, int channels, int width, int height,
                             const std::vector<uint8_t>& code, unsigned wanted, double threshold,
                             const SsimSums& ssim) {
  const auto in_region = [&](uint8_t c) { return ((wanted >> c) & 1u) != 0; };
  RegionMetrics m;
  const size_t pixels = static_cast<size_t>(width) * height;
  size_t first = pixels;
  for (size_t p = 0; p < pixels; ++p) {
    if (!in_region(code[p])) continue;
    if (first == pixels) first = p;
    ++m.pixel_count;
  }
  for (uint8_t c = 0; c < 3; ++c) {
    if (!in_region(c)) continue;
    m.ssim_windows += ssim.count[c];
  }
  if (m.pixel_count == 0) return m;
  if (m.ssim_windows > 0) {
    double sum = 0.0;
    for (uint8_t c = 0; c < 3; ++c) sum += in_region(c) ? ssim.sum[c] : 0.0;
    m.ssim = sum / static_cast<double>(m.ssim_windows);
  }

  const OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
  std::vector<float> masked_reference, masked_test;
  float* a = reference.values.data();
  float* b = test.values.data();
  if (static_cast<size_t>(m.pixel_count) < pixels) {
    masked_reference = reference.values;
    masked_test = test.values;
    for (size_t p = 0; p < pixels; ++p) {
      if (in_region(code[p])) continue;
      std::fill_n(masked_reference.begin() + p * channels, channels, 0.0f);
      std::fill_n(masked_test.begin() + p * channels, channels, 0.0f);
    }
    a = masked_reference.data();
    b = masked_test.data();
  }
  const OIIO::ImageBuf reference_buf(spec, a), test_buf(spec, b);  // wrap, no copy
  const float fail = static_cast<float>(threshold + kThresholdSlack);
  const OIIO::ImageBufAlgo::CompareResults r = OIIO::ImageBufAlgo::compare(test_buf, reference_buf, fail, fail);
  // compare() averages over every pixel and channel: undo that and average over the region's pixels.
  const double share = static_cast<double>(pixels) / static_cast<double>(m.pixel_count);
  m.mae = r.meanerror * share;
  m.rmse = r.rms_error * std::sqrt(share);
  m.psnr_db = m.rmse > 0.0 ? 20.0 * std::log10(1.0 / m.rmse) : std::numeric_limits<double>::infinity();
  m.max_error = r.maxerror;
  if (r.maxerror > 0.0) {
    m.max_x = r.maxx, m.max_y = r.maxy, m.max_channel = r.maxc;
  } else {  // every error is 0: the maximum is first reached at the region's first pixel
    m.max_x = static_cast<int>(first % width), m.max_y = static_cast<int>(first / width), m.max_channel = 0;
  }
  m.over_threshold_count = static_cast<int64_t>(r.nfail);
  m.over_threshold_share = static_cast<double>(m.over_threshold_count) / static_cast<double>(m.pixel_count);
  return m;
}

std::string_view space_name(CompareSpace space) { return space == CompareSpace::linear ? "linear" : "encoded"; }
std::string_view alpha_name(CompareAlpha alpha) { return alpha == CompareAlpha::mask ? "mask" : "ignore"; }

}  // namespace

CompareReport compare_images(const Image& reference, const Image& test, const CompareOptions& options,
                             const Image* mask, const CompareNames& names) {
  if (options.selection.channels.size() != 1 && options.selection.channels.size() != 3) {
    throw Error("", "--channels", "give 1 or 3 channel names");
  }
  if (!(options.threshold >= 0.0) || !std::isfinite(options.threshold)) {
    throw Error("", "--threshold", "must be a finite number >= 0");
  }
  check_layout(reference, names.reference);
  check_layout(test, names.test);
  if (mask) check_layout(*mask, names.mask);
  if (reference.width != test.width || reference.height != test.height) {
    throw Error(names.test, "",
                "size " + size_text(test) + " differs from " + names.reference + "'s " + size_text(reference));
  }
  const int width = reference.width, height = reference.height;
  const size_t pixels = static_cast<size_t>(width) * height;
  const std::vector<int> reference_channels = resolve_channels(reference, options.selection, names.reference);
  const std::vector<int> test_channels = resolve_channels(test, options.selection, names.test);
  if (reference_channels.size() != test_channels.size()) {
    throw Error(names.test, "",
                fmt::format("compares {} channel(s) but {} has {}", test_channels.size(), names.reference,
                            reference_channels.size()));
  }
  const int k = static_cast<int>(reference_channels.size());

  CompareReport report;
  report.names = names;
  report.width = width;
  report.height = height;
  report.space = options.space;
  report.alpha = options.alpha;
  report.threshold = options.threshold;
  for (int c : reference_channels) report.channels.push_back(reference.channel_names[c]);
  report.reference_srgb = reference.srgb_encoded;
  report.test_srgb = test.srgb_encoded;

  Planes reference_planes = prepare_planes(reference, reference_channels, options.space, names.reference);
  Planes test_planes = prepare_planes(test, test_channels, options.space, names.test);

  // Which pixels are compared (alpha), and in which region (mask).
  std::vector<uint8_t> code(pixels, kLit);
  if (options.alpha == CompareAlpha::mask) {
    const int reference_alpha = find_channel(reference, "A"), test_alpha = find_channel(test, "A");
    if (reference_alpha < 0 && test_alpha < 0) {
      throw Error(names.test, "--alpha mask", "neither image has an alpha channel 'A'");
    }
    for (size_t p = 0; p < pixels; ++p) {
      const bool covered = alpha_at(reference, reference_alpha, p, names.reference) > 0.0f ||
                           alpha_at(test, test_alpha, p, names.test) > 0.0f;
      if (!covered) code[p] = kExcluded;
    }
  }
  if (!options.mask.path.empty()) {
    if (!mask) throw Error(options.mask.path, "", "the mask image was not read");
    if (mask->width != width || mask->height != height) {
      throw Error(names.mask, "",
                  "size " + size_text(*mask) + " differs from " + names.reference + "'s " + size_text(reference));
    }
    const int channel = mask_channel_index(*mask, options.mask.channel, names.mask);
    report.masked = true;
    report.mask_channel = mask->channel_names[channel];
    for (size_t p = 0; p < pixels; ++p) {
      const float value = mask->pixels[p * mask->channels + channel];
      if (!std::isfinite(value)) {
        throw Error(names.mask, fmt::format("pixel ({}, {}) channel {}", p % width, p / width, report.mask_channel),
                    "value is not finite");
      }
      if (code[p] != kExcluded) code[p] = value >= kMaskLitCutoff ? kLit : kShadowed;
    }
  }

  // Per-pixel max-channel error, for the heatmap.
  report.pixel_error.assign(pixels, -1.0f);
  for (size_t p = 0; p < pixels; ++p) {
    if (code[p] == kExcluded) continue;
    float e = 0.0f;
    for (int c = 0; c < k; ++c) {
      e = std::max(e, std::abs(test_planes.values[p * k + c] - reference_planes.values[p * k + c]));
    }
    report.pixel_error[p] = e;
  }

  const SsimSums ssim = ssim_sums(reference_planes.luminance, test_planes.luminance, width, height, code);
  const unsigned lit_bit = 1u << kLit, shadowed_bit = 1u << kShadowed;
  report.all = measure_region(reference_planes, test_planes, k, width, height, code, lit_bit | shadowed_bit,
                              options.threshold, ssim);
  if (report.masked) {
    report.lit = measure_region(reference_planes, test_planes, k, width, height, code, lit_bit, options.threshold, ssim);
    report.shadowed =
        measure_region(reference_planes, test_planes, k, width, height, code, shadowed_bit, options.threshold, ssim);
  }
  return report;
}

CompareReport compare_files(const std::string& reference_path, const std::string& test_path,
                            const CompareOptions& options) {
  const Image reference = read_image(reference_path);
  const Image test = read_image(test_path);
  CompareNames names{reference_path, test_path, options.mask.path};
  if (options.mask.path.empty()) return compare_images(reference, test, options, nullptr, names);
  const Image mask = read_image(options.mask.path);
  return compare_images(reference, test, options, &mask, names);
}

std::string_view metric_name(Metric metric) {
  switch (metric) {
    case Metric::mae:
      return "mae";
    case Metric::rmse:
      return "rmse";
    case Metric::psnr:
      return "psnr";
    case Metric::ssim:
      return "ssim";
    case Metric::max_error:
      return "max_error";
    case Metric::over_threshold_count:
      return "over_threshold_count";
    case Metric::over_threshold_share:
    default:
      return "over_threshold_share";
  }
}

std::string_view region_name(Region region) {
  switch (region) {
    case Region::lit:
      return "lit";
    case Region::shadowed:
      return "shadowed";
    case Region::all:
    default:
      return "all";
  }
}

std::optional<double> metric_value(const RegionMetrics& m, Metric metric) {
  if (m.pixel_count == 0) return std::nullopt;
  switch (metric) {
    case Metric::mae:
      return m.mae;
    case Metric::rmse:
      return m.rmse;
    case Metric::psnr:
      return m.psnr_db;
    case Metric::ssim:
      return m.ssim;
    case Metric::max_error:
      return m.max_error;
    case Metric::over_threshold_count:
      return static_cast<double>(m.over_threshold_count);
    case Metric::over_threshold_share:
    default:
      return m.over_threshold_share;
  }
}

std::vector<ThresholdResult> check_thresholds(const CompareReport& report, const std::vector<Threshold>& thresholds) {
  std::vector<ThresholdResult> results;
  for (const Threshold& t : thresholds) {
    if (t.region != Region::all && !report.masked) {
      throw Error("", t.fail_below ? "--fail-below" : "--fail-above",
                  fmt::format("{}.{} needs --mask", region_name(t.region), metric_name(t.metric)));
    }
    const RegionMetrics& m = t.region == Region::lit ? report.lit : t.region == Region::shadowed ? report.shadowed : report.all;
    ThresholdResult r{t, metric_value(m, t.metric), false};
    r.failed = !r.value || (t.fail_below ? *r.value < t.limit : *r.value > t.limit);  // NaN never passes either
    results.push_back(r);
  }
  return results;
}

namespace {

using Json = nlohmann::ordered_json;

// A double for JSON: +∞ (PSNR of identical images) as the string "inf", since JSON has no infinity.
Json json_number(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

Json region_json(const RegionMetrics& m, const std::vector<std::string>& channels) {
  Json j;
  j["pixel_count"] = m.pixel_count;
  const bool defined = m.pixel_count > 0;
  const auto put = [&](const char* key, Json value) { j[key] = defined ? std::move(value) : Json(nullptr); };
  put("mae", m.mae);
  put("rmse", m.rmse);
  put("psnr", json_number(m.psnr_db));
  j["ssim"] = defined && m.ssim ? Json(*m.ssim) : Json(nullptr);
  j["ssim_windows"] = m.ssim_windows;
  put("max_error", m.max_error);
  Json at;
  at["x"] = m.max_x;
  at["y"] = m.max_y;
  at["channel"] = m.max_channel < static_cast<int>(channels.size()) ? channels[m.max_channel] : "";
  put("max_error_at", at);
  put("over_threshold_count", m.over_threshold_count);
  put("over_threshold_share", m.over_threshold_share);
  return j;
}

}  // namespace

std::string compare_report_json(const CompareReport& report, const std::vector<ThresholdResult>& results) {
  Json j;
  j["reference"] = report.names.reference;
  j["test"] = report.names.test;
  j["width"] = report.width;
  j["height"] = report.height;
  j["space"] = space_name(report.space);
  j["reference_srgb_encoded"] = report.reference_srgb;
  j["test_srgb_encoded"] = report.test_srgb;
  j["channels"] = report.channels;
  j["alpha"] = alpha_name(report.alpha);
  j["threshold"] = report.threshold;
  const Json all = region_json(report.all, report.channels);
  for (const auto& [key, value] : all.items()) j[key] = value;
  if (report.masked) {
    j["mask"] = Json{{"file", report.names.mask}, {"channel", report.mask_channel}, {"lit_at_least", kMaskLitCutoff}};
    j["lit"] = region_json(report.lit, report.channels);
    j["shadowed"] = region_json(report.shadowed, report.channels);
  }
  Json checks = Json::array();
  bool passed = true;
  for (const ThresholdResult& r : results) {
    Json c;
    c["region"] = region_name(r.threshold.region);
    c["metric"] = metric_name(r.threshold.metric);
    c[r.threshold.fail_below ? "fail_below" : "fail_above"] = json_number(r.threshold.limit);
    c["value"] = r.value ? json_number(*r.value) : Json(nullptr);
    c["passed"] = !r.failed;
    passed = passed && !r.failed;
    checks.push_back(std::move(c));
  }
  j["thresholds"] = std::move(checks);
  j["passed"] = passed;
  return j.dump(2) + "\n";
}

void write_compare_json(const std::string& path, const CompareReport& report,
                        const std::vector<ThresholdResult>& results) {
  const std::string text = compare_report_json(report, results);
  write_atomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw Error(path, "", "cannot write the JSON report", ErrorKind::output);
  });
}

HeatmapInfo write_heatmap(const std::string& path, const CompareReport& report, const HeatmapOptions& options) {
  image_format_for(path);  // an unsupported extension is an error before anything else
  const int width = report.width, height = report.height;
  if (width <= 0 || height <= 0 || report.pixel_error.size() != static_cast<size_t>(width) * height) {
    throw Error(path, "", "the comparison holds no per-pixel errors");
  }
  if (!(options.scale_max >= 0.0) || !std::isfinite(options.scale_max)) {
    throw Error("", "--heatmap-max", "must be a finite number >= 0");
  }
  HeatmapInfo info;
  info.scale_max = options.scale_max > 0.0       ? options.scale_max
                   : report.all.max_error > 0.0 ? report.all.max_error
                   : report.threshold > 0.0     ? report.threshold
                                                : 1.0;

  // The error image scaled so that scale_max is the map's top; pixels not compared (error −1) excluded.
  ColorMappedImage image{width, height, {}, {}};
  image.values.resize(report.pixel_error.size());
  image.weights.resize(report.pixel_error.size());
  for (size_t p = 0; p < report.pixel_error.size(); ++p) {
    const bool compared = report.pixel_error[p] >= 0.0f;
    image.values[p] = compared ? static_cast<float>(report.pixel_error[p] / info.scale_max) : 0.0f;
    image.weights[p] = compared ? 1.0f : 0.0f;
  }

  // Captions, longest first: the widest that fits the strip is drawn.
  const std::string space(space_name(report.space));
  const std::string map_name(color_map_name(options.color_map));
  const bool clipped = report.all.max_error > info.scale_max;
  const bool partial = report.all.pixel_count < static_cast<int64_t>(report.pixel_error.size());
  const std::string long_notes =
      std::string(clipped ? "; larger errors at the top colour" : "") + (partial ? "; grey: not compared" : "");
  const std::string short_notes = std::string(clipped ? ", clipped" : "") + (partial ? ", grey: not compared" : "");
  LegendOptions legend;
  legend.color_map = options.color_map;
  legend.scale_max = info.scale_max;
  legend.captions = {"max-channel |test - reference|, " + space + long_notes,
                     "max-channel |test - reference|, " + space + short_notes, "|error|, " + space + short_notes,
                     "|error|, " + space};
  legend.metadata = {
      {"ImageDescription",
       fmt::format("phongrt compare heatmap: max-channel |test - reference| in {} values, {} colour map from 0 "
                   "(left of the bar) to {:.9g} (right); grey = not compared",
                   space, map_name, info.scale_max)},
      {"phongrt:heatmap_scale_max", fmt::format("{:.9g}", info.scale_max)},
      {"phongrt:heatmap_space", space},
      {"phongrt:heatmap_colormap", map_name}};
  info.labels_drawn = write_color_mapped_image(path, image, legend).labels_drawn;
  return info;
}

}  // namespace phongrt
