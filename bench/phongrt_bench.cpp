// phongrt_bench — the benchmark suite (docs/performance.md). Per scene: BVH build time, Mrays/s of the
// renderer against the bare-Embree ceiling on the same rays (render / ceiling), with all AOVs on (also against
// the ceiling of their closest-hit shadow queries, and against that ceiling plus a plain write of the film's bytes),
// 1→2 thread scaling, ms per frame, and peak resident memory per triangle (each scene measured in a child process). Measurements of one scene are interleaved frame by frame, each
// timed frame after an untimed one of the same work, and medians are reported, because the machine is shared and
// noisy. The largest real models in the shared scenes folder are measured like the procedural
// scenes (file:PATH), and their glTF load throughput (parse + accessor decode, then BVH build) is timed. `--smoke`
// runs everything tiny, for the test suite.
#include "bench_scenes.h"
#include "ceiling.h"

#include "phongrt/accel.h"
#include "phongrt/error.h"
#include "phongrt/render.h"
#include "phongrt/scene_gltf.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <sys/resource.h>
#include <emmintrin.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace phongrt::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct SceneSpec {
  std::string spec;   // KIND:COUNT or file:PATH, as make_bench_scene takes it
  std::string label;  // what the table shows: the spec, or a file's name
};

SceneSpec scene_spec(const std::string& item) {
  const size_t colon = item.find(':');
  if (colon == std::string::npos) throw Error("", "--scenes", "expected KIND:COUNT or file:PATH, got '" + item + "'");
  if (item.compare(0, colon, "file") == 0) {
    return {item, std::filesystem::path(item.substr(colon + 1)).filename().string()};
  }
  parse_triangle_count(item.substr(colon + 1), "--scenes");  // a bad count fails before anything is measured
  return {item, item};
}

