// cli/render_command.cpp — `phongrt render` and `phongrt raster`: flags → RenderOptions/AccelOptions, load,
// the scene file's settings where no flag was given, extra lights, profile, camera, headlight; then trace
// (with checkpoints and clean interruption) or rasterize; write the image, its sidecar and per-light images.
#include "cli_util.h"
#include "commands.h"
#include "interrupt.h"
#include "progress.h"
#include "scene_args.h"

#include "phongrt/accel.h"
#include "phongrt/checkpoint.h"
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/profile.h"
#include "phongrt/raster.h"
#include "phongrt/render.h"
#include "phongrt/scene_load.h"

#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>

namespace phongrt::cli {
namespace {

struct RenderArgs {
  SceneArgs scene;
  std::string output = "render.png";
  std::string camera;
  RenderOptions render;
  AccelOptions accel;
  float shininess = 0.0f, ambient = 0.0f;
  bool no_shadows = false, quiet = false, split_lights = false, match_raster = false, no_overwrite = false;
  bool no_robust = false, no_cull = false;
  std::vector<std::string> aovs, lights;
  ProfileName profile = ProfileName::classic;
  std::string max_memory, checkpoint, resume;
  double checkpoint_interval = 60.0;
  OutputOptions output_options;
  // Flags whose absence lets the scene file's settings apply, or that are optional.
  CLI::Option *width_flag = nullptr, *height_flag = nullptr, *spp_flag = nullptr, *shading_flag = nullptr,
              *model_flag = nullptr, *output_flag = nullptr, *camera_flag = nullptr, *shininess_flag = nullptr,
              *ambient_flag = nullptr, *profile_flag = nullptr, *ao_samples_flag = nullptr,
              *ao_distance_flag = nullptr, *background_flag = nullptr;
  std::vector<float> background;
};

// ---- parsing of flag values (strings stop here) -------------------------------------------------------------

float parse_number(const std::string& text, const std::string& flag) {
  float value = 0.0f;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) {
    throw Error("", flag, "'" + text + "' is not a finite number");
  }
  return value;
}

std::vector<float> parse_numbers(const std::string& text, size_t count, const std::string& flag) {
  std::vector<float> values;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(',', start), text.size());
    values.push_back(parse_number(text.substr(start, end - start), flag));
    start = end + 1;
  }
  if (values.size() != count) throw Error("", flag, "expected " + std::to_string(count) + " comma-separated numbers in '" + text + "'");
  return values;
}

// --light point:x,y,z[:r,g,b[:intensity]] or dir:dx,dy,dz[:r,g,b[:intensity]].
Light parse_light(const std::string& spec, size_t index) {
  const std::string flag = "--light " + spec;
  std::vector<std::string> parts;
  size_t start = 0;
  while (start <= spec.size()) {
    const size_t end = std::min(spec.find(':', start), spec.size());
    parts.push_back(spec.substr(start, end - start));
    start = end + 1;
  }
  if (parts.size() < 2 || parts.size() > 4) throw Error("", flag, "expected TYPE:x,y,z[:r,g,b[:intensity]]");
  const std::vector<float> v = parse_numbers(parts[1], 3, flag);
  Light light;
  if (parts[0] == "point") {
    light.shape = PointLight{Vec3(v[0], v[1], v[2]), 0.0f};
  } else if (parts[0] == "dir" || parts[0] == "directional") {
    const Vec3 d(v[0], v[1], v[2]);
    if (!(glm::dot(d, d) > 0.0f)) throw Error("", flag, "the direction is zero");
    light.shape = DirectionalLight{glm::normalize(d), 0.0f};
  } else {
    throw Error("", flag, "unknown light type '" + parts[0] + "' (point or dir)");
  }
  if (parts.size() >= 3) {
    const std::vector<float> c = parse_numbers(parts[2], 3, flag);
    light.color = Color(c[0], c[1], c[2]);
    if (light.color.r < 0 || light.color.g < 0 || light.color.b < 0) throw Error("", flag, "negative colour");
  }
  if (parts.size() == 4) {
    light.intensity = parse_number(parts[3], flag);
    if (light.intensity < 0) throw Error("", flag, "negative intensity");
  }
  light.name = "cli" + std::to_string(index);
  return light;
}

