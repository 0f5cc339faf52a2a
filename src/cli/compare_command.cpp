// cli/compare_command.cpp — `phongrt compare REF TEST`: flags → CompareOptions, heatmap options and
// thresholds; runs the comparison, prints the report (or JSON), writes the heatmap, and exits 0 when every
// threshold passes, 1 when one fails.
#include <fmt/core.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "commands.h"
#include "phongrt/compare.h"
#include "phongrt/error.h"
#include "scene_args.h"

namespace phongrt::cli {
namespace {

struct CompareArgs {
  std::string reference, test;
  CompareOptions options;
  std::string threshold_text;
  std::string mask_argument;
  std::string heatmap_path;
  HeatmapOptions heatmap;
  std::string json_path;
  std::vector<std::string> fail_below, fail_above;
  bool quiet = false;
};

// A finite or infinite decimal number, or a fraction "a/b" (for thresholds such as 2/255).
double parse_number(const std::string& text, const std::string& flag) {
  const auto parse = [&](std::string_view part) {
    double value = 0.0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || end != part.data() + part.size() || part.empty()) {
      throw Error("", flag, "'" + text + "' is not a number");
    }
    return value;
  };
  const size_t slash = text.find('/');
  if (slash == std::string::npos) return parse(text);
  const double numerator = parse(std::string_view(text).substr(0, slash));
  const double denominator = parse(std::string_view(text).substr(slash + 1));
  if (denominator == 0.0) throw Error("", flag, "'" + text + "' divides by zero");
  return numerator / denominator;
}

// "psnr=40", "shadowed.rmse=0.02" → Threshold.
Threshold parse_threshold(const std::string& text, bool fail_below) {
  const std::string flag = fail_below ? "--fail-below" : "--fail-above";
  const size_t equals = text.find('=');
  if (equals == std::string::npos) throw Error("", flag, "expected METRIC=VALUE, got '" + text + "'");
  std::string name = text.substr(0, equals);
  Threshold t;
  t.fail_below = fail_below;
  for (Region region : {Region::lit, Region::shadowed, Region::all}) {
    const std::string prefix = std::string(region_name(region)) + ".";
    if (name.rfind(prefix, 0) == 0) {
      t.region = region;
      name = name.substr(prefix.size());
    }
  }
  bool known = false;
  std::string names;
  for (Metric metric : {Metric::mae, Metric::rmse, Metric::psnr, Metric::ssim, Metric::max_error,
                        Metric::over_threshold_count, Metric::over_threshold_share}) {
    names += (names.empty() ? "" : ", ") + std::string(metric_name(metric));
    if (name == metric_name(metric)) {
      t.metric = metric;
      known = true;
    }
  }
  if (!known) throw Error("", flag, "unknown metric '" + name + "' (one of " + names + ")");
  t.limit = parse_number(text.substr(equals + 1), flag);
  if (std::isnan(t.limit)) throw Error("", flag, "'" + text + "' has no usable limit");
  return t;
}

// "render.exr:light.key.visibility" → path and channel; a name that exists as a file is a path alone.
MaskSource parse_mask(const std::string& argument) {
  MaskSource mask;
  std::error_code ec;
  const size_t colon = argument.rfind(':');
  if (std::filesystem::exists(argument, ec) || colon == std::string::npos || colon == 0) {
    mask.path = argument;
  } else {
    mask.path = argument.substr(0, colon);
    mask.channel = argument.substr(colon + 1);
  }
  return mask;
}

std::string format_value(double value, const char* spec = "{:.6g}") {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format(fmt::runtime(spec), value);
}

std::string describe_input(const std::string& name, const CompareReport& r, bool srgb) {
  return fmt::format("{} ({}x{}, {})", name, r.width, r.height, srgb ? "sRGB-encoded" : "linear");
}

void print_region_row(const char* name, const RegionMetrics& m, const CompareReport& r) {
  if (m.pixel_count == 0) {
    fmt::print("{:<9} {:>9}  (no pixels)\n", name, 0);
    return;
  }
  const std::string channel = m.max_channel < static_cast<int>(r.channels.size()) ? r.channels[m.max_channel] : "?";
  const std::string max_at = fmt::format("{} at ({}, {}, {})", format_value(m.max_error), m.max_x, m.max_y, channel);
  fmt::print("{:<9} {:>9}  {:>10}  {:>10}  {:>8}  {:>8}  {:<30}  {} ({:.3f}%)\n", name, m.pixel_count,
             format_value(m.mae), format_value(m.rmse), format_value(m.psnr_db, "{:.2f}"),
             m.ssim ? format_value(*m.ssim, "{:.6f}") : "n/a", max_at, m.over_threshold_count,
             100.0 * m.over_threshold_share);
}

void print_report(const CompareReport& r) {
  std::string channels;
  for (const std::string& c : r.channels) channels += (channels.empty() ? "" : ",") + c;
  fmt::print("reference  {}\n", describe_input(r.names.reference, r, r.reference_srgb));
  fmt::print("test       {}\n", describe_input(r.names.test, r, r.test_srgb));
  if (r.space == CompareSpace::linear) {
    fmt::print("space      linear light (sRGB-encoded inputs decoded with the piecewise sRGB curve), channels {}\n",
               channels);
  } else {
    fmt::print("space      encoded values (linear inputs clamped to [0, 1] and sRGB-encoded), channels {}\n",
               channels);
  }
  fmt::print("alpha      {}\n", r.alpha == CompareAlpha::mask ? "mask: only pixels with alpha > 0 in either image"
                                                           : "ignored");
  fmt::print("threshold  {} (a pixel is over when its max-channel error exceeds it)\n", format_value(r.threshold));
  fmt::print("ssim       Wang et al. 2004 on linear Rec. 709 luminance, 11x11 Gaussian window (sigma 1.5), "
             "windows inside the image\n");
  if (r.masked) {
    fmt::print("mask       {}:{} (lit where >= {}, shadowed below)\n", r.names.mask, r.mask_channel, kMaskLitCutoff);
  }
  fmt::print("\n{:<9} {:>9}  {:>10}  {:>10}  {:>8}  {:>8}  {:<30}  {}\n", "region", "pixels", "MAE", "RMSE", "PSNR dB",
             "SSIM", "max error at (x, y, channel)", "over threshold");
  print_region_row("all", r.all, r);
  if (r.masked) {
    print_region_row("lit", r.lit, r);
    print_region_row("shadowed", r.shadowed, r);
  }
}

std::string describe_threshold(const ThresholdResult& result) {
  const Threshold& t = result.threshold;
  std::string name(metric_name(t.metric));
  if (t.region != Region::all) name = std::string(region_name(t.region)) + "." + name;
  const std::string value = result.value ? format_value(*result.value) : "undefined";
  return fmt::format("{} = {} (must be {} {})", name, value, t.fail_below ? ">=" : "<=", format_value(t.limit));
}

int run_compare(const CompareArgs& args) {
  CompareOptions options = args.options;
  if (!args.threshold_text.empty()) options.threshold = parse_number(args.threshold_text, "--threshold");
  if (!args.mask_argument.empty()) options.mask = parse_mask(args.mask_argument);
  std::vector<Threshold> thresholds;
  for (const std::string& text : args.fail_below) thresholds.push_back(parse_threshold(text, true));
  for (const std::string& text : args.fail_above) thresholds.push_back(parse_threshold(text, false));
  if (!args.heatmap_path.empty()) image_format_for(args.heatmap_path);  // reject a bad extension up front

  const CompareReport report = compare_files(args.reference, args.test, options);
  const std::vector<ThresholdResult> results = check_thresholds(report, thresholds);

  const bool json_to_stdout = args.json_path == "-";
  if (!args.quiet && !json_to_stdout) print_report(report);
  if (json_to_stdout) {
    fmt::print("{}", compare_report_json(report, results));
  } else if (!args.json_path.empty()) {
    write_compare_json(args.json_path, report, results);
  }
  if (!args.heatmap_path.empty()) {
    const HeatmapInfo info = write_heatmap(args.heatmap_path, report, args.heatmap);
    if (!info.labels_drawn) {
      fmt::print(stderr,
                 "phongrt: warning: {}: no font found for the legend's labels (Debian: fonts-dejavu-core); "
                 "its scale, 0 to {}, is in the file's metadata\n",
                 args.heatmap_path, format_value(info.scale_max));
    }
    if (!args.quiet && !json_to_stdout) {
      fmt::print("heatmap    {} (0 to {})\n", args.heatmap_path, format_value(info.scale_max));
    }
  }

  bool failed = false;
  for (const ThresholdResult& result : results) {
    if (result.failed) {
      fmt::print(stderr, "phongrt: compare failed: {}\n", describe_threshold(result));
      failed = true;
    } else if (!args.quiet && !json_to_stdout) {
      fmt::print("pass       {}\n", describe_threshold(result));
    }
  }
  return failed ? 1 : 0;
}

}  // namespace