std::vector<SceneSpec> parse_specs(const std::string& list) {
  std::vector<SceneSpec> specs;
  size_t start = 0;
  while (start < list.size()) {
    const size_t end = std::min(list.find(',', start), list.size());
    specs.push_back(scene_spec(list.substr(start, end - start)));
    start = end + 1;
  }
  return specs;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

// User + system CPU seconds of the whole process (all threads): unlike the wall clock, it does not count
// the time other programs on a shared machine hold the cores.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

struct Row {
  std::string label;
  size_t triangles = 0;
  double build_s = 0, ceiling_build_s = 0;
  double render_ms = 0, render_mrays = 0, primary_mrays = 0, shadow_mrays = 0;
  double ceiling_ms = 0, ceiling_mrays = 0, ratio = 0;
  double ceiling_primary_ms = 0, primary_ms = 0;  // the camera rays alone: the ceiling's, and the render's (no shadows)
  double primary_ratio = 0;  // camera rays only (no shadows): render / ceiling
  double aov_ms = 0, aov_ratio = 0;
  // The all-AOV render against its own ceiling: the same rays with the shadow queries it makes (closest-hit, to
  // name each shadow's occluder), where aov_ratio holds it against the any-hit queries of the render without AOVs.
  double aov_ceiling_ms = 0, aov_ceiling_ratio = 0, aov_ceiling_embree_share = 0, aov_ceiling_embree_ratio = 0;
  uint64_t blocked_any_hit = 0, blocked_closest_hit = 0;  // shadow rays found blocked by either kind of query
  // The all-AOV film's bytes written once as one plain stream (FilmWrite), and the all-AOV render against the AOV
  // ceiling plus that: against a ceiling that also stores what the render has to.
  double film_write_ms = 0, aov_film_ceiling_ratio = 0;
  // The share of the ceiling's time inside Embree's calls (the rest sets its rays up, lane by lane), and the two
  // ratios against that part alone: render / Embree's time for the same rays, with AOVs off and with all AOVs.
  double ceiling_embree_share = 0, embree_ratio = 0, aov_embree_ratio = 0;
  double one_thread_ms = 0, speedup = 0;
  double bvh_mib = 0;
  double peak_mib = 0, bytes_per_triangle = 0;
  double baseline_mib = 0, scene_mib = 0, bvh_peak_mib = 0;  // peak RSS before the scene, after it, after the BVH
  uint64_t primary_rays = 0, shadow_rays = 0;
};

struct Settings {
  int width = 1920, height = 1080, frames = 5;
  int threads = 0;        // 0 = all
  int spp = 1;            // the renders' samples per pixel; the ceiling casts the same camera rays
  bool cpu_time = false;  // time by the process's CPU seconds instead of the wall clock
  bool memory = true;
  std::string self;
};

// Child mode: build the scene, its BVH and one frame, then report the peak resident set.
int run_child(const SceneSpec& spec, const Settings& settings) {
  const long baseline = peak_rss_kib();  // the program and its libraries, before any scene data
  const Scene scene = make_bench_scene(spec.spec, "--scenes");
  const long with_scene = peak_rss_kib();
  const Accel accel(scene);
  const long with_bvh = peak_rss_kib();
  RenderOptions options;
  options.width = settings.width;
  options.height = settings.height;
  render(scene, accel, scene.cameras[0], options);
  fmt::print("{} {} {} {} {}\n", triangle_count(scene), peak_rss_kib(), baseline, with_scene, with_bvh);
  return 0;
}

void measure_memory(const SceneSpec& spec, const Settings& settings, Row& row) {
  const std::string command = fmt::format("'{}' --child '{}' --width {} --height {}", settings.self, spec.spec,
                                          settings.width, settings.height);
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  size_t triangles = 0;
  long kib = 0, baseline = 0, with_scene = 0, with_bvh = 0;
  if (!pipe || std::fscanf(pipe.get(), "%zu %ld %ld %ld %ld", &triangles, &kib, &baseline, &with_scene, &with_bvh) != 5) {
    throw Error("", "bench", "memory child failed for " + spec.label);
  }
  row.peak_mib = kib / 1024.0;
  row.baseline_mib = baseline / 1024.0;
  row.scene_mib = with_scene / 1024.0;
  row.bvh_peak_mib = with_bvh / 1024.0;
  // Per triangle: what the scene, its BVH and a frame add to the program's own resident set.
  row.bytes_per_triangle = triangles ? (kib - baseline) * 1024.0 / static_cast<double>(triangles) : 0.0;
}

// The bytes a render of `film` has to store, written once as the plainest stream: each layer's storage in 1 MiB
// pieces shared out over the threads, whole cache lines by 16-byte non-temporal stores (not read first; a layer
// starts on a line). The values are the render's own: each layer's first 64 KiB, as the film holds them when this
// is made, over and over, because this host's memory takes lines at a speed that depends on what they hold (the
// all-AOV film of 1920×1080 in 1.9 ms as zeros, 3.1 ms as one float, 3.6-4.0 as varied floats: docs/performance.md,
// thirty-sixth session). write() is the least time the memory takes for the film's traffic. It writes into the
// film, which must keep its buffers while this lives (render() reuses a film's buffers that fit).
class FilmWrite {
 public:
  explicit FilmWrite(Film& film) {
    constexpr size_t kPiece = size_t{1} << 20, kSource = size_t{64} << 10;
    for_each_layer(film, [&](auto layer, size_t) {
      auto& values = film.*layer;
      char* start = reinterpret_cast<char*>(values.data());
      const size_t bytes = values.size() * sizeof(values[0]);
      if (bytes == 0) return;
      sources_.emplace_back(start, start + std::min(bytes, kSource));
      for (size_t at = 0; at < bytes; at += kPiece) {
        pieces_.push_back({start + at, std::min(kPiece, bytes - at), at, sources_.size() - 1});
      }
    });
  }

  void write(tbb::task_arena& arena) {
    arena.execute([&] {
      tbb::parallel_for(size_t{0}, pieces_.size(), [&](size_t i) {
        const Piece& piece = pieces_[i];
        const std::vector<char>& source = sources_[piece.source];
        // Where in the source the piece's next line comes from: wraps at the source's end (a source shorter than
        // 64 KiB is its whole layer, and never wraps). Not a division a line: that cost the write time.
        size_t from = piece.offset % source.size(), done = 0;
        for (; done + 64 <= piece.bytes; done += 64) {
          const float* in = reinterpret_cast<const float*>(source.data() + from);
          float* to = reinterpret_cast<float*>(piece.to + done);
          for (int k = 0; k < 4; ++k) _mm_stream_ps(to + 4 * k, _mm_loadu_ps(in + 4 * k));
          from += 64;
          if (from == source.size()) from = 0;
        }
        std::memcpy(piece.to + done, source.data() + from, piece.bytes - done);
        _mm_sfence();
      });
    });
  }

 private:
  struct Piece {
    char* to;
    size_t bytes;
    size_t offset;  // from the layer's start
    size_t source;  // index into sources_
  };
  std::vector<std::vector<char>> sources_;
  std::vector<Piece> pieces_;
};

Row measure(const SceneSpec& spec, const Settings& settings) {
  Row row;
  row.label = spec.label;
  const Scene scene = make_bench_scene(spec.spec, "--scenes");
  row.triangles = triangle_count(scene);
  const Camera& camera = scene.cameras[0];
  const Accel accel(scene);
  row.build_s = accel.build_seconds();
  row.bvh_mib = accel.memory_bytes() / 1048576.0;
  CeilingOptions ceiling_options;
  ceiling_options.width = settings.width;
  ceiling_options.height = settings.height;
  ceiling_options.packet_width = Accel::native_packet_width();
  ceiling_options.threads = settings.threads;
  ceiling_options.tile = RenderOptions{}.tile_size;  // the render's tiles: the same rays in the same order
  // Above one sample the renderer's pixel sample positions, computed here so that the ceiling times Embree only.
  const std::vector<Vec2> offsets = settings.spp > 1 ? sample_offsets(settings.width, settings.height, settings.spp)
                                                     : std::vector<Vec2>{};
  ceiling_options.spp = settings.spp;
  ceiling_options.offsets = settings.spp > 1 ? &offsets : nullptr;
  const CeilingScene ceiling(scene, ceiling_options);
  CeilingOptions ceiling_primary_options = ceiling_options;
  ceiling_primary_options.shadows = false;
  CeilingOptions ceiling_aov_options = ceiling_options;
  ceiling_aov_options.closest_hit_shadows = true;
  row.ceiling_build_s = ceiling.build_seconds();

  RenderOptions options;
  options.width = settings.width;
  options.height = settings.height;
  options.threads = settings.threads;
  options.spp = settings.spp;
  RenderOptions primary_only = options;
  primary_only.shading.shadows = false;
  RenderOptions with_aovs = options;
  with_aovs.aovs = AovSet::all();
  RenderOptions one_thread = options;
  one_thread.threads = 1;

  std::vector<double> render_t, primary_t, aov_t, one_t, ceiling_t, ceiling_primary_t, ceiling_aov_t;
  RenderStats stats, primary_stats, aov_stats;
  Film film, primary_film, aov_film, one_film;  // reused frame to frame, as an animation would
  CeilingResult ceiling_result, ceiling_primary_result, ceiling_aov_result;
  // Each timed frame follows an untimed frame of the same work, as in an animation: its BVH, mesh data and film are
  // as warm as that work leaves them, whatever ran before. (Until the thirty-first session each ran once per round,
  // so the ceiling followed the all-AOV render, whose film stores, 64 MiB at 960×540, evicted its BVH, and the
  // render's own data had gone cold by its turn too: docs/performance.md, thirty-first session.)
  for (int f = 0; f < settings.frames + 1; ++f) {  // frame 0 warms caches and thread pools: dropped
    const auto timed = [&](auto&& work, std::vector<double>& out) {
      if (f > 0) work();  // (frame 0 is a warm-up of its own)
      const auto start = Clock::now();
      const double cpu_start = process_cpu_seconds();
      work();
      const double seconds = settings.cpu_time ? process_cpu_seconds() - cpu_start
                                               : std::chrono::duration<double>(Clock::now() - start).count();
      if (f > 0) out.push_back(seconds);
    };
    timed([&] { ceiling_result = ceiling.trace(scene, camera, ceiling_options); }, ceiling_t);
    timed([&] { render(scene, accel, camera, options, film, &stats); }, render_t);
    timed([&] { render(scene, accel, camera, primary_only, primary_film, &primary_stats); }, primary_t);
    timed([&] { ceiling_primary_result = ceiling.trace(scene, camera, ceiling_primary_options); }, ceiling_primary_t);
    timed([&] { render(scene, accel, camera, with_aovs, aov_film, &aov_stats); }, aov_t);
    timed([&] { ceiling_aov_result = ceiling.trace(scene, camera, ceiling_aov_options); }, ceiling_aov_t);
    // CPU seconds do not show a speed-up: the scaling run is skipped then.
    if (!settings.cpu_time && f <= std::max(1, settings.frames / 2)) timed([&] { render(scene, accel, camera, one_thread, one_film); }, one_t);
  }
  // Apart from the timed traces (its counter reads cost time): how much of the ceiling is Embree's own work.
  CeilingOptions split_options = ceiling_options;
  split_options.time_embree = true;
  CeilingOptions split_aov_options = ceiling_aov_options;
  split_aov_options.time_embree = true;
  std::vector<double> shares, aov_shares;
  ceiling.trace(scene, camera, ceiling_options);  // warm, like the timed traces (see above)
  for (int f = 0; f < std::max(1, std::min(settings.frames, 3)); ++f) {
    const CeilingResult any_hit = ceiling.trace(scene, camera, split_options);
    const CeilingResult closest_hit = ceiling.trace(scene, camera, split_aov_options);
    shares.push_back(any_hit.embree_share);
    aov_shares.push_back(closest_hit.embree_share);
    row.blocked_any_hit = any_hit.blocked_shadow_rays;
    row.blocked_closest_hit = closest_hit.blocked_shadow_rays;
  }
  // After the timed frames, not among them (its 257 MB at 1920×1080 are not to be what the next frame's work finds):
  // the all-AOV film's bytes as one plain stream, `frames` writes timed after an untimed one.
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  FilmWrite film_write(aov_film);
  std::vector<double> film_t;
  for (int f = 0; f < settings.frames + 1; ++f) {
    const auto start = Clock::now();
    const double cpu_start = process_cpu_seconds();
    film_write.write(arena);
    const double seconds = settings.cpu_time ? process_cpu_seconds() - cpu_start
                                             : std::chrono::duration<double>(Clock::now() - start).count();
    if (f > 0) film_t.push_back(seconds);
  }
  const double t_render = median(render_t), t_primary = median(primary_t), t_ceiling = median(ceiling_t);
  row.primary_rays = stats.primary_rays;
  row.shadow_rays = stats.shadow_rays;
  row.render_ms = 1e3 * t_render;
  row.render_mrays = (stats.primary_rays + stats.shadow_rays) / t_render / 1e6;
  row.primary_mrays = primary_stats.primary_rays / t_primary / 1e6;
  row.shadow_mrays = t_render > t_primary ? stats.shadow_rays / (t_render - t_primary) / 1e6 : 0.0;
  row.ceiling_ms = 1e3 * t_ceiling;
  row.ceiling_mrays = (ceiling_result.primary_rays + ceiling_result.shadow_rays) / t_ceiling / 1e6;
  row.ratio = row.render_mrays / row.ceiling_mrays;
  row.ceiling_primary_ms = 1e3 * median(ceiling_primary_t);
  row.primary_ms = 1e3 * t_primary;
  row.primary_ratio = median(ceiling_primary_t) / t_primary;  // the same camera rays: a ratio of times
  row.aov_ms = 1e3 * median(aov_t);
  row.aov_ratio = (stats.primary_rays + stats.shadow_rays) / median(aov_t) / 1e6 / row.ceiling_mrays;
  // Embree's part of the ceiling traces the same rays in `share` of its time: its Mrays/s are ceiling / share.
  row.ceiling_embree_share = median(shares);
  row.embree_ratio = row.ratio * row.ceiling_embree_share;
  row.aov_embree_ratio = row.aov_ratio * row.ceiling_embree_share;
  const double t_aov_ceiling = median(ceiling_aov_t);
  row.aov_ceiling_ms = 1e3 * t_aov_ceiling;
  row.aov_ceiling_ratio = static_cast<double>(aov_stats.primary_rays + aov_stats.shadow_rays) / median(aov_t) /
                          (static_cast<double>(ceiling_aov_result.primary_rays + ceiling_aov_result.shadow_rays) /
                           t_aov_ceiling);
  row.film_write_ms = 1e3 * median(film_t);
  row.aov_film_ceiling_ratio = row.aov_ceiling_ratio * (row.aov_ceiling_ms + row.film_write_ms) / row.aov_ceiling_ms;
  row.aov_ceiling_embree_share = median(aov_shares);
  row.aov_ceiling_embree_ratio = row.aov_ceiling_ratio * row.aov_ceiling_embree_share;
  row.one_thread_ms = 1e3 * median(one_t);
  row.speedup = settings.cpu_time ? 0.0 : row.one_thread_ms / row.render_ms;
  if (settings.memory) measure_memory(spec, settings, row);
  return row;
}

std::string si(size_t n) {
  if (n >= 1000000) return fmt::format("{:.2f}M", n / 1e6);
  if (n >= 1000) return fmt::format("{:.0f}k", n / 1e3);
  return std::to_string(n);
}

void print_table(const std::vector<Row>& rows, const Settings& settings) {
  fmt::print("\n{}x{}, {} spp, 1 light, packets of {}, {} threads; medians of {} frames{}\n\n", settings.width,
             settings.height, settings.spp, Accel::native_packet_width(),
             settings.threads > 0 ? settings.threads : tbb::this_task_arena::max_concurrency(), settings.frames,
             settings.cpu_time ? ", timed in process CPU seconds (ms/frame = CPU ms)" : "");
  fmt::print("| scene | triangles | BVH build s | BVH MiB | ms/frame | Mrays/s | primary Mrays/s | shadow Mrays/s | "
             "ceiling Mrays/s | render/ceiling | primary only: render/ceiling | all AOVs: ms | AOVs/ceiling | AOV ceiling: ms | "
             "AOVs/AOV ceiling | film write: ms | AOVs/(AOV ceiling + film write) | ceiling in Embree | render/Embree | "
             "AOVs/Embree | AOVs/AOV-ceiling Embree | "
             "1→2 threads | peak MiB | bytes/tri over baseline |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
             "---:|---:|\n");
  for (const Row& r : rows) {
    fmt::print("| {} | {} | {:.3f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.2f} | {:.2f} | {:.1f} | {:.2f} | "
               "{:.1f} | {:.2f} | {:.2f} | {:.2f} | {:.0f}% | {:.2f} | {:.2f} | {:.2f} | {:.2f}× | {:.0f} | {:.0f} |\n",
               r.label, si(r.triangles), r.build_s, r.bvh_mib, r.render_ms, r.render_mrays, r.primary_mrays,
               r.shadow_mrays, r.ceiling_mrays, r.ratio, r.primary_ratio, r.aov_ms, r.aov_ratio, r.aov_ceiling_ms,
               r.aov_ceiling_ratio, r.film_write_ms, r.aov_film_ceiling_ratio, 100.0 * r.ceiling_embree_share,
               r.embree_ratio, r.aov_embree_ratio, r.aov_ceiling_embree_ratio, r.speedup, r.peak_mib, r.bytes_per_triangle);
  }
}

void write_json(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream out(path);
  out << "[\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    out << fmt::format(
        "  {{\"scene\": \"{}\", \"triangles\": {}, \"build_s\": {:.4f}, \"bvh_mib\": {:.2f}, \"render_ms\": {:.2f}, "
        "\"render_mrays\": {:.2f}, \"primary_mrays\": {:.2f}, \"shadow_mrays\": {:.2f}, \"ceiling_mrays\": {:.2f}, "
        "\"ceiling_ms\": {:.2f}, \"ceiling_primary_ms\": {:.2f}, \"primary_ms\": {:.2f}, "
        "\"ratio\": {:.3f}, \"primary_ratio\": {:.3f}, \"aov_ms\": {:.2f}, \"aov_ratio\": {:.3f}, "
        "\"ceiling_embree_share\": {:.3f}, \"embree_ratio\": {:.3f}, \"aov_embree_ratio\": {:.3f}, \"aov_ceiling_ms\": {:.2f}, \"aov_ceiling_ratio\": {:.3f}, "
        "\"aov_ceiling_embree_share\": {:.3f}, \"aov_ceiling_embree_ratio\": {:.3f}, \"blocked_shadow_rays\": {}, "
        "\"film_write_ms\": {:.2f}, \"aov_film_ceiling_ratio\": {:.3f}, "
        "\"speedup_1_to_2\": {:.3f}, "
        "\"peak_mib\": {:.1f}, "
        "\"bytes_per_triangle\": {:.1f}, \"baseline_mib\": {:.1f}, \"scene_peak_mib\": {:.1f}, \"bvh_peak_mib\": {:.1f}}}{}\n",
        r.label, r.triangles, r.build_s, r.bvh_mib, r.render_ms, r.render_mrays, r.primary_mrays, r.shadow_mrays,
        r.ceiling_mrays, r.ceiling_ms, r.ceiling_primary_ms, r.primary_ms, r.ratio, r.primary_ratio, r.aov_ms, r.aov_ratio, r.ceiling_embree_share, r.embree_ratio, r.aov_embree_ratio,
        r.aov_ceiling_ms, r.aov_ceiling_ratio, r.aov_ceiling_embree_share, r.aov_ceiling_embree_ratio, r.blocked_any_hit,
        r.film_write_ms, r.aov_film_ceiling_ratio, r.speedup, r.peak_mib, r.bytes_per_triangle, r.baseline_mib, r.scene_mib, r.bvh_peak_mib,
        i + 1 < rows.size() ? "," : "");
  }
  out << "]\n";
}

