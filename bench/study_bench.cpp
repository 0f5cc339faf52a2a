// study_bench — what a sun study saves: a study of N time steps (primary hits traced once, then only the sun's
// shading and shadow rays per step) against N single renders of the same scene, image size, sun and AOVs.
// The two are measured side by side, alternating, several times; medians of wall and CPU time are reported,
// because the machine is shared and noisy. Image writing is excluded from both, then measured with it
// (`--writing`), the same files and writer on both sides: each write in its turn, then on FrameWriter's
// threads. `--only SIDE` runs one side (for a profiler); `--smoke` runs it tiny, for the test suite.
#include "bench_scenes.h"

#include "phongrt/accel.h"
#include "phongrt/default_scene.h"
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/study.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

namespace phongrt::bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU seconds of the process so far (every thread, user and system): less disturbed than wall time by the
// other work on a shared machine.
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

struct Settings {
  std::string scene = "default";
  int width = 960, height = 540, spp = 1, steps = 50, reps = 3;
  double sun_diameter_deg = 0.0;
  int shadow_samples = 16;
  bool all_aovs = true;
  bool writing = false;
  std::string only;  // run one side only (for profiling): renders, renders_lean, study_frames, study_map
};

Scene load(const std::string& name) {
  return name == "default" ? make_default_scene() : make_bench_scene(name, "--scene");
}