// --aov names: "all", groups ("light" = its four layers), or single AOV names as aov_name() spells them.
AovSet parse_aovs(const std::vector<std::string>& names) {
  AovSet set;
  for (const std::string& name : names) {
    if (name == "all") {
      set = AovSet::all();
      continue;
    }
    if (name == "light") {
      set.add(Aov::light_diffuse).add(Aov::light_specular).add(Aov::light_visibility).add(Aov::light_occluder);
      continue;
    }
    bool found = false;
    for (uint32_t a = 0; a < static_cast<uint32_t>(Aov::count_); ++a) {
      if (aov_name(static_cast<Aov>(a)) == name) {
        set.add(static_cast<Aov>(a));
        found = true;
      }
    }
    if (!found) throw Error("", "--aov " + name, "unknown AOV (see phongrt render --aov list)");
  }
  return set;
}

void print_aov_list() {
  fmt::print("AOVs for --aov (comma-separated; EXR layers and channels in brackets):\n");
  fmt::print("  all                 every AOV below\n");
  fmt::print("  beauty              always written [R,G,B,A]\n");
  fmt::print("  ambient, emission, albedo       [<name>.R,G,B]\n");
  fmt::print("  N, P                world shading normal, world position [N.X,Y,Z] [P.X,Y,Z]\n");
  fmt::print("  Z                   camera-space depth along -Z [Z]\n");
  fmt::print("  object_id, primitive_id, material_id   UINT ids, 4294967295 = none\n");
  fmt::print("  light               the four per-light layers below\n");
  fmt::print("  light.diffuse, light.specular        [light.<name>.diffuse.R,G,B] ...\n");
  fmt::print("  light.visibility    share of shadow samples reaching the light [light.<name>.visibility]\n");
  fmt::print("  light.occluder      object id of the nearest blocker, UINT [light.<name>.occluder]\n");
}

// ---- preparing a render -------------------------------------------------------------------------------------


// Bytes of the film for these options.
uint64_t film_bytes(const RenderOptions& o, size_t lights) {
  return film_pixel_bytes(o.aovs, lights) * static_cast<uint64_t>(o.width) * static_cast<uint64_t>(o.height);
}

struct Prepared {
  LoadedScene loaded;
  Camera camera;
  RenderOptions options;
  AccelOptions accel;
  std::string output_path;
  bool cull_single_sided = false;
};

Prepared prepare(RenderArgs& args, bool raster) {
  Prepared p;
  RenderOptions& options = p.options;
  options = args.render;
  if (given(args.shininess_flag)) options.shading.shininess = args.shininess;
  if (given(args.ambient_flag)) options.shading.ambient_light = Color(args.ambient);
  if (given(args.background_flag)) options.background = Color(args.background[0], args.background[1], args.background[2]);
  options.shading.shadows = !args.no_shadows;
  options.aovs = parse_aovs(args.aovs);
  if (args.split_lights) options.aovs.add(Aov::light_diffuse).add(Aov::light_specular).add(Aov::light_visibility);
  p.accel = args.accel;
  p.accel.robust = !args.no_robust;
  const uint64_t max_memory = args.max_memory.empty() ? default_memory_limit() : parse_byte_size(args.max_memory, "--max-memory");
  args.scene.load.max_memory_bytes = max_memory;
  // Flags are checked before loading (a flag stays wrong whatever the file says), and again with its settings.
  validate_render_options(options);
  if (given(args.output_flag)) image_format_for(args.output);
  if (given(args.ao_samples_flag) || given(args.ao_distance_flag)) validate_render_options(options);

  p.loaded = load_scene(args.scene.scene, args.scene.load);
  Scene& scene = p.loaded.scene;
  const SceneSettings& settings = p.loaded.settings;
  if (!given(args.width_flag) && settings.width) options.width = *settings.width;
  if (!given(args.height_flag) && settings.height) options.height = *settings.height;
  if (!given(args.spp_flag) && settings.spp) options.spp = *settings.spp;
  if (!given(args.shading_flag) && settings.shading) options.shading.mode = *settings.shading;
  if (!given(args.model_flag) && settings.model) options.shading.model = *settings.model;
  if (!given(args.ao_samples_flag) && settings.ao_samples) options.shading.ao_samples = *settings.ao_samples;
  if (!given(args.ao_distance_flag) && settings.ao_distance) options.shading.ao_distance = *settings.ao_distance;
  p.output_path = !given(args.output_flag) && settings.output ? *settings.output : args.output;
  validate_render_options(options);
  const ImageFormat format = image_format_for(p.output_path);  // before the render, not after
  const bool extra_aovs = (options.aovs.bits & ~AovSet{}.bits) != 0;
  if (format != ImageFormat::exr && extra_aovs && !args.split_lights) {
    throw Error(p.output_path, "--aov", "AOV layers need an .exr output (or --split-lights for per-light PNGs)");
  }
  if (args.no_overwrite && std::filesystem::exists(p.output_path)) {
    throw Error(p.output_path, "--no-overwrite", "the output exists; not replacing it", ErrorKind::output);
  }
  for (size_t i = 0; i < args.lights.size(); ++i) scene.lights.push_back(parse_light(args.lights[i], i));

  if (!args.quiet) print_warnings(scene);
  bool framed = false;
  p.camera = choose_camera(scene, args.scene.scene, given(args.camera_flag) ? &args.camera : nullptr, static_cast<float>(options.width) / static_cast<float>(options.height), framed);
  if (!args.quiet) {
    if (framed) {
      fmt::print(stderr, "phongrt: note: {}: no camera; using one that frames the whole scene\n", args.scene.scene);
    }
    if (const std::optional<std::string> mismatch = aspect_mismatch(p.camera, options.width, options.height)) {
      fmt::print(stderr, "phongrt: warning: {}: {}\n", args.scene.scene, *mismatch);
    }
  }
  if (scene.lights.empty()) {
    scene.lights.push_back(headlight(p.camera));
    if (!args.quiet) {
      fmt::print(stderr,
                 "phongrt: note: {}: no lights; adding a headlight (white, directional, from over the "
                 "camera's left shoulder)\n",
                 args.scene.scene);
    }
  }
  if (given(args.profile_flag)) apply_profile(parity_profile(args.profile), scene, options, p.accel);
  if (args.match_raster || raster) apply_match_raster(options, p.accel);
  if (raster && args.no_cull) p.accel.cull_single_sided = false;
  p.cull_single_sided = p.accel.cull_single_sided;

  // What the image buffers need, against the same cap as the scene.
  const uint64_t needed = film_bytes(options, scene.lights.size());
  if (needed > max_memory) {
    throw Error(p.output_path, "",
                fmt::format("the image buffers would need {} MiB (limit {} MiB): fewer pixels or AOVs, or --max-memory",
                            needed >> 20, max_memory >> 20));
  }
  return p;
}

