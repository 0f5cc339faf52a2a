// cli/study_command.cpp — `phongrt study`: flags → StudyOptions; the frames (images, sun.csv) and the sun-hours
// map of a study or of one slice of it; and `phongrt study merge`, which adds the slices' maps up.
#include "cli_util.h"
#include "commands.h"
#include "interrupt.h"
#include "scene_args.h"

#include "phongrt/accel.h"
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/scene_load.h"
#include "phongrt/study.h"

#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

namespace phongrt::cli {
namespace {

namespace fs = std::filesystem;

struct StudyArgs {
  SceneArgs scene;
  std::string output_dir, camera, max_memory;
  double latitude = 0.0, longitude = 0.0, elevation_m = 0.0;
  std::string tz, date, end_date, from, to;
  int day_step = 1, step_minutes = 60;
  double north_deg = 0.0;
  bool z_up = false, no_refraction = false;
  double delta_t_seconds = SolarOptions{}.delta_t_seconds;
  double sun_diameter_deg = 0.0;
  int shadow_samples = 16;
  float sun_intensity = 1.0f, sky = 0.2f;
  bool keep_lights = false;
  RenderOptions render;
  std::string plan;
  float plan_half_height_m = 10.0f;
  std::string frames;
  std::string name = "frame_{timestamp}.exr";
  bool png = false, no_frames = false, half = false, quiet = false, occluders = false;
  int write_threads = 0;  // 0: one per hardware thread
  float exposure_ev = 0.0f;
  ColorMap colormap = ColorMap::viridis;
  // Flags whose absence lets the scene file's settings apply, or that must be given.
  CLI::Option *lat_flag = nullptr, *lon_flag = nullptr, *camera_flag = nullptr, *width_flag = nullptr,
              *height_flag = nullptr, *spp_flag = nullptr, *shading_flag = nullptr, *model_flag = nullptr;
};

struct MergeArgs {
  std::vector<std::string> parts;
  std::string output_dir;
  ColorMap colormap = ColorMap::viridis;
  bool quiet = false;
};

// The study's one-line progress bar on stderr (a terminal only): share of the run, frame, ETA.
class StudyBar {
 public:
  explicit StudyBar(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO) == 1) {}
  ~StudyBar() { finish(); }
  void update(const StudyProgress& p) {
    if (!enabled_) return;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(p.fraction * kWidth);
    const std::string what = p.phase == StudyProgress::Phase::tracing_primary_hits
                                 ? std::string("tracing primary hits")
                                 : fmt::format("frame {}/{}", p.frames_done, p.frames_total);
    fmt::print(stderr, "\rstudy [{}{}] {:3.0f}% {}, {:.1f} s elapsed, ETA {} ", std::string(filled, '#'),
               std::string(kWidth - filled, ' '), 100.0 * p.fraction, what, p.elapsed_seconds,
               // "-" until there is an estimate; 0.0 s once the whole study is done
               p.eta_seconds > 0.0 || p.fraction >= 1.0 ? fmt::format("{:.1f} s", p.eta_seconds) : std::string("-"));
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (!drawn_) return;
    fmt::print(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

void make_output_folder(const std::string& dir) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return;
  if (fs::exists(dir, ec)) throw Error(dir, "", "cannot write: it exists and is not a folder", ErrorKind::output);
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir, "", "cannot create the output folder: " + ec.message(), ErrorKind::output);
}

// Bytes of one frame's film.
uint64_t study_film_bytes(const RenderOptions& r, size_t lights) {
  return film_pixel_bytes(r.aovs, lights) * static_cast<uint64_t>(r.width) * static_cast<uint64_t>(r.height);
}

// Writes the sun-hours PNG and warns, as compare does for its heatmap, when its legend has no text.
void write_sun_hours_map(const std::string& path, const SunHoursCounts& counts, ColorMap map) {
  if (!write_sun_hours_png(path, counts, map).labels_drawn) {
    fmt::print(stderr,
               "phongrt: warning: {}: no font found for the legend's labels (Debian: fonts-dejavu-core); "
               "its scale, 0 to {:g} h, is in the file's metadata\n",
               path, daylight_hours(counts));
  }
}

StudyOptions study_options(const StudyArgs& a) {
  if (a.output_dir.empty()) throw Error("", "-o", "a study needs an output folder (-o DIR)");
  if (!a.lat_flag->count() || !a.lon_flag->count()) throw Error("", "--lat/--lon", "a study needs the site's latitude and longitude");
  if (a.tz.empty()) throw Error("", "--tz", "a study needs a time zone (hours east of UTC, or a name like Europe/Zurich)");
  if (a.date.empty()) throw Error("", "--date", "a study needs a date (YYYY-MM-DD)");
  if (a.from.empty() != a.to.empty()) throw Error("", "--from/--to", "give both --from and --to, or neither (sunrise to sunset)");
  StudyOptions o;
  o.site.latitude_deg = a.latitude;
  o.site.longitude_deg = a.longitude;
  o.site.elevation_m = a.elevation_m;
  o.solar.refraction = !a.no_refraction;
  o.solar.delta_t_seconds = a.delta_t_seconds;
  StudySchedule& s = o.schedule;
  s.first_date = parse_date(a.date, "--date");
  s.last_date = a.end_date.empty() ? s.first_date : parse_date(a.end_date, "--end-date");
  s.day_step = a.day_step;
  s.step_minutes = a.step_minutes;
  if (!a.from.empty()) {
    s.window = DayWindow::clock;
    s.from_minutes = parse_clock_minutes(a.from, "--from");
    s.to_minutes = parse_clock_minutes(a.to, "--to");
  }
  o.north = {a.z_up ? UpAxis::z : UpAxis::y, a.north_deg};
  o.sun_angular_diameter_deg = a.sun_diameter_deg;
  o.sun_shadow_samples = a.shadow_samples;
  o.sun_intensity = a.sun_intensity;
  o.sky_ambient = Color(a.sky);
  o.keep_lights = a.keep_lights;
  o.render = a.render;
  o.render.aovs = study_frame_aovs(a.occluders);
  if (!a.frames.empty()) {
    const auto [i, n] = parse_slice(a.frames, "--frames");
    o.slice = {i, n};
  }
  o.zone = load_time_zone(a.tz);
  validate_study_options(o);  // before the scene loads: bad flags fail fast
  return o;
}

int run_study_command(StudyArgs& args) {
  StudyOptions options = study_options(args);
  const bool write_frames = !args.no_frames;
  if (write_frames) image_format_for(args.name);  // an unknown extension fails now, not after the first frame

  const uint64_t max_memory =
      args.max_memory.empty() ? default_memory_limit() : parse_byte_size(args.max_memory, "--max-memory");
  args.scene.load.max_memory_bytes = max_memory;
  options.max_memory_bytes = max_memory;
  LoadedScene loaded = load_scene(args.scene.scene, args.scene.load);
  Scene& scene = loaded.scene;
  // The scene file's render settings apply where no flag was given.
  const SceneSettings& settings = loaded.settings;
  RenderOptions& r = options.render;
  if (!given(args.width_flag) && settings.width) r.width = *settings.width;
  if (!given(args.height_flag) && settings.height) r.height = *settings.height;
  if (!given(args.spp_flag) && settings.spp) r.spp = *settings.spp;
  if (!given(args.shading_flag) && settings.shading) r.shading.mode = *settings.shading;
  if (!given(args.model_flag) && settings.model) r.shading.model = *settings.model;
  validate_study_options(options);
  if (!args.quiet) print_warnings(scene);

  Camera camera;
  if (!args.plan.empty()) {
    if (given(args.camera_flag)) throw Error("", "--camera", "give --camera or --plan, not both");
    camera = plan_view_camera(scene, parse_vec3(args.plan, "--plan"), args.plan_half_height_m, options.north,
                              r.width, r.height);
  } else {
    bool framed = false;
    camera = choose_camera(scene, args.scene.scene, given(args.camera_flag) ? &args.camera : nullptr,
                           static_cast<float>(r.width) / static_cast<float>(r.height), framed);
    if (framed && !args.quiet) {
      fmt::print(stderr, "phongrt: note: {}: no camera; using one that frames the whole scene (or use --plan)\n",
                 args.scene.scene);
    }
  }
  add_study_sun(scene, options);
  const std::vector<StudyFrame> frames = study_frames(options);
  if (write_frames) check_study_frame_paths(args.name, frames);
  make_output_folder(args.output_dir);
  const fs::path dir(args.output_dir);
  const Accel accel(scene);
  const StudyFingerprint fingerprint = study_fingerprint(scene, args.scene.scene, camera, options, frames);
  write_text_file((dir / "sun.csv").string(), sun_csv(frames));

  // Each frame's image: every AOV in an EXR (light 0 is the sun), the sun's time and angles in its header.
  OutputOptions output;
  output.exposure_ev = args.exposure_ev;
  output.half_float = args.half;
  std::vector<std::string> names;
  for (const Light& light : scene.lights) names.push_back(light.name);
  output.light_layer_names = light_layer_names(names);
  RenderOptions recorded = options.render;
  recorded.aovs.add(Aov::light_visibility);
  // Frames are written on writer threads while the next ones render: as many threads as asked (or as the
  // machine has), and a film buffer for each plus one, within a quarter of the memory budget.
  std::unique_ptr<FrameWriter> writer;
  if (write_frames) {
    const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = args.write_threads > 0 ? args.write_threads : hardware;
    const uint64_t film_bytes = study_film_bytes(recorded, scene.lights.size());
    const uint64_t affordable = std::max<uint64_t>(1, max_memory / 4 / std::max<uint64_t>(1, film_bytes));
    const int slots = static_cast<int>(std::min<uint64_t>(affordable, static_cast<uint64_t>(threads) + 1));
    writer = std::make_unique<FrameWriter>(std::min(threads, slots), slots);
  }
  const StudyFrameSink sink = [&](const StudyFrame& frame, const Film& film) {
    if (!write_frames) return;
    const fs::path file = dir / study_frame_path(args.name, frame);
    if (file.has_parent_path()) make_output_folder(file.parent_path().string());  // a pattern may name subfolders
    const std::string path = file.string();
    // The header records the scene as it is now (its sun is this frame's), not when the write runs.
    OutputOptions o = output;
    o.metadata = study_frame_metadata(frame, {&scene, &camera, &recorded, args.scene.scene, path});
    const bool png = args.png && image_format_for(path) != ImageFormat::png;
    writer->write(film, [path, o = std::move(o), png](const Film& copy) {
      write_image(path, copy, o);
      if (png) write_image((fs::path(path).replace_extension(".png")).string(), copy, o);
    });
  };

  StudyBar bar(!args.quiet);
  options.progress = [&bar](const StudyProgress& p) { bar.update(p); };
  InterruptGuard interrupt;
  options.cancel = interrupt.flag();
  StudyStats stats;
  SunHoursCounts counts = run_study(scene, accel, camera, frames, options, sink, &stats);
  const auto writes_start = std::chrono::steady_clock::now();
  if (writer) writer->finish();  // the last frames' writes
  const double final_writes_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - writes_start).count();
  bar.finish();
  if (stats.cancelled) {
    fmt::print(stderr, "phongrt: interrupted after {} frames; the frames written are complete, no sun-hours map "
                       "written\n", counts.frames);
    return interrupt.exit_code();
  }
  counts.study_hash = fingerprint.hash;
  counts.study_description = fingerprint.description;

