// Interrupted renders: a render stopped part-way, checkpointed, read back and resumed gives the image of
// an uninterrupted render bit for bit; checkpoints of other inputs and damaged files are refused.
#include "phongrt/checkpoint.h"
#include "phongrt/default_scene.h"
#include "phongrt/error.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

namespace phongrt {
namespace {
namespace fs = std::filesystem;

RenderOptions study_options() {
  RenderOptions options;
  options.width = 130;
  options.height = 70;
  options.spp = 3;
  options.aovs = AovSet::all();
  options.tile_size = 16;
  return options;
}

// Without a progress callback the threads count their tiles apart; a render cancelled before its first tile still
// says so, and one left to finish does not.
TEST(Checkpoint, CancellationIsReportedWithoutAProgressCallback) {
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options = study_options();
  options.spp = 1;
  options.threads = 2;
  std::atomic<bool> cancel{true};
  options.cancel = &cancel;
  Film film;
  RenderStats stats;
  render(scene, accel, scene.cameras[0], options, film, &stats);
  EXPECT_TRUE(stats.cancelled);
  EXPECT_EQ(stats.primary_rays, 0u);
  cancel = false;
  render(scene, accel, scene.cameras[0], options, film, &stats);
  EXPECT_FALSE(stats.cancelled);
  EXPECT_EQ(stats.primary_rays, static_cast<uint64_t>(options.width) * options.height);
}

// A tile takes as long as its samples: a cancel raised while one is in flight stops it part-way (at its next group
// of packets), and the tile is not reported done. The one tile here has 16M samples (about a second on one thread of
// the development machine), and the flag is raised 20 ms in; tracing them all in that time would take 800 Msamples/s.
TEST(Checkpoint, CancellingStopsATileInFlight) {
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options;
  options.width = options.height = options.tile_size = 64;
  options.spp = 4096;
  options.threads = 1;
  std::atomic<bool> cancel{false};
  std::vector<uint8_t> state(tile_count(options), 0);
  ASSERT_EQ(state.size(), 1u);
  options.cancel = &cancel;
  options.tile_state = &state;
  std::thread raise([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    cancel = true;
  });
  Film film;
  RenderStats stats;
  render(scene, accel, scene.cameras[0], options, film, &stats);
  raise.join();
  EXPECT_TRUE(stats.cancelled);
  EXPECT_EQ(state[0], 0u);
  EXPECT_LT(stats.primary_rays, 64u * 64u * 4096u);
}

TEST(Checkpoint, ResumedRenderIsBitIdenticalToAnUninterruptedOne) {
  Scene scene = make_default_scene();
  std::get<PointLight>(scene.lights[0].shape).radius = 0.3f;  // an area light: shadow samples too
  scene.lights[0].shadow_samples = 4;
  const Accel accel(scene);
  const Camera& camera = scene.cameras[0];
  RenderOptions options = study_options();
  const Film reference = render(scene, accel, camera, options);

  // Stop after some tiles: the progress callback raises the cancel flag.
  std::atomic<bool> cancel{false};
  std::vector<uint8_t> state(tile_count(options), 0);
  RenderOptions interrupted = options;
  interrupted.threads = 2;
  interrupted.cancel = &cancel;
  interrupted.tile_state = &state;
  interrupted.progress_interval_seconds = 0.0;
  interrupted.progress = [&](const RenderProgress& p) {
    if (p.tiles_done >= p.tiles_total / 3) cancel = true;
  };
  Film partial;
  RenderStats stats;
  render(scene, accel, camera, interrupted, partial, &stats);
  EXPECT_TRUE(stats.cancelled);
  const size_t done = static_cast<size_t>(std::count(state.begin(), state.end(), uint8_t(1)));
  EXPECT_GT(done, 0u);
  EXPECT_LT(done, state.size());

  const uint64_t hash = render_input_hash(scene, camera, options);
  const fs::path path = fs::temp_directory_path() / ("phongrt_ckpt_" + std::to_string(::getpid()) + ".ckpt");
  write_checkpoint(path.string(), snapshot_checkpoint(partial, state, options.tile_size, hash));
  Checkpoint checkpoint = read_checkpoint(path.string());
  EXPECT_EQ(checkpoint.input_hash, hash);
  EXPECT_EQ(checkpoint.tile_state, state);

  RenderOptions resumed = options;
  resumed.threads = 1;  // any thread count
  resumed.tile_state = &checkpoint.tile_state;
  render(scene, accel, camera, resumed, checkpoint.film, &stats);
  EXPECT_FALSE(stats.cancelled);
  const Film& film = checkpoint.film;
  EXPECT_EQ(std::memcmp(film.beauty.data(), reference.beauty.data(), film.beauty.size() * sizeof(Vec4)), 0);
  EXPECT_EQ(film.depth, reference.depth);
  EXPECT_EQ(film.light_visibility, reference.light_visibility);
  EXPECT_EQ(film.light_occluder, reference.light_occluder);
  EXPECT_EQ(film.object_id, reference.object_id);
  // Resuming traced only the tiles left: fewer primary rays than a whole frame.
  EXPECT_LT(stats.primary_rays, static_cast<uint64_t>(options.width) * options.height * options.spp);
  fs::remove(path);
}

TEST(Checkpoint, InputHashSeesEveryPixelChangingInput) {
  Scene scene = make_default_scene();
  const Camera camera = scene.cameras[0];
  RenderOptions options = study_options();
  const uint64_t base = render_input_hash(scene, camera, options);
  RenderOptions threads = options;
  threads.threads = 7;
  threads.packet_width = 8;
  EXPECT_EQ(render_input_hash(scene, camera, threads), base);  // these do not change pixels
  RenderOptions seed = options;
  seed.seed = 1;
  EXPECT_NE(render_input_hash(scene, camera, seed), base);
  RenderOptions shininess = options;
  shininess.shading.shininess = 10.0f;
  EXPECT_NE(render_input_hash(scene, camera, shininess), base);
  Scene moved = scene;
  moved.meshes[1].positions[0].x += 1e-3f;
  EXPECT_NE(render_input_hash(moved, camera, options), base);
  Scene brighter = scene;
  brighter.lights[1].intensity *= 1.01f;
  EXPECT_NE(render_input_hash(brighter, camera, options), base);
  Camera turned = camera;
  turned.yfov_radians += 0.01f;
  EXPECT_NE(render_input_hash(scene, turned, options), base);
}

TEST(Checkpoint, DamagedFilesAreRefused) {
  const fs::path dir = fs::temp_directory_path() / ("phongrt_ckpt_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  RenderOptions options = study_options();
  Film film = make_film(options.width, options.height, options.aovs, 2);
  std::vector<uint8_t> state(tile_count(options), 1);
  const std::string good = (dir / "good.ckpt").string();
  write_checkpoint(good, snapshot_checkpoint(film, state, options.tile_size, 42));
  EXPECT_NO_THROW(read_checkpoint(good));
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir / name, std::ios::binary) << content;
    return (dir / name).string();
  };
  EXPECT_THROW(read_checkpoint(write("truncated.ckpt", bytes.substr(0, bytes.size() / 2))), Error);
  EXPECT_THROW(read_checkpoint(write("short.ckpt", bytes.substr(0, 10))), Error);
  EXPECT_THROW(read_checkpoint(write("trailing.ckpt", bytes + "x")), Error);
  std::string bad_magic = bytes;
  bad_magic[0] = 'X';
  EXPECT_THROW(read_checkpoint(write("magic.ckpt", bad_magic)), Error);
  std::string huge = bytes;
  const int32_t absurd = 1 << 30;
  std::memcpy(&huge[8 + 4 + 8], &absurd, 4);  // width
  EXPECT_THROW(read_checkpoint(write("huge.ckpt", huge)), Error);
  EXPECT_THROW(read_checkpoint((dir / "missing.ckpt").string()), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace phongrt
