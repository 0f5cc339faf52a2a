// phongrt/compare.h — comparing a test image with a reference image: error metrics (MAE, RMSE, PSNR, max
// error, pixels over a threshold, SSIM per Wang et al. 2004) over the whole image and over the lit and
// shadowed regions of a mask, threshold checks for CI gates, the JSON report and the error heatmap.
#pragma once

#include "phongrt/colormap.h"
#include "phongrt/image_io.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace phongrt {

/// The values compared: linear light (sRGB-encoded inputs decoded) or display-encoded values.
enum class CompareSpace { linear, encoded };

/// What the alpha channel "A" does: nothing, or select the pixels covered in either image (alpha > 0).
enum class CompareAlpha { ignore, mask };

/// The channels compared: `layer` + "." + each name, or the names alone when `layer` is empty. A layer
/// that is itself one channel ("light.key.visibility") is compared alone.
struct ChannelSelection {
  std::string layer;                                    ///< EXR layer prefix, "" = the default layer
  std::vector<std::string> channels = {"R", "G", "B"};  ///< 1 or 3 names
};

/// Where the lit / shadowed mask comes from.
struct MaskSource {
  std::string path;     ///< "" = no mask
  std::string channel;  ///< "" = the only channel, else the one "*visibility" channel, else "Y", else "R"
};

/// A pixel is lit where its mask value is at least this, shadowed below it.
inline constexpr float kMaskLitCutoff = 0.5f;

/// SSIM's window (Wang et al. 2004, §III-C): 11×11 Gaussian, σ = 1.5 pixels, normalised to sum 1.
inline constexpr int kSsimWindowSide = 11;
inline constexpr double kSsimSigmaPixels = 1.5;
inline constexpr double kSsimK1 = 0.01, kSsimK2 = 0.03;  ///< stabilising constants, data range L = 1

struct CompareOptions {
  CompareSpace space = CompareSpace::linear;
  CompareAlpha alpha = CompareAlpha::ignore;
  ChannelSelection selection;
  double threshold = 2.0 / 255.0;  ///< a pixel is "over" when its max-channel error exceeds this (in `space`)
  MaskSource mask;
};

/// Every metric over one set of pixels. Errors are |test − reference| in the comparison space.
struct RegionMetrics {
  int64_t pixel_count = 0;  ///< pixels in the region; the metrics below are defined only when > 0
  double mae = 0.0;         ///< mean over pixels and channels of the absolute error
  double rmse = 0.0;        ///< square root of the mean over pixels and channels of the squared error
  double psnr_db = 0.0;     ///< 20·log10(1 / rmse) (data range 1); +∞ when rmse is 0
  double max_error = 0.0;   ///< largest absolute error of any channel
  int max_x = 0, max_y = 0, max_channel = 0;  ///< its first pixel in scan order, channel index into `channels`
  int64_t over_threshold_count = 0;           ///< pixels whose max-channel error exceeds the threshold
  double over_threshold_share = 0.0;          ///< over_threshold_count / pixel_count
  std::optional<double> ssim;                 ///< mean SSIM of the windows centred in the region; none if none
  int64_t ssim_windows = 0;                   ///< how many windows that mean is over
};

/// The file names used in error messages and in the report.
struct CompareNames {
  std::string reference = "reference", test = "test", mask = "mask";
};

struct CompareReport {
  CompareNames names;
  int width = 0, height = 0;
  CompareSpace space = CompareSpace::linear;
  CompareAlpha alpha = CompareAlpha::ignore;
  double threshold = 0.0;
  std::vector<std::string> channels;               ///< the reference's channel names, in compared order
  bool reference_srgb = false, test_srgb = false;  ///< inputs stored sRGB-encoded
  RegionMetrics all;                               ///< every compared pixel (the covered ones with CompareAlpha::mask)
  bool masked = false;                             ///< lit / shadowed below are filled
  std::string mask_channel;                        ///< the mask's channel used
  RegionMetrics lit, shadowed;
  std::vector<float> pixel_error;  ///< per pixel, row-major: max-channel error; −1 where not compared
};

/// Compares two images already read; `mask` is required when options.mask.path is set. Throws Error
/// (naming the file at fault) for mismatched sizes, missing channels and non-finite values.
CompareReport compare_images(const Image& reference, const Image& test, const CompareOptions& options,
                             const Image* mask = nullptr, const CompareNames& names = {});

/// Reads the reference, the test and the mask (options.mask) and compares them.
CompareReport compare_files(const std::string& reference_path, const std::string& test_path,
                            const CompareOptions& options);

enum class Metric { mae, rmse, psnr, ssim, max_error, over_threshold_count, over_threshold_share };
enum class Region { all, lit, shadowed };

/// The JSON key / command-line name of a metric ("psnr", "max_error", ...) and of a region ("lit").
std::string_view metric_name(Metric metric);
std::string_view region_name(Region region);

/// A metric's value; none when the region is empty (or SSIM has no window there).
std::optional<double> metric_value(const RegionMetrics& metrics, Metric metric);

/// A CI gate: fails when the metric is below (or above) `limit`, or undefined.
struct Threshold {
  Region region = Region::all;
  Metric metric = Metric::psnr;
  bool fail_below = true;  ///< true: fail when value < limit; false: fail when value > limit
  double limit = 0.0;
};

struct ThresholdResult {
  Threshold threshold;
  std::optional<double> value;
  bool failed = false;
};

/// Checks every threshold; throws Error when one names a region the report has no mask for.
std::vector<ThresholdResult> check_thresholds(const CompareReport& report, const std::vector<Threshold>& thresholds);

/// The report as a JSON document (keys in docs/compare.md); an infinite PSNR is the string "inf".
std::string compare_report_json(const CompareReport& report, const std::vector<ThresholdResult>& results);

/// Writes compare_report_json to `path` atomically; throws Error (kind output) when it cannot.
void write_compare_json(const std::string& path, const CompareReport& report,
                        const std::vector<ThresholdResult>& results);

struct HeatmapOptions {
  ColorMap color_map = ColorMap::viridis;
  double scale_max = 0.0;  ///< error at the top of the colour bar; 0 = the largest error (the threshold if 0)
};

struct HeatmapInfo {
  double scale_max = 0.0;     ///< the error the colour bar ends at
  bool labels_drawn = false;  ///< false when no font was found: the legend bar has no tick labels
};

/// Writes report.pixel_error as a colour-mapped image with a legend strip below it (write_color_mapped_image:
/// colour bar, ticks, labels when a font is found), atomically; the scale is also in the file's metadata.
HeatmapInfo write_heatmap(const std::string& path, const CompareReport& report, const HeatmapOptions& options);

}  // namespace phongrt