// glTF load throughput of one model: parse + accessor decode (load_gltf), then the BVH build.
struct LoadRow {
  std::string model;
  size_t triangles = 0;
  double load_s = 0, build_s = 0;
};

// The `count` largest .gltf/.glb files under `folder` (none when it is absent).
std::vector<std::filesystem::path> largest_models(const std::string& folder, size_t count) {
  std::vector<std::pair<uintmax_t, std::filesystem::path>> found;
  std::error_code ec;
  if (folder.empty() || !std::filesystem::is_directory(folder, ec)) return {};
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder, ec)) {
    const std::string ext = entry.path().extension().string();
    if (!entry.is_regular_file() || (ext != ".gltf" && ext != ".glb")) continue;
    // A .gltf's size is mostly its buffers: count the folder's .bin files with it.
    uintmax_t bytes = entry.file_size();
    if (ext == ".gltf") {
      for (const auto& sibling : std::filesystem::directory_iterator(entry.path().parent_path(), ec)) {
        if (sibling.path().extension() == ".bin") bytes += sibling.file_size();
      }
    }
    found.emplace_back(bytes, entry.path());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::filesystem::path> paths;
  for (size_t i = 0; i < found.size() && i < count; ++i) paths.push_back(found[i].second);
  return paths;
}

LoadRow measure_load(const std::filesystem::path& path, int repetitions) {
  LoadRow row;
  row.model = path.filename().string();
  std::vector<double> load_t, build_t;
  for (int i = 0; i < repetitions + 1; ++i) {  // the first load warms the page cache: dropped
    const auto start = Clock::now();
    const Scene scene = load_gltf(path.string());
    const double load_s = std::chrono::duration<double>(Clock::now() - start).count();
    const Accel accel(scene);
    row.triangles = triangle_count(scene);
    if (i == 0) continue;
    load_t.push_back(load_s);
    build_t.push_back(accel.build_seconds());
  }
  row.load_s = median(load_t);
  row.build_s = median(build_t);
  return row;
}

