// count_work.cpp — a fixed amount of rendering for an instruction counter (docs/performance.md): builds one
// benchmark scene, renders it twice (one thread, packets of 16 unless told) and traces the same rays once with
// bare Embree calls. Run it under `valgrind --tool=callgrind` (bench/count_work.sh does, and prints per-pixel
// counts of the render loop's parts against the ceiling); timing it means nothing.
#include "bench_scenes.h"
#include "ceiling.h"

#include "phongrt/error.h"
#include "phongrt/render.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace phongrt;
  CLI::App app{"phongrt instruction-count workload: two renders and one ceiling trace of a bench scene"};
  std::string scene_spec = "hall:300k";
  int width = 480, height = 270, packet_width = 16, renders = 2, spp = 1;
  bool shadows = true, all_aovs = false;
  app.add_option("--scene", scene_spec, "KIND:COUNT (terrain, spheres, hall) or file:PATH")->capture_default_str();
  app.add_option("--width", width)->capture_default_str()->check(CLI::Range(1, 8192));
  app.add_option("--height", height)->capture_default_str()->check(CLI::Range(1, 8192));
  app.add_option("--packet-width", packet_width, "8 or 16")->capture_default_str()->check(CLI::IsMember({8, 16}));
  app.add_flag("!--no-shadows", shadows, "Camera rays only");
  app.add_option("--spp", spp, "Samples per pixel; the ceiling casts the same camera rays")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_flag("--all-aovs", all_aovs, "Render every AOV (the bench's 'all AOVs' measurement)");
  app.add_option("--renders", renders, "Renders (count_work.sh divides by 2; more dilute the set-up in a profile)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  CLI11_PARSE(app, argc, argv);
  try {
    const Scene scene = bench::make_bench_scene(scene_spec, "--scene");
    const Accel accel(scene);
    RenderOptions options;
    options.width = width;
    options.height = height;
    options.threads = 1;
    options.packet_width = packet_width;
    options.shading.shadows = shadows;
    options.spp = spp;
    if (all_aovs) options.aovs = AovSet::all();
    Film film;
    for (int i = 0; i < renders; ++i) render(scene, accel, scene.cameras[0], options, film);
    bench::CeilingOptions ceiling_options;
    ceiling_options.width = width;
    ceiling_options.height = height;
    ceiling_options.packet_width = packet_width;
    ceiling_options.threads = 1;
    ceiling_options.shadows = shadows;
    const std::vector<Vec2> offsets = spp > 1 ? bench::sample_offsets(width, height, spp) : std::vector<Vec2>{};
    ceiling_options.spp = spp;
    ceiling_options.offsets = spp > 1 ? &offsets : nullptr;
    const bench::CeilingScene ceiling(scene, ceiling_options);
    const bench::CeilingResult traced = ceiling.trace(scene, scene.cameras[0], ceiling_options);
    fmt::print("{} {}x{}: {} renders, 1 ceiling trace ({} rays)\n", scene_spec, width, height, renders,
               traced.primary_rays + traced.shadow_rays);
  } catch (const std::exception& e) {
    fmt::print(stderr, "count_work: {}\n", e.what());
    return 2;
  }
  return 0;
}