int run(const Settings& s) {
  Scene scene = load(s.scene);
  if (scene.cameras.empty()) throw Error(s.scene, "", "the scene has no camera");
  const Camera camera = scene.cameras.front();
  StudyOptions options;
  options.site = {47.3769, 8.5417, 408.0};  // Zurich, midsummer: the sun is up in every step
  options.zone = load_time_zone("Europe/Zurich");
  options.schedule.first_date = options.schedule.last_date = {2024, 6, 21};
  options.schedule.window = DayWindow::clock;
  options.schedule.step_minutes = std::max(1, 600 / s.steps);
  options.schedule.from_minutes = 7 * 60;
  options.schedule.to_minutes = 7 * 60 + (s.steps - 1) * options.schedule.step_minutes;
  options.sun_angular_diameter_deg = s.sun_diameter_deg;
  options.sun_shadow_samples = s.shadow_samples;
  options.render.width = s.width;
  options.render.height = s.height;
  options.render.spp = s.spp;
  options.render.aovs = s.all_aovs ? study_frame_aovs() : AovSet{}.add(Aov::light_visibility);
  add_study_sun(scene, options);
  const Accel accel(scene);
  const std::vector<StudyFrame> frames = study_frames(options);
  if (static_cast<int>(frames.size()) != s.steps) throw Error("", "bench", "schedule did not give the step count");

  // The same frame as a single render: the scene's sun set to that time, the study's sky, options and AOVs.
  const auto render_frame = [&](const StudyFrame& f, const RenderOptions& base, Film& film) {
    RenderOptions single = base;
    single.shading.shadows = true;
    single.shading.ambient_light = f.sun_up ? options.sky_ambient : Color(0.0f);
    scene.lights[0] = study_sun_light(f, options);
    render(scene, accel, camera, single, film);
  };
  RenderOptions lean = options.render;  // what the sun-hours map alone needs of a render
  lean.aovs = AovSet{}.add(Aov::light_visibility);

  const fs::path dir = fs::temp_directory_path() / fmt::format("phongrt_study_bench_{}", ::getpid());
  if (s.writing) fs::create_directories(dir);
  std::vector<std::string> names;
  for (const Light& light : scene.lights) names.push_back(light.name);
  OutputOptions output;
  output.light_layer_names = light_layer_names(names);
  const StudyFrameSink keep_frames = [](const StudyFrame&, const Film&) {};  // shaded, not written

  enum Side { renders, renders_lean, study_frames_side, study_map, count_ };
  std::vector<double> t[count_], cpu[count_], trace_t, build_t;
  std::vector<double> study_write_t[2], renders_write_t[2], study_write_cpu[2], renders_write_cpu[2];  // [overlapped]
  const int writer_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (int rep = 0; rep <= s.reps; ++rep) {  // rep 0 warms caches, page tables and thread pools: dropped
    const bool keep = rep > 0;
    // Rotate which side goes first, so a slow phase of the shared machine does not fall on one side only.
    for (int k = 0; k < count_; ++k) {
      const Side side = static_cast<Side>((k + rep) % count_);
      static const char* const side_names[] = {"renders", "renders_lean", "study_frames", "study_map"};
      if (!s.only.empty() && s.only != side_names[side]) continue;
      const auto start = Clock::now();
      const double cpu_start = cpu_seconds();
      Film film;  // reused across one side's frames, as a study reuses its own
      StudyStats stats;
      switch (side) {
        case renders:
          for (const StudyFrame& f : frames) render_frame(f, options.render, film);
          break;
        case renders_lean:
          for (const StudyFrame& f : frames) render_frame(f, lean, film);
          break;
        case study_frames_side:
          run_study(scene, accel, camera, frames, options, keep_frames, &stats);
          break;
        case study_map:
          run_study(scene, accel, camera, frames, options, {}, &stats);
          if (keep) trace_t.push_back(stats.trace_seconds);
          break;
        case count_:
          break;
      }
      if (keep) {
        t[side].push_back(seconds_since(start));
        cpu[side].push_back(cpu_seconds() - cpu_start);
      }
    }
    if (keep) {
      const auto start = Clock::now();
      const Accel rebuilt(scene);
      build_t.push_back(seconds_since(start));
    }
    if (s.writing && keep) {
      // Like with like: the same frames, files and writer on both sides; first each frame written in its turn on
      // the rendering thread (as separate `phongrt render` runs write), then handed to writer threads while the
      // next frames render (what `phongrt study` does), which the renders get too.
      for (int overlapped = 0; overlapped < 2; ++overlapped) {
        std::unique_ptr<FrameWriter> writer;
        const auto write = [&](const StudyFrame& f, const Film& film) {
          const std::string path = (dir / study_frame_path("frame_{timestamp}.exr", f)).string();
          if (!writer) return write_image(path, film, output);
          writer->write(film, [path, &output](const Film& copy) { write_image(path, copy, output); });
        };
        for (int k = 0; k < 2; ++k) {
          const bool study_side = (k + rep) % 2 == 0;  // alternate which goes first
          if (overlapped) writer = std::make_unique<FrameWriter>(writer_threads, writer_threads + 1);
          const auto start = Clock::now();
          const double cpu_start = cpu_seconds();
          if (study_side) {
            const SunHoursCounts counts = run_study(scene, accel, camera, frames, options, write);
            if (writer) writer->finish();
            write_sun_hours_exr((dir / "sun_hours.exr").string(), counts);
            write_sun_hours_png((dir / "sun_hours.png").string(), counts);
          } else {
            Film film;
            for (const StudyFrame& f : frames) {
              render_frame(f, options.render, film);
              write(f, film);
            }
            if (writer) writer->finish();
          }
          (study_side ? study_write_t : renders_write_t)[overlapped].push_back(seconds_since(start));
          (study_side ? study_write_cpu : renders_write_cpu)[overlapped].push_back(cpu_seconds() - cpu_start);
          writer.reset();
        }
      }
    }
  }
  if (s.writing) fs::remove_all(dir);

  const double r = median(t[renders]), r_lean = median(t[renders_lean]), build = median(build_t);
  const double sf = median(t[study_frames_side]), sm = median(t[study_map]);
  fmt::print("scene {} ({} triangles), {}x{}, {} spp, sun {} deg x {} rays, {} AOVs, {} threads, packets of {}; "
             "medians of {} repetitions\n",
             s.scene, triangle_count(scene), s.width, s.height, s.spp, s.sun_diameter_deg,
             s.sun_diameter_deg > 0 ? s.shadow_samples : 1, s.all_aovs ? "all but occluder" : "visibility-only",
             tbb::this_task_arena::max_concurrency(), Accel::native_packet_width(), s.reps);
  const auto cpu_ratio = [&](Side study, Side base) { return median(cpu[study]) / median(cpu[base]); };
  fmt::print("CPU seconds (medians): renders {:.3f}, renders with the visibility AOV only {:.3f}, study with frames "
             "{:.3f}, study map only {:.3f}\n",
             median(cpu[renders]), median(cpu[renders_lean]), median(cpu[study_frames_side]), median(cpu[study_map]));
  fmt::print("| {} steps | {} renders | study | study / renders | CPU-time ratio |\n|---|---:|---:|---:|---:|\n", s.steps,
             s.steps);
  fmt::print("| frames shaded (AOVs as above), no writing | {:.3f} s | {:.3f} s | {:.3f} | {:.3f} |\n", r, sf, sf / r,
             cpu_ratio(study_frames_side, renders));
  fmt::print("| sun-hours map only (renders: visibility AOV only) | {:.3f} s | {:.3f} s (primary hits {:.3f} s) | {:.3f} | "
             "{:.3f} |\n",
             r_lean, sm, median(trace_t), sm / r_lean, cpu_ratio(study_map, renders_lean));
  fmt::print("| sun-hours map only, renders each building the BVH ({:.3f} s) | {:.3f} s | {:.3f} s | {:.3f} | |\n", build,
             r_lean + s.steps * build, sm, sm / (r_lean + s.steps * build));
  if (s.writing) {
    for (int overlapped = 0; overlapped < 2; ++overlapped) {
      const double sw = median(study_write_t[overlapped]), rw = median(renders_write_t[overlapped]);
      fmt::print("| frames shaded and written as EXR, {} | {:.3f} s | {:.3f} s (and the map) | {:.3f} | {:.3f} |\n",
                 overlapped ? fmt::format("on {} writer threads while the next frames render (FrameWriter, both sides)",
                                          writer_threads)
                            : std::string("each in its turn on the rendering thread (both sides)"),
                 rw, sw, sw / rw, median(study_write_cpu[overlapped]) / median(renders_write_cpu[overlapped]));
    }
    fmt::print("| `phongrt study` (writer threads) against renders writing in turn (separate `phongrt render` runs) | "
               "{:.3f} s | {:.3f} s | {:.3f} | |\n",
               median(renders_write_t[0]), median(study_write_t[1]), median(study_write_t[1]) / median(renders_write_t[0]));
  }
  return 0;
}

}  // namespace
}  // namespace phongrt::bench