void print_load_table(const std::vector<LoadRow>& rows, int repetitions) {
  if (rows.empty()) return;
  fmt::print("\nglTF loading (parse + accessor decode, then BVH build); medians of {} loads\n\n", repetitions);
  fmt::print("| model | triangles | load ms | BVH build ms | load Mtri/s | load + BVH Mtri/s |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|\n");
  for (const LoadRow& r : rows) {
    fmt::print("| {} | {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} |\n", r.model, si(r.triangles), 1e3 * r.load_s,
               1e3 * r.build_s, r.triangles / r.load_s / 1e6, r.triangles / (r.load_s + r.build_s) / 1e6);
  }
}

}  // namespace
}  // namespace phongrt::bench

int main(int argc, char** argv) {
  using namespace phongrt::bench;
  CLI::App app{"phongrt benchmark suite", "phongrt_bench"};
  Settings settings;
  std::string scenes = "terrain:10k,terrain:100k,terrain:1M,terrain:10M,spheres:1M,hall:300k";
  std::string json, child;
#ifdef PHONGRT_SHARED_SCENES
  std::string models = PHONGRT_SHARED_SCENES;
#else
  std::string models;
#endif
  int model_count = 3;
  bool smoke = false;
  app.add_option("--scenes", scenes,
                 "Comma-separated KIND:COUNT (kinds: terrain, spheres, hall) or file:PATH (a scene file: its first "
                 "camera or a framing one, lit by a headlight)")
      ->capture_default_str();
  app.add_option("--width", settings.width)->capture_default_str();
  app.add_option("--height", settings.height)->capture_default_str();
  app.add_option("--frames", settings.frames, "Timed frames per measurement (medians)")->capture_default_str();
  app.add_option("--json", json, "Also write the results as JSON");
  app.add_flag("!--no-memory", settings.memory, "Skip the peak-memory child processes");
  app.add_option("--threads", settings.threads, "Threads for the ceiling and the renders (0 = all)")->capture_default_str();
  app.add_option("--spp", settings.spp, "Samples per pixel of the renders; the ceiling casts the same camera rays")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  app.add_flag("--cpu-time", settings.cpu_time, "Time by process CPU seconds (robust on a shared machine; no scaling run)");
  app.add_option("--models", models,
                 "Folder of real glTF models: the largest are measured like the scenes (as file:PATH) and load-timed "
                 "('' = none)")
      ->capture_default_str();
  app.add_option("--model-count", model_count, "How many of the largest models to measure")->capture_default_str();
  app.add_flag("--smoke", smoke, "Tiny run of every measurement (for the test suite)");
  app.add_option("--child", child)->group("");  // internal: one scene's peak memory
  CLI11_PARSE(app, argc, argv);
  std::error_code ec;
  settings.self = std::filesystem::read_symlink("/proc/self/exe", ec).string();  // popen's shell has its own
  if (settings.self.empty()) settings.self = argv[0];
  try {
    if (!child.empty()) return run_child(parse_specs(child).at(0), settings);
    if (smoke) {
      scenes = "terrain:2k,spheres:6k,hall:3k";
      settings.width = 64;
      settings.height = 36;
      settings.frames = 1;
      model_count = std::min(model_count, 1);
    }
    std::vector<SceneSpec> specs = parse_specs(scenes);
    const std::vector<std::filesystem::path> model_paths =
        largest_models(models, static_cast<size_t>(std::max(0, model_count)));
    for (const auto& path : model_paths) specs.push_back(scene_spec("file:" + path.string()));
    std::vector<Row> rows;
    for (const SceneSpec& spec : specs) {
      rows.push_back(measure(spec, settings));
      fmt::print(stderr, "measured {}\n", spec.label);
    }
    print_table(rows, settings);
    for (const Row& row : rows) {  // the split is a share of time: a bookkeeping slip shows up as 0 or above 1
      for (const double share : {row.ceiling_embree_share, row.aov_ceiling_embree_share}) {
        if (!(share > 0.0 && share <= 1.0)) {
          throw phongrt::Error("", "bench",
                               fmt::format("{}: a ceiling's share of time in Embree came out {:.3f}", row.label, share));
        }
      }
      if (!(row.film_write_ms > 0.0)) {
        throw phongrt::Error("", "bench", fmt::format("{}: writing the film took {} ms", row.label, row.film_write_ms));
      }
      // The same rays: a ray is blocked by any hit exactly when it has a nearest one.
      if (row.blocked_any_hit != row.blocked_closest_hit) {
        throw phongrt::Error("", "bench",
                             fmt::format("{}: {} shadow rays blocked by any-hit queries but {} by closest-hit ones",
                                         row.label, row.blocked_any_hit, row.blocked_closest_hit));
      }
    }
    std::vector<LoadRow> loads;
    for (const auto& path : model_paths) {
      loads.push_back(measure_load(path, settings.frames));
    }
    print_load_table(loads, settings.frames);
    if (!json.empty()) write_json(json, rows);
  } catch (const std::exception& e) {
    fmt::print(stderr, "phongrt_bench: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