  std::string map_path;
  if (options.slice.count == 1) {
    map_path = (dir / "sun_hours.exr").string();
    write_sun_hours_exr(map_path, counts);
    write_sun_hours_map((dir / "sun_hours.png").string(), counts, args.colormap);
  } else {
    map_path = (dir / fmt::format("sun_hours.part-{}-of-{}.exr", options.slice.index, options.slice.count)).string();
    write_sun_hours_exr(map_path, counts);
  }

  if (!args.quiet) {
    const double per_frame = counts.frames ? stats.frames_seconds / counts.frames : 0.0;
    fmt::print("{} frames of {} (slice {}/{}), {} with the sun up, {}x{}, {} spp x {} sun rays; primary hits "
               "{:.3f} s once, {:.3f} s per frame, waiting for frame writes {:.3f} s; {:g} daylight hours -> {}\n",
               counts.frames, frames.size(), options.slice.index, options.slice.count, counts.sun_up_frames,
               options.render.width, options.render.height, counts.spp, counts.shadow_samples, stats.trace_seconds,
               per_frame, stats.sink_seconds + final_writes_seconds, daylight_hours(counts), map_path);
  }
  return 0;
}

int run_merge_command(const MergeArgs& args) {
  std::vector<std::string> paths;
  for (const std::string& part : args.parts) {
    std::error_code ec;
    if (!fs::is_directory(part, ec)) {
      paths.push_back(part);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(part, ec)) {
      const std::string file = entry.path().filename().string();
      if (file.rfind("sun_hours.part-", 0) == 0 && entry.path().extension() == ".exr") found.push_back(entry.path().string());
    }
    if (found.empty()) throw Error(part, "", "holds no sun_hours.part-*.exr files");
    std::sort(found.begin(), found.end());
    paths.insert(paths.end(), found.begin(), found.end());
  }
  std::vector<SunHoursCounts> parts;
  for (const std::string& path : paths) parts.push_back(read_sun_hours_exr(path));
  const SunHoursCounts merged = merge_sun_hours(parts, paths);
  make_output_folder(args.output_dir);
  const fs::path dir(args.output_dir);
  const std::string map_path = (dir / "sun_hours.exr").string();
  write_sun_hours_exr(map_path, merged);
  write_sun_hours_map((dir / "sun_hours.png").string(), merged, args.colormap);
  if (!args.quiet) {
    fmt::print("merged {} slices, {} frames, {} with the sun up, {:g} daylight hours -> {}\n", parts.size(),
               merged.frames, merged.sun_up_frames, daylight_hours(merged), map_path);
  }
  return 0;
}

}  // namespace