// Writes the image, then the sidecar and per-light images the options ask for.
void write_outputs(const RenderArgs& args, const Prepared& p, const Film& film) {
  const Scene& scene = p.loaded.scene;
  OutputOptions output = args.output_options;
  std::vector<std::string> names;
  for (const Light& light : scene.lights) names.push_back(light.name);
  output.light_layer_names = light_layer_names(names);
  const RenderRecord record{&scene, &p.camera, &p.options, args.scene.scene, p.output_path};
  output.metadata = render_metadata(record);
  write_image(p.output_path, film, output);
  const bool extra_aovs = (p.options.aovs.bits & ~AovSet{}.bits) != 0;
  if (extra_aovs) {
    const std::filesystem::path out(p.output_path);
    write_text_file((out.parent_path() / out.stem()).string() + ".json", render_sidecar(record));
  }
  if (args.split_lights) write_light_images(p.output_path, film, output.light_layer_names, output);
}

void print_summary(const Prepared& p, const RenderStats& stats, const char* verb) {
  const double mrays = static_cast<double>(stats.primary_rays + stats.shadow_rays) / 1e6;
  fmt::print("{} {}x{}, {} spp, {} triangles, {} lights, {:.2f}M primary + {:.2f}M shadow rays, {:.3f} s, "
             "{:.1f} Mrays/s -> {}\n",
             verb, p.options.width, p.options.height, p.options.spp, triangle_count(p.loaded.scene),
             p.loaded.scene.lights.size(), static_cast<double>(stats.primary_rays) / 1e6,
             static_cast<double>(stats.shadow_rays) / 1e6, stats.seconds, stats.seconds > 0 ? mrays / stats.seconds : 0.0,
             p.output_path);
}