void add_compare_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Compare a test image with a reference (MAE, RMSE, PSNR, SSIM, ...); exit 1 if a threshold fails");
  CompareOptions& o = args->options;
  cmd->add_option("reference", args->reference, "Reference image (PNG, EXR, TIFF, JPEG, ...)")->required();
  cmd->add_option("test", args->test, "Test image, the same size")->required();
  cmd->add_option("--space", o.space, "Compare linear light or display-encoded values")
      ->type_name("NAME")
      ->transform(choices(
          std::map<std::string, CompareSpace>{{"linear", CompareSpace::linear}, {"encoded", CompareSpace::encoded}}))
      ->default_str("linear");
  cmd->add_option("--alpha", o.alpha, "ignore alpha, or compare only pixels with alpha > 0 in either image")
      ->type_name("NAME")
      ->transform(
          choices(std::map<std::string, CompareAlpha>{{"ignore", CompareAlpha::ignore}, {"mask", CompareAlpha::mask}}))
      ->default_str("ignore");
  cmd->add_option("--layer", o.selection.layer, "EXR layer to compare, e.g. light.key.diffuse");
  cmd->add_option("--channels", o.selection.channels, "1 or 3 channel names inside the layer")
      ->delimiter(',')
      ->allow_extra_args(false)  // one comma-separated word: the positional images are not swallowed
      ->default_str("R,G,B");
  cmd->add_option("--threshold", args->threshold_text,
                  "Max-channel error a pixel may have before it counts as over (a number or a fraction)")
      ->default_str("2/255");
  cmd->add_option("--mask", args->mask_argument,
                  "Mask image, or IMAGE:CHANNEL (render.exr:light.key.visibility): lit >= 0.5, shadowed below");
  cmd->add_option("--heatmap", args->heatmap_path, "Write the per-pixel error, colour-mapped, with a legend");
  add_color_map_flag(cmd, args->heatmap.color_map, "the heatmap");
  cmd->add_option("--heatmap-max", args->heatmap.scale_max, "Error at the top of the colour bar (0 = the max error)")
      ->check(CLI::Range(0.0, 1e30))
      ->capture_default_str();
  cmd->add_option("--json", args->json_path, "Write the report as JSON ('-' = to stdout, instead of the text)");
  cmd->add_option("--fail-below", args->fail_below, "METRIC=VALUE: exit 1 when the metric is below VALUE (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--fail-above", args->fail_above, "METRIC=VALUE: exit 1 when the metric is above VALUE (repeatable)")
      ->allow_extra_args(false);
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but failures and errors");
  cmd->callback([args, &run] { run = [args] { return run_compare(*args); }; });
}

}  // namespace phongrt::cli