void add_study_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<StudyArgs>();
  StudyArgs& a = *args;
  CLI::App* cmd = app.add_subcommand("study", "Sun and shadow study: frames over a day or days, sun.csv, sun-hours map");
  add_scene_flags(cmd, a.scene);
  cmd->add_option("-o,--output", a.output_dir, "Output folder (created when missing)");
  a.lat_flag = cmd->add_option("--lat", a.latitude, "Site latitude in degrees, north positive");
  a.lon_flag = cmd->add_option("--lon", a.longitude, "Site longitude in degrees, east positive");
  cmd->add_option("--site-elevation", a.elevation_m, "Site height above sea level in metres")->capture_default_str();
  cmd->add_option("--tz", a.tz, "Time zone: hours east of UTC (+1, -7, 5.5) or an IANA name (Europe/Zurich)");
  cmd->add_option("--date", a.date, "Date of the study, YYYY-MM-DD (local); the first day of a range");
  cmd->add_option("--end-date", a.end_date, "Last day of a range of days, YYYY-MM-DD (inclusive)");
  cmd->add_option("--day-step", a.day_step, "Study every N-th day of the range")->capture_default_str();
  cmd->add_option("--from", a.from, "First local time HH:MM (with --to; neither: sunrise to sunset)");
  cmd->add_option("--to", a.to, "Last local time HH:MM (inclusive)");
  cmd->add_option("--step", a.step_minutes, "Minutes between frames; each frame stands for the step centred on it")
      ->capture_default_str();
  cmd->add_option("--north", a.north_deg, "Angle of true north in the ground plane, degrees clockwise seen from above "
                                          "(0: north = -Z, or +Y with --z-up)")
      ->capture_default_str();
  cmd->add_flag("--z-up", a.z_up, "The scene's coordinates are Z-up (north = +Y, east = +X)");
  cmd->add_flag("--no-refraction", a.no_refraction, "Geometric sun elevation, without atmospheric refraction");
  cmd->add_option("--delta-t", a.delta_t_seconds, "TT - UT1 in seconds (SPA's delta T)")->capture_default_str();
  cmd->add_option("--sun-diameter", a.sun_diameter_deg, "Angular diameter of the sun in degrees (0.53: soft edges)")
      ->capture_default_str();
  cmd->add_option("--shadow-samples", a.shadow_samples, "Shadow rays per pixel sample for a sun with a diameter")
      ->capture_default_str();
  cmd->add_option("--sun-intensity", a.sun_intensity, "Intensity of the sun light")->capture_default_str();
  cmd->add_option("--sky", a.sky, "Ambient sky light while the sun is up (grey)")->capture_default_str();
  cmd->add_flag("--keep-lights", a.keep_lights, "Keep the scene's own lights and ambient next to the sun");
  RenderOptions& r = a.render;
  a.camera_flag = cmd->add_option("--camera", a.camera, "Camera by name or index (default: the scene's first)");
  a.width_flag = cmd->add_option("--width", r.width, "Image width in pixels")->capture_default_str();
  a.height_flag = cmd->add_option("--height", r.height, "Image height in pixels")->capture_default_str();
  a.spp_flag = cmd->add_option("--spp", r.spp, "Samples per pixel (1 = the pixel centre)")->capture_default_str();
  cmd->add_option("--seed", r.seed, "Seed of the sample patterns")->capture_default_str();
  cmd->add_option("--threads", r.threads, "Worker threads (0 = all)")->capture_default_str()->check(CLI::Range(0, 1024));
  a.shading_flag = add_shading_flag(cmd, r.shading.mode);
  a.model_flag = add_model_flag(cmd, r.shading.model);
  cmd->add_option("--max-memory", a.max_memory, "Refuse scenes needing more (e.g. 8G; default: half the RAM)");
  cmd->add_option("--plan", a.plan, "Plan view instead of the scene's camera: orthographic, from above, north up, "
                                    "centred on X,Y,Z");
  cmd->add_option("--plan-size", a.plan_half_height_m, "Plan view: metres from the centre to the top edge")
      ->capture_default_str();
  cmd->add_option("--frames", a.frames, "Render only slice i of n (i/n, 1-based): frame k goes to slice k mod n + 1");
  cmd->add_option("--name", a.name, "Frame image names in the folder: {timestamp} and/or %05d; the extension picks "
                                    "the format (.exr holds every AOV)")
      ->capture_default_str();
  cmd->add_flag("--occluders", a.occluders, "Frame EXRs also name each pixel's sun occluder (light.sun.occluder)");
  cmd->add_flag("--png", a.png, "Also write a PNG of each frame next to its image");
  cmd->add_flag("--no-frames", a.no_frames, "Write no frame images, only sun.csv and the sun-hours map");
  cmd->add_option("--write-threads", a.write_threads, "Threads writing frame images while the study renders on "
                                                     "(0 = one per hardware thread)")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  cmd->add_option("--exposure", a.exposure_ev, "Exposure in stops (display formats)")->capture_default_str();
  cmd->add_flag("--half", a.half, "EXR colour channels as half floats");
  add_color_map_flag(cmd, a.colormap, "sun_hours.png");
  cmd->add_flag("-q,--quiet", a.quiet, "No progress bar and no summary line");
  cmd->callback([args, &run, cmd] {
    if (cmd->got_subcommand("merge")) return;
    run = [args] { return run_study_command(*args); };
  });

  auto merge = std::make_shared<MergeArgs>();
  CLI::App* merge_cmd =
      cmd->add_subcommand("merge", "Add up the sun-hours maps of a study's slices (files or folders of them)");
  merge_cmd->add_option("parts", merge->parts, "sun_hours.part-*.exr files, or folders holding them")->required();
  merge_cmd->add_option("-o,--output", merge->output_dir, "Output folder for sun_hours.exr and sun_hours.png")->required();
  add_color_map_flag(merge_cmd, merge->colormap, "sun_hours.png");
  merge_cmd->add_flag("-q,--quiet", merge->quiet, "No summary line");
  merge_cmd->callback([merge, &run] { run = [merge] { return run_merge_command(*merge); }; });
}

}  // namespace phongrt::cli