int run_render(RenderArgs& args) {
  Prepared p = prepare(args, false);
  const Scene& scene = p.loaded.scene;
  RenderOptions& options = p.options;
  const uint64_t input_hash = render_input_hash(scene, p.camera, options);

  // A checkpoint to resume from must be of this very render.
  Film film;
  std::vector<uint8_t> tile_state(tile_count(options), 0);
  const std::string checkpoint_path = !args.checkpoint.empty() ? args.checkpoint : args.resume;
  if (!args.resume.empty()) {
    Checkpoint checkpoint = read_checkpoint(args.resume);
    if (checkpoint.tile_size != options.tile_size) {  // (the tiles' default was 16 before it was 64)
      throw Error(args.resume, "--resume",
                  fmt::format("the checkpoint's tiles are {0} pixels, this render's {1}; resume with --tile-size {0}",
                              checkpoint.tile_size, options.tile_size));
    }
    if (checkpoint.input_hash != input_hash || checkpoint.tile_size != options.tile_size ||
        checkpoint.film.width != options.width || checkpoint.film.height != options.height ||
        checkpoint.film.aovs.bits != options.aovs.bits || checkpoint.film.light_count != scene.lights.size()) {
      throw Error(args.resume, "--resume", "the checkpoint is of a different scene or different settings; not mixing them");
    }
    film = std::move(checkpoint.film);
    tile_state = std::move(checkpoint.tile_state);
  }
  const Accel accel(scene, p.accel);

  InterruptGuard interrupt;
  options.cancel = interrupt.flag();
  options.tile_state = &tile_state;
  ProgressBar bar("rendering", !args.quiet);
  auto last_checkpoint = std::chrono::steady_clock::now();
  std::string checkpoint_error;
  options.progress = [&](const RenderProgress& progress) {
    bar.update(progress);
    // Periodic checkpoints, from the worker that reports progress (the callback is serialised).
    if (checkpoint_path.empty() || progress.tiles_done == progress.tiles_total) return;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_checkpoint).count() < args.checkpoint_interval) return;
    last_checkpoint = now;
    try {
      write_checkpoint(checkpoint_path, snapshot_checkpoint(film, tile_state, options.tile_size, input_hash));
    } catch (const Error& e) {
      checkpoint_error = e.what();
      interrupt.request_stop();  // a render that cannot save its progress stops rather than risk more hours
    }
  };
  RenderStats stats;
  render(scene, accel, p.camera, options, film, &stats);
  bar.finish();
  if (!checkpoint_error.empty()) throw Error("", "--checkpoint", checkpoint_error, ErrorKind::output);

  if (stats.cancelled) {
    if (!checkpoint_path.empty()) {
      write_checkpoint(checkpoint_path, snapshot_checkpoint(film, tile_state, options.tile_size, input_hash));
      fmt::print(stderr, "phongrt: interrupted; finished tiles saved to {} (continue with --resume {})\n",
                 checkpoint_path, checkpoint_path);
    } else {
      fmt::print(stderr, "phongrt: interrupted; nothing written\n");
    }
    return interrupt.exit_code();
  }
  write_outputs(args, p, film);
  if (!checkpoint_path.empty()) std::filesystem::remove(checkpoint_path);  // the render is complete
  if (!args.quiet) print_summary(p, stats, "rendered");
  return 0;
}

int run_raster(RenderArgs& args) {
  const Prepared p = prepare(args, true);
  RenderStats stats;
  const Film film = rasterize(p.loaded.scene, p.camera, p.options, p.cull_single_sided, &stats);
  write_outputs(args, p, film);
  if (!args.quiet) print_summary(p, stats, "rasterized");
  return 0;
}