int main(int argc, char** argv) {
  using namespace phongrt::bench;
  CLI::App app{"phongrt sun-study benchmark: a study of N steps against N single renders", "study_bench"};
  Settings s;
  bool smoke = false;
  app.add_option("--scene", s.scene, "'default', KIND:COUNT (terrain, spheres, hall) or file:PATH")->capture_default_str();
  app.add_option("--width", s.width)->capture_default_str();
  app.add_option("--height", s.height)->capture_default_str();
  app.add_option("--spp", s.spp)->capture_default_str();
  app.add_option("--steps", s.steps, "Time steps of the study")->capture_default_str()->check(CLI::Range(1, 600));
  app.add_option("--reps", s.reps, "Timed repetitions (medians)")->capture_default_str()->check(CLI::Range(1, 100));
  app.add_option("--sun-diameter", s.sun_diameter_deg, "Sun's angular diameter in degrees")->capture_default_str();
  app.add_option("--shadow-samples", s.shadow_samples, "Shadow rays per sample for a sun with a diameter")
      ->capture_default_str();
  app.add_flag("!--visibility-only", s.all_aovs, "Only the beauty and the sun's visibility (no other AOVs)");
  app.add_flag("--writing", s.writing, "Also measure with each frame's EXR written");
  app.add_option("--only", s.only, "Run one side only, for a profiler: renders, renders_lean, study_frames or study_map");
  app.add_flag("--smoke", smoke, "Tiny run (for the test suite)");
  CLI11_PARSE(app, argc, argv);
  if (smoke) {
    s.width = 32;
    s.height = 18;
    s.steps = 3;
    s.reps = 1;
    s.writing = true;
  }
  try {
    return run(s);
  } catch (const std::exception& e) {
    fmt::print(stderr, "study_bench: error: {}\n", e.what());
    return 1;
  }
}