// The flags `render` and `raster` share; `tracing` adds those only a ray tracer has.
void add_render_flags(CLI::App* cmd, RenderArgs& a, bool tracing) {
  RenderOptions& r = a.render;
  add_scene_flags(cmd, a.scene);
  a.output_flag = cmd->add_option("-o,--output", a.output, "Output image; the format follows the extension")
                      ->capture_default_str();
  a.camera_flag = cmd->add_option("--camera", a.camera, "Camera by name or index (default: the scene's first)");
  a.width_flag = cmd->add_option("--width", r.width, "Image width in pixels")->capture_default_str();
  a.height_flag = cmd->add_option("--height", r.height, "Image height in pixels")->capture_default_str();
  a.shading_flag = add_shading_flag(cmd, r.shading.mode);
  a.model_flag = add_model_flag(cmd, r.shading.model);
  a.profile_flag =
      cmd->add_option("--profile", a.profile, "Parity profile: every convention of one engine at once")
          ->type_name("NAME")
          ->transform(choices(std::map<std::string, ProfileName>{
              {"classic", ProfileName::classic}, {"khr", ProfileName::khr}, {"three", ProfileName::three}}));
  a.shininess_flag =
      cmd->add_option("--shininess", a.shininess, "Specular exponent for every material")->check(CLI::Range(0.0f, 1e5f));
  a.ambient_flag =
      cmd->add_option("--ambient", a.ambient, "Ambient light intensity ia (grey)")->check(CLI::Range(0.0f, 1e6f));
  a.background_flag = cmd->add_option("--background", a.background, "Background colour R G B (linear)")
                          ->expected(3)
                          ->delimiter(',')
                          ->check(CLI::Range(0.0f, 1e6f));
  cmd->add_option("--light", a.lights, "Add a light: point:x,y,z[:r,g,b[:intensity]] or dir:dx,dy,dz[...]")
      ->take_all();
  cmd->add_option("--aov", a.aovs, "AOV layers for an EXR output: all, or names (see --aov list)")->delimiter(',');
  cmd->add_flag("--split-lights", a.split_lights, "Also write each light's contribution and shadow mask as images");
  cmd->add_option("--max-memory", a.max_memory, "Refuse scenes and images needing more (e.g. 8G; default: half the RAM)");
  cmd->add_flag("--no-overwrite", a.no_overwrite, "Refuse to replace an existing output");
  cmd->add_option("--threads", r.threads, "Worker threads (0 = all)")->capture_default_str()->check(CLI::Range(0, 1024));
  cmd->add_option("--exposure", a.output_options.exposure_ev, "Exposure in stops (display formats)")->capture_default_str();
  cmd->add_option("--tonemap", a.output_options.tone_map, "Tone map (display formats)")
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, ToneMap>{
          {"none", ToneMap::none}, {"reinhard", ToneMap::reinhard}, {"aces", ToneMap::aces}}))
      ->default_str("none");
  cmd->add_flag("-q,--quiet", a.quiet, "No progress bar, notes, warnings or summary line");
  if (!tracing) {
    cmd->add_flag("--no-cull", a.no_cull, "Draw back faces of single-sided materials too");
    return;
  }
  a.spp_flag = cmd->add_option("--spp", r.spp, "Samples per pixel (1 = the pixel centre)")->capture_default_str();
  cmd->add_flag("--no-shadows", a.no_shadows, "Trace no shadow rays");
  cmd->add_flag("--match-raster", a.match_raster,
                "What a rasterizer without shadow maps draws: 1 sample, no shadows or AO, back faces culled");
  a.ao_samples_flag = cmd->add_option("--ao-samples", r.shading.ao_samples, "Ambient occlusion rays per sample (0 = flat ambient)")
                          ->check(CLI::Range(0, 4096));
  a.ao_distance_flag = cmd->add_option("--ao-distance", r.shading.ao_distance, "How far ambient occlusion rays look");
  cmd->add_option("--seed", r.seed, "Seed of the sample patterns")->capture_default_str();
  cmd->add_option("--filter", r.filter, "Pixel filter")
      ->type_name("NAME")
      ->transform(
          choices(std::map<std::string, PixelFilter>{{"box", PixelFilter::box}, {"gaussian", PixelFilter::gaussian}}))
      ->default_str("box");
  cmd->add_option("--checkpoint", a.checkpoint, "Save finished tiles here periodically and when interrupted");
  cmd->add_option("--checkpoint-interval", a.checkpoint_interval, "Seconds between checkpoints")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_option("--resume", a.resume, "Continue the render saved in this checkpoint");
  cmd->add_option("--bvh-quality", a.accel.quality, "Embree BVH build quality")
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, BvhQuality>{
          {"low", BvhQuality::low}, {"medium", BvhQuality::medium}, {"high", BvhQuality::high}}))
      ->default_str("medium");
  cmd->add_flag("--compact", a.accel.compact, "Smaller BVH (about a third less memory, about 20% slower)");
  cmd->add_flag("--no-robust", a.no_robust, "Embree's faster, non-watertight triangle test (rare specks at edges)");
  cmd->add_option("--tile-size", r.tile_size, "Tile side in pixels")->capture_default_str()->check(CLI::Range(4, 1024));
  cmd->add_option("--packet-width", r.packet_width, "Rays per packet: 8, 16, or 0 for the CPU's native width")
      ->capture_default_str()
      ->check(CLI::IsMember({0, 8, 16}));
}

}  // namespace

void add_render_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Ray-trace a scene to an image (PNG, JPEG, TIFF or EXR with AOVs)");
  add_render_flags(cmd, *args, true);
  cmd->callback([args, &run] {
    if (std::find(args->aovs.begin(), args->aovs.end(), "list") != args->aovs.end()) {
      run = [] {
        print_aov_list();
        return 0;
      };
      return;
    }
    run = [args] { return run_render(*args); };
  });

  auto raster_args = std::make_shared<RenderArgs>();
  CLI::App* raster = app.add_subcommand(
      "raster", "Rasterize a scene as a GPU without shadow maps would, shaded by the same code as render");
  add_render_flags(raster, *raster_args, false);
  raster->callback([raster_args, &run] { run = [raster_args] { return run_raster(*raster_args); }; });
}

}  // namespace phongrt::cli
