// Sun and shadow studies against geometry and the sun's computed angles: a vertical pole's shadow length
// and direction (height / tan(elevation), azimuth + 180°), north rotation, sun hours of open ground against
// the day length, exact sample counts, slices merged bit for bit, the sun table, the schedule and its
// edge cases (DST gaps, polar night, night frames), file names, the plan view, and the map files.
#include "phongrt/study.h"

#include "phongrt/default_scene.h"
#include "phongrt/error.h"
#include "phongrt/shapes.h"
#include "test_util.h"

#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <map>
#include <mutex>
#include <thread>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <cstring>
#include <sstream>

#include <unistd.h>

namespace phongrt {
namespace {

namespace fs = std::filesystem;
using test::first_difference;

// A pole of 5 m, 0.2 m square, on wide flat ground; an orthographic camera looking straight down with north
// (−Z) at the top of a 400×400 image covering 40 m × 40 m: 0.1 m per pixel.
constexpr float kPoleHeight = 5.0f, kPoleWidth = 0.2f, kHalfView = 20.0f;
constexpr int kPixels = 400;
constexpr double kPixelSize = 2.0 * kHalfView / kPixels;

Scene pole_scene() {
  Scene scene;
  scene.ambient = Color(0.0f);
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  add_mesh_object(scene, make_plane(400.0f, 400.0f, 1), Mat4(1.0f), "ground");
  add_mesh_object(scene, make_box(Vec3(kPoleWidth, kPoleHeight, kPoleWidth)),
                  glm::translate(Mat4(1.0f), Vec3(0.0f, 0.5f * kPoleHeight, 0.0f)), "pole");
  bake_single_instances(scene);
  return scene;
}

Camera down_camera() { return test::ortho_camera(Vec3(0, 30, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), kHalfView, kHalfView); }

SiteLocation zurich() { return {47.3769, 8.5417, 408.0}; }

StudyOptions zurich_study(CivilDate date, int from, int to, int step) {
  StudyOptions o;
  o.site = zurich();
  o.zone = load_time_zone("Europe/Zurich");
  o.schedule.first_date = o.schedule.last_date = date;
  o.schedule.window = DayWindow::clock;
  o.schedule.from_minutes = from;
  o.schedule.to_minutes = to;
  o.schedule.step_minutes = step;
  o.render.width = o.render.height = kPixels;
  return o;
}

// One frame's layers as the sink saw them.
struct FrameLayers {
  StudyFrame frame;
  std::vector<float> visibility;  // the sun's
  std::vector<Vec3> position;
};

struct StudyRun {
  std::vector<StudyFrame> frames;
  std::vector<FrameLayers> layers;
  SunHoursCounts counts;
};

StudyRun run(const Scene& base, const Camera& camera, StudyOptions options, bool keep_layers = true) {
  Scene scene = base;
  options.render.aovs.add(Aov::position);
  add_study_sun(scene, options);
  const Accel accel(scene);
  StudyRun r;
  r.frames = study_frames(options);
  const size_t pixels = static_cast<size_t>(options.render.width) * options.render.height;
  r.counts = run_study(scene, accel, camera, r.frames, options, [&](const StudyFrame& f, const Film& film) {
    if (!keep_layers) return;
    EXPECT_EQ(film.light_count, 1u);
    r.layers.push_back({f, std::vector<float>(film.light_visibility.begin(), film.light_visibility.begin() + pixels),
                        std::vector<Vec3>(film.position.begin(), film.position.end())});
  });
  return r;
}

// The pole's shadow on the ground: its pixel farthest from the pole's axis, and the mean of its pixels (x, z).
struct MeasuredShadow {
  Vec2 tip{0.0f}, centroid{0.0f};
  size_t pixels = 0;
};

MeasuredShadow measure_shadow(const FrameLayers& layers) {
  MeasuredShadow m;
  double sx = 0.0, sz = 0.0, best = -1.0;
  for (size_t p = 0; p < layers.visibility.size(); ++p) {
    const Vec3 P = layers.position[p];
    if (layers.visibility[p] > 0.5f || std::abs(P.y) > 0.01f) continue;  // lit, or the pole's top
    const Vec2 q(P.x, P.z);
    sx += q.x;
    sz += q.y;
    ++m.pixels;
    if (glm::length(q) > best) {
      best = glm::length(q);
      m.tip = q;
    }
  }
  if (m.pixels) m.centroid = Vec2(static_cast<float>(sx / m.pixels), static_cast<float>(sz / m.pixels));
  return m;
}

// Where the shadow of the pole's top ends, by trigonometry: the top's corners moved H / tan(e) along the
// ground direction away from the sun (compass bearing azimuth + 180°, north −Z, east +X, turned by
// north_deg), the farthest of them from the axis.
Vec2 expected_tip(double azimuth_deg, double elevation_deg, double north_deg = 0.0) {
  const double bearing = glm::radians(azimuth_deg + 180.0 + north_deg);
  const double length = kPoleHeight / std::tan(glm::radians(elevation_deg));
  const Vec2 away(static_cast<float>(std::sin(bearing)), static_cast<float>(-std::cos(bearing)));
  Vec2 best(0.0f);
  for (float cx : {-0.5f * kPoleWidth, 0.5f * kPoleWidth}) {
    for (float cz : {-0.5f * kPoleWidth, 0.5f * kPoleWidth}) {
      const Vec2 corner = Vec2(cx, cz) + static_cast<float>(length) * away;
      if (glm::length(corner) > glm::length(best)) best = corner;
    }
  }
  return best;
}

// Angle between two ground directions, in degrees.
double angle_between_deg(Vec2 a, Vec2 b) {
  return glm::degrees(std::acos(std::clamp(static_cast<double>(glm::dot(glm::normalize(a), glm::normalize(b))), -1.0, 1.0)));
}

TEST(Study, PoleShadowLengthAndDirectionFollowTheSun) {
  // Zurich, midsummer, every two hours from 08:00 to 18:00 CEST: elevations 30°-66°, azimuths 95°-275°.
  const StudyRun r = run(pole_scene(), down_camera(), zurich_study({2024, 6, 21}, 8 * 60, 18 * 60, 120));
  ASSERT_EQ(r.layers.size(), 6u);
  for (const FrameLayers& f : r.layers) {
    const SolarPosition& sun = f.frame.sun;
    ASSERT_TRUE(f.frame.sun_up);
    ASSERT_GT(sun.elevation_deg, 20.0);  // the shadow (≤ 14 m) stays inside the 20 m half-view
    const MeasuredShadow m = measure_shadow(f);
    const Vec2 want = expected_tip(sun.azimuth_deg, sun.elevation_deg);
    const double length = kPoleHeight / std::tan(glm::radians(sun.elevation_deg));
    // The shadow is the pole's square swept H/tan(e) away from the sun (less the square under the pole's
    // top): its area is the length times the square's width across the sweep, w·(|sin b| + |cos b|).
    const double across = kPoleWidth * (std::abs(std::sin(glm::radians(sun.azimuth_deg))) +
                                        std::abs(std::cos(glm::radians(sun.azimuth_deg))));
    EXPECT_NEAR(static_cast<double>(m.pixels) * kPixelSize * kPixelSize, length * across, 0.1 * length * across)
        << study_frame_time(f.frame);
    // Its far end: within two pixels of the trigonometric tip (pixel centres sample the tip's corner).
    EXPECT_LT(glm::length(m.tip - want), 2.0 * kPixelSize) << study_frame_time(f.frame) << " tip " << m.tip.x << ","
                                                          << m.tip.y << " want " << want.x << "," << want.y;
    EXPECT_NEAR(glm::length(m.tip), glm::length(want), 2.0 * kPixelSize) << study_frame_time(f.frame);
    // Its direction: the strip's centroid lies along azimuth + 180°, to two pixels over half its length.
    const double bearing = glm::radians(sun.azimuth_deg + 180.0);
    const Vec2 away(static_cast<float>(std::sin(bearing)), static_cast<float>(-std::cos(bearing)));
    EXPECT_LT(angle_between_deg(m.centroid, away), glm::degrees(std::atan(2.0 * kPixelSize / (0.5 * length))))
        << study_frame_time(f.frame);
  }
  // Noon-ish (14:00 CEST is 13:34 solar time here): the shortest shadow of the day points north-north-east.
  const MeasuredShadow at_14 = measure_shadow(r.layers[3]);
  EXPECT_GT(at_14.tip.x, 0.0f);
  EXPECT_LT(at_14.tip.y, 0.0f);
}

TEST(Study, NorthNinetyDegreesTurnsTheShadowClockwise) {
  StudyOptions options = zurich_study({2024, 6, 21}, 10 * 60, 10 * 60, 60);
  const StudyRun north_up = run(pole_scene(), down_camera(), options);
  options.north.north_deg = 90.0;
  const StudyRun turned = run(pole_scene(), down_camera(), options);
  ASSERT_EQ(north_up.layers.size(), 1u);
  ASSERT_EQ(turned.layers.size(), 1u);
  const Vec2 a = measure_shadow(north_up.layers[0]).tip, b = measure_shadow(turned.layers[0]).tip;
  // North on +X turns everything 90° clockwise seen from above: (x, z) → (−z, x) (north −Z → east +X).
  EXPECT_LT(glm::length(b - Vec2(-a.y, a.x)), 2.0 * kPixelSize);
  const SolarPosition& sun = turned.layers[0].frame.sun;
  EXPECT_LT(glm::length(b - expected_tip(sun.azimuth_deg, sun.elevation_deg, 90.0)), 2.0 * kPixelSize);
}


// Open ground only: no shadow anywhere.
Scene open_ground() {
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  add_mesh_object(scene, make_plane(1000.0f, 1000.0f, 1), Mat4(1.0f), "ground");
  bake_single_instances(scene);
  return scene;
}

TEST(Study, OpenGroundGetsTheDayLengthInSun) {
  struct Case {
    SiteLocation site;
    const char* zone;
    CivilDate date;
  };
  const Case cases[] = {{zurich(), "Europe/Zurich", {2024, 12, 21}},
                        {zurich(), "Europe/Zurich", {2024, 6, 21}},
                        {{-33.8688, 151.2093, 0.0}, "Australia/Sydney", {2024, 12, 21}}};
  for (const Case& c : cases) {
    StudyOptions o;
    o.site = c.site;
    o.zone = load_time_zone(c.zone);
    o.schedule.first_date = o.schedule.last_date = c.date;
    o.schedule.window = DayWindow::sunrise_to_sunset;
    o.schedule.step_minutes = 10;
    o.render.width = o.render.height = 8;
    const StudyRun r = run(open_ground(), down_camera(), o, false);
    const SunTimes day = sun_times(c.date, o.zone, o.site, o.solar);
    ASSERT_TRUE(day.sunrise && day.sunset);
    const double day_hours = (day.sunset->unix_seconds - day.sunrise->unix_seconds) / 3600.0;
    // Each frame stands for the 10 minutes centred on it: the sun-up frames cover the day to one step.
    EXPECT_NEAR(daylight_hours(r.counts), day_hours, 10.0 / 60.0) << c.zone;
    // The ground faces the sun exactly when its elevation is above 0 (the sun counts as up from its upper
    // limb, 0.27° lower): every pixel is in sun for the sun-up frames but those with the sun's centre down.
    int centre_down = 0;
    for (const StudyFrame& f : r.frames) centre_down += f.sun_up && f.sun.elevation_deg <= 0.0;
    for (size_t p = 0; p < r.counts.pixel_count(); ++p) {
      EXPECT_DOUBLE_EQ(sun_hours(r.counts, p), daylight_hours(r.counts) - centre_down * 10.0 / 60.0) << c.zone;
      EXPECT_DOUBLE_EQ(sun_hours(r.counts, p) + shadow_hours(r.counts, p), daylight_hours(r.counts));
    }
    EXPECT_NEAR(sun_hours(r.counts, 0), day_hours, 10.0 / 60.0) << c.zone;
    EXPECT_EQ(r.counts.frames, r.frames.size());
  }
}

TEST(Study, SunBelowTheHorizonGivesNoSunAndNoHours) {
  // Zurich, 21 December, 00:00-05:00: night.
  const StudyRun r = run(pole_scene(), down_camera(), zurich_study({2024, 12, 21}, 0, 5 * 60, 60));
  ASSERT_EQ(r.frames.size(), 6u);
  EXPECT_EQ(r.counts.sun_up_frames, 0u);
  EXPECT_EQ(r.counts.frames, 6u);
  for (const StudyFrame& f : r.frames) {
    EXPECT_FALSE(f.sun_up);
    EXPECT_LT(f.sun.elevation_deg, -20.0);
  }
  for (const FrameLayers& f : r.layers) {
    for (float v : f.visibility) ASSERT_EQ(v, 0.0f);
  }
  for (size_t p = 0; p < r.counts.pixel_count(); ++p) {
    ASSERT_EQ(r.counts.sunlit[p], 0u);
    ASSERT_EQ(sun_hours(r.counts, p), 0.0);
    ASSERT_EQ(shadow_hours(r.counts, p), 0.0);
  }
  EXPECT_EQ(daylight_hours(r.counts), 0.0);
  // The frames are still in the sun table, below the horizon.
  std::istringstream csv(sun_csv(r.frames));
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 6);
}

// The film's arithmetic for visibility: per pixel sample, k visible shadow rays of `ss` become k·fl(1/ss)
// (shading), the samples' values are summed and scaled by fl(1/spp) (the render loop), in float.
float film_visibility(const std::vector<int>& visible_per_sample, int ss) {
  float sum = 0.0f;
  for (int k : visible_per_sample) sum += static_cast<float>(k) * (1.0f / static_cast<float>(ss));
  return sum * (1.0f / static_cast<float>(visible_per_sample.size()));
}

TEST(Study, VisibilityGivesBackTheExactSampleCount) {
  std::mt19937 rng(7);
  for (int spp : {1, 2, 3, 4, 7, 16, 64, 256, 4096}) {
    for (int ss : {1, 3, 10, 16, 64}) {
      if (spp * ss > kMaxStudySamplesPerPixel) continue;
      std::uniform_int_distribution<int> per_sample(0, ss);
      for (int trial = 0; trial < 300; ++trial) {
        std::vector<int> k(static_cast<size_t>(spp));
        int total = 0;
        for (int& v : k) total += (v = trial == 0 ? ss : trial == 1 ? 0 : per_sample(rng));
        ASSERT_EQ(visible_sample_count(film_visibility(k, ss), static_cast<uint32_t>(spp * ss)), static_cast<uint32_t>(total))
            << "spp " << spp << " ss " << ss;
      }
    }
  }
  // Half a sample off is not a count: the study refuses it rather than rounding.
  EXPECT_THROW(visible_sample_count(0.5f / 16.0f, 16), Error);
  EXPECT_THROW(visible_sample_count(1.5f, 16), Error);
  EXPECT_THROW(visible_sample_count(NAN, 16), Error);
}

TEST(Study, SoftSunCountsMatchTheVisibilityLayer) {
  // 0.53° sun, 8 rays per sample, 3 samples per pixel: the tallies are the films' visibility × 24, exactly.
  StudyOptions o = zurich_study({2024, 6, 21}, 9 * 60, 12 * 60, 90);
  o.render.width = o.render.height = 48;
  o.render.spp = 3;
  o.sun_angular_diameter_deg = 0.53;
  o.sun_shadow_samples = 8;
  const StudyRun r = run(pole_scene(), test::ortho_camera(Vec3(0, 30, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 2.0f, 2.0f), o);
  ASSERT_EQ(r.counts.samples_per_pixel(), 24u);
  size_t partial = 0;
  for (size_t p = 0; p < r.counts.pixel_count(); ++p) {
    double sum = 0.0;
    for (const FrameLayers& f : r.layers) sum += f.visibility[p];
    EXPECT_NEAR(static_cast<double>(r.counts.sunlit[p]), sum * 24.0, 1e-3);
    for (const FrameLayers& f : r.layers) partial += f.visibility[p] > 0.0f && f.visibility[p] < 1.0f;
  }
  EXPECT_GT(partial, 0u);  // the penumbra is there: the test sees fractional visibilities
}

TEST(Study, ShadowRaysAloneCountWhatTheShadedFramesCount) {
  // Without a sink the study traces only the sun's shadow rays; its tallies must be the shaded frames'
  // visibility layers' to the sample, in every shading mode (flat tests the face normal), hard or soft sun.
  // 21 frames from before sunrise to after sunset: the shadow rays alone trace frames in groups (16), so
  // this spans two groups, each with frames of night.
  for (ShadingMode mode : {ShadingMode::phong, ShadingMode::gouraud, ShadingMode::flat}) {
    for (double diameter : {0.0, 0.53}) {
      StudyOptions o = zurich_study({2024, 12, 21}, 7 * 60, 17 * 60, 30);
      o.render.width = 40;
      o.render.height = 30;
      o.render.spp = 3;
      o.render.shading.mode = mode;
      o.sun_angular_diameter_deg = diameter;
      o.sun_shadow_samples = 6;
      Scene scene = make_default_scene();
      add_study_sun(scene, o);
      const Accel accel(scene);
      const std::vector<StudyFrame> frames = study_frames(o);
      StudyStats shaded_stats, traced_stats;
      const SunHoursCounts shaded = run_study(scene, accel, scene.cameras[0], frames, o, [](const StudyFrame&, const Film&) {},
                                              &shaded_stats);
      const SunHoursCounts traced = run_study(scene, accel, scene.cameras[0], frames, o, {}, &traced_stats);
      EXPECT_TRUE(shaded_stats.shaded_frames);
      EXPECT_FALSE(traced_stats.shaded_frames);
      EXPECT_EQ(shaded.sunlit, traced.sunlit) << static_cast<int>(mode) << " " << diameter;
      EXPECT_EQ(shaded.covered, traced.covered);
      EXPECT_EQ(shaded.sun_up_frames, traced.sun_up_frames);
      ASSERT_EQ(frames.size(), 21u);  // more than one group
      EXPECT_FALSE(frames[0].sun_up);
      EXPECT_FALSE(frames.back().sun_up);
      EXPECT_EQ(traced.frames, frames.size());
      EXPECT_GT(traced.sun_up_frames, 0u);
      EXPECT_LT(traced.sun_up_frames, traced.frames);
      uint64_t lit = 0, possible = 0;
      for (size_t p = 0; p < traced.pixel_count(); ++p) {
        lit += traced.sunlit[p];
        possible += uint64_t(traced.covered[p]) * traced.shadow_samples * traced.sun_up_frames;
      }
      EXPECT_GT(lit, 0u);
      EXPECT_LT(lit, possible);  // some shadow, some sun
    }
  }
}

TEST(Study, ACancelledStudyCountsWholeFramesOnly) {
  // Cancelled at any moment, a study's counts hold whole frames: its tallies are those of a full run of the
  // frames it counted (a map-only study traces 16 frames together and adds their tallies once all are done).
  // The moment differs from run to run; the property holds at every one.
  StudyOptions o = zurich_study({2024, 6, 21}, 5 * 60, 21 * 60, 5);
  o.render.width = 200;
  o.render.height = 150;
  Scene scene = make_default_scene();
  add_study_sun(scene, o);
  const Accel accel(scene);
  const std::vector<StudyFrame> frames = study_frames(o);
  ASSERT_EQ(frames.size(), 193u);
  // Cancelled at shares of an uncancelled run's time (so also on slow, instrumented builds).
  const auto start = std::chrono::steady_clock::now();
  run_study(scene, accel, scene.cameras[0], frames, o, {});
  const auto full = std::chrono::steady_clock::now() - start;
  bool cut_short = false;
  for (double share : {0.2, 0.4, 0.6, 0.8}) {
    const auto delay = std::chrono::duration_cast<std::chrono::microseconds>(full * share);
    std::atomic<bool> stop{false};
    o.cancel = &stop;
    StudyStats stats;
    std::thread canceller([&] {
      std::this_thread::sleep_for(delay);
      stop = true;
    });
    const SunHoursCounts cut = run_study(scene, accel, scene.cameras[0], frames, o, {}, &stats);
    canceller.join();
    o.cancel = nullptr;
    if (!stats.cancelled) {
      EXPECT_EQ(cut.frames, frames.size());
      continue;
    }
    cut_short = cut_short || (cut.frames > 0 && cut.frames < frames.size());
    ASSERT_LE(cut.frames, frames.size());
    if (cut.frames == 0) {
      EXPECT_EQ(cut.sun_up_frames, 0u);
      EXPECT_EQ(std::count(cut.sunlit.begin(), cut.sunlit.end(), 0u), static_cast<long>(cut.sunlit.size()));
      continue;
    }
    const std::vector<StudyFrame> counted(frames.begin(), frames.begin() + cut.frames);
    const SunHoursCounts whole = run_study(scene, accel, scene.cameras[0], counted, o, {});
    EXPECT_EQ(cut.sun_up_frames, whole.sun_up_frames) << share;
    EXPECT_EQ(cut.sunlit, whole.sunlit) << share << " of the run, " << cut.frames << " frames";
  }
  if (!cut_short) GTEST_SKIP() << "no run was cancelled part-way (the machine's timing was too uneven)";
}

TEST(Study, ProgressRisesToTheWholeStudyOnce) {
  // Over a map-only study (frames traced in groups) and one with frames: the phases in order, the share of
  // the run and the frames done never falling, an ETA never negative, and one last report: done, all frames.
  StudyOptions o = zurich_study({2024, 12, 21}, 7 * 60, 17 * 60, 30);
  o.render.width = 40;
  o.render.height = 30;
  for (bool with_frames : {false, true}) {
    std::vector<StudyProgress> seen;
    o.progress = [&](const StudyProgress& p) { seen.push_back(p); };
    Scene scene = make_default_scene();
    add_study_sun(scene, o);
    const Accel accel(scene);
    const std::vector<StudyFrame> frames = study_frames(o);
    StudyFrameSink sink;
    if (with_frames) sink = [](const StudyFrame&, const Film&) {};
    const SunHoursCounts counts = run_study(scene, accel, scene.cameras[0], frames, o, sink);
    ASSERT_EQ(counts.frames, frames.size());
    ASSERT_GE(seen.size(), 2u);
    EXPECT_EQ(seen.front().phase, StudyProgress::Phase::tracing_primary_hits);
    EXPECT_EQ(seen.back().phase, StudyProgress::Phase::done);
    EXPECT_EQ(seen.back().fraction, 1.0);
    EXPECT_EQ(seen.back().frames_done, static_cast<int>(frames.size()));
    for (size_t i = 0; i < seen.size(); ++i) {
      const StudyProgress& p = seen[i];
      EXPECT_EQ(p.frames_total, static_cast<int>(frames.size()));
      EXPECT_GE(p.fraction, 0.0);
      EXPECT_LE(p.fraction, 1.0);
      EXPECT_GE(p.eta_seconds, 0.0);
      if (i == 0) continue;
      const StudyProgress& q = seen[i - 1];
      EXPECT_GE(static_cast<int>(p.phase), static_cast<int>(q.phase)) << i;
      EXPECT_GE(p.fraction, q.fraction) << i << (with_frames ? " frames" : " map only");
      EXPECT_GE(p.frames_done, q.frames_done) << i;
      EXPECT_GE(p.elapsed_seconds, q.elapsed_seconds) << i;
    }
    for (size_t i = 0; i + 1 < seen.size(); ++i) EXPECT_NE(seen[i].phase, StudyProgress::Phase::done) << i;
  }
}

// A scene with every input of shading: a textured, double-sided ground (a checker of four colours: the
// material differs from sample to sample), a smooth sphere (shading normals apart from the face normals, so the
// shadow origin's terminator lift is at work), a shiny emissive box, a point light of the scene's own and a
// switched-off spot; a perspective camera above it all.
Scene shading_scene() {
  Scene scene;
  scene.ambient = Color(0.05f, 0.04f, 0.03f);
  scene.background = Color(0.2f, 0.3f, 0.4f);
  Texture checker;
  checker.width = checker.height = 4;
  for (int i = 0; i < 16; ++i) {
    const bool dark = (i % 4 + i / 4) % 2 == 1;
    checker.texels.push_back(dark ? Vec4(0.1f, 0.2f, 0.1f, 1.0f) : Vec4(0.9f, 0.8f, 0.6f, 1.0f));
  }
  scene.textures.push_back(checker);
  Material ground = test::plain_material(Color(0.7f), Color(0.1f), 16.0f, true);
  ground.base_color_texture.texture = 0;
  Material ball = test::plain_material(Color(0.3f, 0.5f, 0.8f), Color(1.0f), 64.0f);
  Material box = test::plain_material(Color(0.8f, 0.4f, 0.2f), Color(0.5f), 8.0f);
  box.emission = Color(0.05f, 0.0f, 0.0f);
  scene.materials = {ground, ball, box};
  Mesh plane = make_plane(30.0f, 30.0f, 6);
  plane.material = 0;
  Mesh sphere = make_uv_sphere(24, 12, 2.0f);
  sphere.material = 1;
  Mesh cube = make_box(Vec3(2.0f, 3.0f, 2.0f));
  cube.material = 2;
  add_mesh_object(scene, plane, Mat4(1.0f), "ground");
  add_mesh_object(scene, sphere, glm::translate(Mat4(1.0f), Vec3(0.0f, 2.0f, 0.0f)), "ball");
  add_mesh_object(scene, cube, glm::translate(Mat4(1.0f), Vec3(4.0f, 1.5f, -3.0f)), "box");
  bake_single_instances(scene);
  Light lamp = test::point_light(Vec3(-4.0f, 6.0f, 4.0f), 30.0f);
  lamp.attenuation = Attenuation::inverse_square;
  Light spot;
  spot.name = "spot";
  spot.shape = SpotLight{Vec3(0.0f, 8.0f, 0.0f), Vec3(0.0f, -1.0f, 0.0f), 0.2f, 0.5f, SpotFalloff::gltf};
  spot.intensity = 50.0f;
  spot.enabled = false;
  scene.lights = {lamp, spot};
  scene.cameras.push_back(look_at(Vec3(10.0f, 8.0f, 14.0f), Vec3(0.0f, 1.0f, 0.0f), Vec3(0.0f, 1.0f, 0.0f), 0.9f));
  return scene;
}

TEST(Study, SunOnlyFramesAreTheFullRendersBitForBit) {
  // After its first frame a study re-shades only the sun over cached materials, surface layers and the scene's
  // own lights. Every frame's film must be the one render_hits makes of that frame, to the bit: every shading
  // mode, a hard sun at 2 samples per pixel and at 1 (its own code), a soft one at 3 rays per sample, the sun up
  // and down (06:00 and 18:00 are night in a Zurich December, 09:00-15:00 day). Every 30 minutes: the frames after
  // the first take their sun's visibility from shadow rays traced 16 frames at a time, so this spans two groups.
  // The hard sun at 1 sample also starts by day (10:00 to 22:00): the first frame's shadows are then the film's.
  struct Case {
    double diameter;
    int spp;
    int from_hour;
  };
  for (ShadingMode mode : {ShadingMode::phong, ShadingMode::gouraud, ShadingMode::flat}) {
    for (const Case& c : {Case{0.0, 2, 6}, Case{0.0, 1, 10}, Case{0.53, 1, 6}}) {
      const double diameter = c.diameter;
      StudyOptions o = zurich_study({2024, 12, 21}, c.from_hour * 60, (c.from_hour + 12) * 60, 30);
      o.render.width = 64;
      o.render.height = 48;
      o.render.spp = c.spp;
      o.render.shading.mode = mode;
      o.render.aovs = study_frame_aovs();
      o.sun_angular_diameter_deg = diameter;
      o.sun_shadow_samples = 3;
      o.sun_intensity = 2.0f;
      o.keep_lights = true;
      Scene scene = shading_scene();
      const Camera camera = scene.cameras[0];
      add_study_sun(scene, o);
      ASSERT_EQ(scene.lights.size(), 3u);
      const Accel accel(scene);
      const std::vector<StudyFrame> frames = study_frames(o);
      ASSERT_EQ(frames.size(), 25u);
      std::vector<Film> films;
      StudyStats stats;
      const SunHoursCounts counts =
          run_study(scene, accel, camera, frames, o, [&](const StudyFrame&, const Film& film) { films.push_back(film); },
                    &stats);
      ASSERT_TRUE(stats.sun_only_shading);
      ASSERT_EQ(films.size(), frames.size());

      // The references: one render_hits per frame, with the frame's sun and sky.
      RenderOptions r = o.render;
      r.aovs.add(Aov::light_visibility);
      r.shading.shadows = true;
      const PrimaryHits hits = trace_primary_hits(scene, accel, camera, r);
      std::vector<uint32_t> sunlit(counts.pixel_count(), 0);
      size_t lit_pixels = 0, shadowed_pixels = 0;
      for (size_t k = 0; k < frames.size(); ++k) {
        scene.lights[0] = study_sun_light(frames[k], o);
        r.shading.ambient_light = scene.ambient + (frames[k].sun_up ? o.sky_ambient : Color(0.0f));
        Film reference;
        render_hits(scene, &accel, camera, r, hits, reference);
        EXPECT_EQ(first_difference(films[k], reference), "")
            << "mode " << static_cast<int>(mode) << ", sun " << diameter << "°, spp " << c.spp << ", frame " << k;
        for (size_t p = 0; p < counts.pixel_count(); ++p) {
          const float v = reference.light_visibility[p];
          sunlit[p] += frames[k].sun_up ? visible_sample_count(v, counts.samples_per_pixel()) : 0u;
          lit_pixels += v > 0.0f;
          shadowed_pixels += frames[k].sun_up && counts.covered[p] && v < 1.0f;
        }
      }
      EXPECT_EQ(counts.sunlit, sunlit);  // the tallies are the reference films' visibility
      // The test sees what it means to: sun and shadow, night frames, the lamp's light, the checker's colours.
      EXPECT_EQ(frames[0].sun_up, c.from_hour == 10);
      const size_t noon_frame = static_cast<size_t>(12 - c.from_hour) * 2;  // 12:00
      EXPECT_TRUE(frames[noon_frame].sun_up);
      EXPECT_FALSE(frames[24].sun_up);
      EXPECT_GT(lit_pixels, 0u);
      EXPECT_GT(shadowed_pixels, 0u);
      const Film& noon = films[noon_frame];
      const size_t pixels = noon.pixel_count();
      float lamp = 0.0f;
      std::set<float> albedo_reds;
      for (size_t p = 0; p < pixels; ++p) {
        lamp = std::max(lamp, noon.light_diffuse[pixels + p].r);
        albedo_reds.insert(noon.albedo[p].r);
      }
      EXPECT_GT(lamp, 0.0f);
      EXPECT_GT(albedo_reds.size(), 4u);
    }
  }
}

TEST(Study, TheFirstFramesSunlitPixelsAreReshadedWhenTheSunLeavesThem) {
  // A hard sun's frames leave a pixel as the film holds it when the sun reaches it neither now nor in the film's
  // frame. The first frame is a full render: the pixels its sun reached must be re-shaded when shadow covers
  // them. Noon, then 16:15, when the low sun has left much of what it lit at noon (a step of 255 minutes).
  for (ShadingMode mode : {ShadingMode::phong, ShadingMode::gouraud}) {
    for (int spp : {1, 2}) {
      StudyOptions o = zurich_study({2024, 12, 21}, 12 * 60, 16 * 60 + 15, 255);
      o.render.width = 64;
      o.render.height = 48;
      o.render.spp = spp;
      o.render.shading.mode = mode;
      o.render.aovs = study_frame_aovs();
      o.keep_lights = true;  // the scene's ambient and lamp, as the reference renders them
      Scene scene = shading_scene();
      const Camera camera = scene.cameras[0];
      add_study_sun(scene, o);
      const Accel accel(scene);
      const std::vector<StudyFrame> frames = study_frames(o);
      ASSERT_EQ(frames.size(), 2u);
      ASSERT_TRUE(frames[0].sun_up && frames[1].sun_up);
      std::vector<Film> films;
      StudyStats stats;
      run_study(scene, accel, camera, frames, o, [&](const StudyFrame&, const Film& film) { films.push_back(film); },
                &stats);
      ASSERT_TRUE(stats.sun_only_shading);
      ASSERT_EQ(films.size(), 2u);
      RenderOptions r = o.render;
      r.aovs.add(Aov::light_visibility);
      r.shading.shadows = true;
      r.shading.ambient_light = scene.ambient + o.sky_ambient;
      const PrimaryHits hits = trace_primary_hits(scene, accel, camera, r);
      scene.lights[0] = study_sun_light(frames[1], o);
      Film reference;
      render_hits(scene, &accel, camera, r, hits, reference);
      EXPECT_EQ(first_difference(films[1], reference), "") << "mode " << static_cast<int>(mode) << ", spp " << spp;
      // The test sees what it means to: pixels lit at noon and wholly in shadow at 16:15.
      size_t left = 0;
      for (size_t p = 0; p < reference.pixel_count(); ++p) {
        left += films[0].light_visibility[p] > 0.0f && reference.light_visibility[p] == 0.0f;
      }
      EXPECT_GT(left, reference.pixel_count() / 40) << left;
    }
  }
}

TEST(Study, TightMemoryBudgetsGiveTheSameFramesAndTallies) {
  // What the memory budget lets a study cache changes how frames are made, never what they hold: sun-only
  // re-shading (everything cached), full shading of cached surface records (room for those and the shadow-ray
  // starts only), and full shading that rebuilds the records each frame (room for nothing).
  StudyOptions o = zurich_study({2024, 12, 21}, 6 * 60, 18 * 60, 180);
  o.render.width = 64;
  o.render.height = 48;
  o.render.spp = 2;
  o.render.aovs = study_frame_aovs();
  o.keep_lights = true;
  Scene scene = shading_scene();
  const Camera camera = scene.cameras[0];
  add_study_sun(scene, o);
  const Accel accel(scene);
  const std::vector<StudyFrame> frames = study_frames(o);
  const uint64_t samples = 64u * 48u * 2u;
  // A quarter of the budget may be cached: the records plus 64 bytes a sample hold the shadow-ray starts but
  // not the shading constants and the two own lights' colours as well; 100 bytes a sample hold no records.
  const uint64_t budgets[] = {0, 4 * samples * (sizeof(SurfacePoint) + 64), 4 * samples * 100};
  std::vector<std::vector<Film>> films(3);
  std::vector<SunHoursCounts> counts(3);
  std::vector<SunHoursCounts> maps(3);
  for (int b = 0; b < 3; ++b) {
    o.max_memory_bytes = budgets[b];
    StudyStats stats, map_stats;
    counts[b] = run_study(scene, accel, camera, frames, o,
                          [&](const StudyFrame&, const Film& film) { films[b].push_back(film); }, &stats);
    maps[b] = run_study(scene, accel, camera, frames, o, {}, &map_stats);
    EXPECT_EQ(stats.sun_only_shading, b == 0) << "budget " << b;
    EXPECT_EQ(stats.kept_surfaces, b < 2) << "budget " << b;
    EXPECT_EQ(map_stats.shaded_frames, b == 2) << "budget " << b;  // no records: the map needs shaded frames
  }
  for (int b = 1; b < 3; ++b) {
    ASSERT_EQ(films[b].size(), films[0].size());
    for (size_t k = 0; k < films[0].size(); ++k) EXPECT_EQ(first_difference(films[b][k], films[0][k]), "") << b << " " << k;
    EXPECT_EQ(counts[b].sunlit, counts[0].sunlit);
    EXPECT_EQ(maps[b].sunlit, counts[0].sunlit);
  }
  EXPECT_EQ(maps[0].sunlit, counts[0].sunlit);
}

TEST(Study, SunShadowRaysAreTheShadingsShadowRays) {
  // The study's cached shadow-ray starts give, for any direction of a distant light, the very ray shadow_ray()
  // gives from the full surface record: on the smooth sphere (lifted origins) and the double-sided ground seen
  // from below (flipped normals), towards directions on both sides of each surface.
  const Scene scene = shading_scene();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const auto random_direction = [&] {
    const float z = 2.0f * unit(rng) - 1.0f, phi = 2.0f * kPi * unit(rng);
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
  };
  size_t lifted = 0, below = 0, compared = 0;
  for (uint32_t instance : {0u, 1u}) {
    const Mesh& mesh = scene.meshes[scene.instances[instance].mesh];
    for (int trial = 0; trial < 400; ++trial) {
      const uint32_t primitive = static_cast<uint32_t>(rng() % mesh.triangle_count());
      float u = unit(rng), v = unit(rng);
      if (u + v > 1.0f) u = 1.0f - u, v = 1.0f - v;
      const SurfacePoint sp = make_surface_point(scene, instance, primitive, Vec2(u, v), random_direction());
      for (ShadingMode mode : {ShadingMode::phong, ShadingMode::flat}) {
        const SunShadowStart start = sun_shadow_start(sp, mode);
        lifted += start.lifted != sp.position;
        for (int d = 0; d < 8; ++d) {
          LightSample ls;
          ls.to_light = random_direction();
          ls.distance = kInfinity;
          below += glm::dot(sp.geometric_normal, ls.to_light) < 0.0f;
          const Ray want = shadow_ray(sp, ls), got = sun_shadow_ray(start, ls.to_light);
          ASSERT_EQ(std::memcmp(&want.origin, &got.origin, sizeof(Vec3)), 0) << "instance " << instance << " trial " << trial;
          ASSERT_EQ(std::memcmp(&want.direction, &got.direction, sizeof(Vec3)), 0);
          ASSERT_EQ(want.tnear, got.tnear);
          ASSERT_EQ(want.tfar, got.tfar);
          ++compared;
        }
        EXPECT_EQ(start.facing_normal, mode_normal(sp, mode));
      }
    }
  }
  EXPECT_EQ(compared, 2u * 400u * 2u * 8u);
  EXPECT_GT(lifted, 100u);  // the sphere's points are lifted
  EXPECT_GT(below, 1000u);  // and about half the directions lie below the surface
}

TEST(Study, FrameWriterWritesEachFrameAsItWasHandedOver) {
  // 40 frames through 3 threads and 2 buffers: each writer sees the film as it was when handed over, although
  // the caller overwrites its film at once (as a study reuses its own), and every frame is written once.
  FrameWriter writer(3, 2);
  std::mutex mutex;
  std::map<int, float> written;  // frame → the beauty the writer saw
  Film film = make_film(8, 4, AovSet{}, 0);
  for (int k = 0; k < 40; ++k) {
    std::fill(film.beauty.begin(), film.beauty.end(), Vec4(static_cast<float>(k)));
    writer.write(film, [k, &mutex, &written](const Film& copy) {
      std::this_thread::sleep_for(std::chrono::microseconds(200 * (k % 3)));  // writes finish out of order
      const float seen = copy.beauty[copy.index(7, 3)].r;
      for (const Vec4& b : copy.beauty) ASSERT_EQ(b.r, seen);  // one frame's film, not a mix
      std::lock_guard lock(mutex);
      EXPECT_TRUE(written.emplace(k, seen).second) << "frame " << k << " written twice";
    });
    std::fill(film.beauty.begin(), film.beauty.end(), Vec4(-1.0f));  // the study's next frame
  }
  writer.finish();
  ASSERT_EQ(written.size(), 40u);
  for (const auto& [k, seen] : written) EXPECT_EQ(seen, static_cast<float>(k));
  EXPECT_THROW(writer.write(film, [](const Film&) {}), Error);  // finished
}

TEST(Study, FrameWriterReportsTheFirstWriteError) {
  // A write that fails stops the writer: the error comes back from a later write() or from finish(), and no
  // write starts after it.
  FrameWriter writer(1, 1);
  std::atomic<int> started{0};
  const Film film = make_film(2, 2, AovSet{}, 0);
  bool thrown = false;
  try {
    for (int k = 0; k < 50; ++k) {
      writer.write(film, [k, &started](const Film&) {
        ++started;
        if (k == 2) throw Error("frame_2.exr", "", "disk full", ErrorKind::output);
      });
    }
    writer.finish();
  } catch (const Error& e) {
    thrown = true;
    EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(thrown);
  EXPECT_EQ(started.load(), 3);  // frames 0, 1 and the failing 2; one thread, so nothing ran beside them
}

TEST(Study, SlicesMergeIntoTheFullRunBitForBit) {
  StudyOptions o = zurich_study({2024, 12, 21}, 8 * 60, 16 * 60, 30);
  o.render.width = 64;
  o.render.height = 48;
  o.render.spp = 2;
  o.sun_angular_diameter_deg = 0.53;
  o.sun_shadow_samples = 5;
  const Scene scene = pole_scene();
  const Camera camera = test::ortho_camera(Vec3(0, 30, 0), Vec3(0, -1, 0), Vec3(0, 0, -1), 8.0f, 6.0f);
  const auto fingerprinted = [&](const StudyOptions& options) {
    StudyRun r = run(scene, camera, options, false);
    Scene with_sun = scene;
    add_study_sun(with_sun, options);
    const StudyFingerprint fp = study_fingerprint(with_sun, "pole", camera, options, r.frames);
    r.counts.study_hash = fp.hash;
    r.counts.study_description = fp.description;
    return r.counts;
  };
  const SunHoursCounts full = fingerprinted(o);
  ASSERT_EQ(full.frames, 17u);
  std::vector<SunHoursCounts> parts;
  std::vector<std::string> names;
  for (int i = 1; i <= 3; ++i) {
    StudyOptions part = o;
    part.slice = {i, 3};
    parts.push_back(fingerprinted(part));
    names.push_back("part " + std::to_string(i));
    EXPECT_EQ(parts.back().study_hash, full.study_hash);
  }
  EXPECT_EQ(parts[0].frames + parts[1].frames + parts[2].frames, 17u);
  EXPECT_EQ(parts[0].frames, 6u);  // frames 0, 3, 6, 9, 12, 15
  const SunHoursCounts merged = merge_sun_hours({parts[2], parts[0], parts[1]}, names);
  EXPECT_EQ(merged.sunlit, full.sunlit);
  EXPECT_EQ(merged.covered, full.covered);
  EXPECT_EQ(merged.frames, full.frames);
  EXPECT_EQ(merged.sun_up_frames, full.sun_up_frames);
  uint64_t lit = 0;
  for (uint32_t v : full.sunlit) lit += v;
  EXPECT_GT(lit, 0u);

  // Written out, the merged map and the full run's are the same file, byte for byte.
  const fs::path dir = fs::temp_directory_path() / ("phongrt_study_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_sun_hours_exr((dir / "full.exr").string(), full);
  write_sun_hours_exr((dir / "merged.exr").string(), merged);
  const auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(dir / "full.exr"), bytes(dir / "merged.exr"));
  // And the file gives the tallies back.
  const SunHoursCounts back = read_sun_hours_exr((dir / "merged.exr").string());
  EXPECT_EQ(back.sunlit, full.sunlit);
  EXPECT_EQ(back.covered, full.covered);
  EXPECT_EQ(back.study_hash, full.study_hash);
  EXPECT_EQ(back.study_description, full.study_description);
  EXPECT_EQ(back.sun_up_frames, full.sun_up_frames);
  EXPECT_EQ(back.slice.count, 1);
  const Image image = read_image((dir / "merged.exr").string());
  size_t sun_channel = image.channel_names.size();
  for (size_t c = 0; c < image.channel_names.size(); ++c) {
    if (image.channel_names[c] == "sun_hours") sun_channel = c;
  }
  ASSERT_LT(sun_channel, image.channel_names.size());
  for (size_t p = 0; p < full.pixel_count(); ++p) {
    ASSERT_EQ(image.pixels[p * image.channels + sun_channel], static_cast<float>(sun_hours(full, p)));
  }

  // Merge refuses what is not one whole study.
  EXPECT_THROW(merge_sun_hours({parts[0], parts[1]}, names), Error);             // slice 3 missing
  EXPECT_THROW(merge_sun_hours({parts[0], parts[1], parts[1]}, names), Error);   // slice 2 twice
  StudyOptions other = o;
  other.north.north_deg = 10.0;
  other.slice = {3, 3};
  const SunHoursCounts stranger = fingerprinted(other);
  EXPECT_NE(stranger.study_hash, full.study_hash);
  EXPECT_THROW(merge_sun_hours({parts[0], parts[1], stranger}, names), Error);

  // A damaged or foreign file is an error, not a crash.
  const std::string good = bytes(dir / "full.exr");
  for (size_t cut : {size_t(0), size_t(20), good.size() / 3, good.size() - 10}) {
    std::ofstream(dir / "cut.exr", std::ios::binary) << good.substr(0, cut);
    EXPECT_THROW(read_sun_hours_exr((dir / "cut.exr").string()), Error) << cut;
  }
  Film film = make_film(4, 4, AovSet{}, 0);
  write_image((dir / "render.exr").string(), film);
  EXPECT_THROW(read_sun_hours_exr((dir / "render.exr").string()), Error);
  fs::remove_all(dir);
}

TEST(Study, SunHoursPngShowsTheShareInSunUnderAnUncutTitle) {
  // 320 × 240, a year of daylight at 30-minute steps: the long title cannot fit a 320-pixel strip.
  SunHoursCounts c;
  c.width = 320, c.height = 240, c.spp = 4, c.shadow_samples = 1, c.step_minutes = 30;
  c.sun_up_frames = 17 * 365, c.frames = c.sun_up_frames, c.days = 365;  // 8.5 h a day, 3102.5 h in all
  c.sunlit.assign(c.pixel_count(), 0);
  c.covered.assign(c.pixel_count(), 0);
  const uint32_t all_day = c.sun_up_frames * c.shadow_samples;  // sunlit samples of one covered pixel sample
  for (int y = 0; y < c.height; ++y) {
    for (int x = 1; x < c.width; ++x) {  // column 0 sees no surface
      const size_t p = static_cast<size_t>(y) * c.width + x;
      c.covered[p] = x < 160 ? 4 : 2;                           // right half: half its samples hit
      c.sunlit[p] = x < 160 ? 4 * all_day / 2 : 2 * all_day;     // left: half the daylight; right: all of it
    }
  }
  const fs::path dir = fs::temp_directory_path() / ("phongrt_study_png_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "sun_hours.png").string();
  const LegendInfo info = write_sun_hours_png(path, c);
  const Image png = read_image(path);
  EXPECT_EQ(png.width, 320);  // the legend fits the image's width: no band beside it
  const std::vector<float> mid = color_map_srgb({0.5f, 1.0f}, ColorMap::viridis);
  const float tolerance = 0.5f / 255 + 1e-6f;  // half an 8-bit level
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(png.at(50, 100, k), mid[k], tolerance) << k;                           // share 0.5
    EXPECT_NEAR(png.at(250, 100, k), 0.5f * mid[3 + k] + 0.5f * 0.5f, tolerance) << k;  // share 1, coverage 0.5
    EXPECT_NEAR(png.at(0, 100, k), 0.5f, tolerance) << k;                              // no surface: mid grey
  }
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("phongrt:daylight_hours"), std::string::npos);
  if (!OIIO::ImageBufAlgo::text_size("0", info.font_px, kLegendFont).defined()) {
    GTEST_SKIP() << "no " << kLegendFont << " font (Debian: fonts-dejavu-core): title not checked";
  }
  EXPECT_TRUE(info.labels_drawn);
  EXPECT_NE(info.caption, "hours in direct sun over 365 days, of 3102.5 h of daylight");  // ~330 px > 298
  EXPECT_LE(OIIO::ImageBufAlgo::text_size(info.caption, info.font_px, kLegendFont).width(), info.strip_width);
  EXPECT_EQ(info.strip_width, 320 - 2 * info.font_px);
  fs::remove_all(dir);
}

std::string hhmm(int minute) {
  char text[32];
  std::snprintf(text, sizeof text, "%02d:%02d", minute / 60, minute % 60);
  return text;
}

// "2024-12-21T09:00:00+01:00" → the instant it names.
UtcTime parse_iso_with_offset(const std::string& text) {
  EXPECT_EQ(text.size(), 25u) << text;
  const CivilTime local = parse_civil_time(text.substr(0, 19));
  const int sign = text[19] == '-' ? -1 : 1;
  const int offset = sign * (std::stoi(text.substr(20, 2)) * 3600 + std::stoi(text.substr(23, 2)) * 60);
  return UtcTime{utc_from_civil(local).unix_seconds - offset};
}

TEST(Study, SunTableRowsAreTheSolarPositions) {
  for (bool refraction : {true, false}) {
    StudyOptions o = zurich_study({2024, 3, 20}, 6 * 60, 19 * 60, 45);
    o.solar.refraction = refraction;
    const std::vector<StudyFrame> frames = study_frames(o);
    std::istringstream csv(sun_csv(frames));
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "frame,time,azimuth_deg,elevation_deg");
    size_t row = 0;
    while (std::getline(csv, line)) {
      std::istringstream fields(line);
      std::string frame, time, azimuth, elevation;
      std::getline(fields, frame, ',');
      std::getline(fields, time, ',');
      std::getline(fields, azimuth, ',');
      std::getline(fields, elevation, ',');
      EXPECT_EQ(std::stoi(frame), static_cast<int>(row));
      // 06:00 + 45 min steps, CET (+01:00) on 20 March.
      const int minute = 6 * 60 + 45 * static_cast<int>(row);
      EXPECT_EQ(time.substr(11, 5), hhmm(minute)) << line;
      EXPECT_EQ(time.substr(19), "+01:00");
      const SolarPosition sun = solar_position(parse_iso_with_offset(time), o.site, o.solar);
      EXPECT_NEAR(std::stod(azimuth), sun.azimuth_deg, 5e-7) << line;  // printed to 1e-6°
      EXPECT_NEAR(std::stod(elevation), sun.elevation_deg, 5e-7) << line;
      if (!refraction) {
        EXPECT_NEAR(std::stod(elevation), sun.elevation_without_refraction_deg, 5e-7);
      }
      ++row;
    }
    EXPECT_EQ(row, frames.size());
    EXPECT_EQ(row, 18u);  // 06:00 .. 18:45
  }
}

TEST(Study, ScheduleSkipsTheSpringGapAndSpansDayRanges) {
  // Europe/Zurich jumps from 02:00 to 03:00 on 31 March 2024: 02:00 and 02:30 do not exist.
  const std::vector<StudyFrame> gap = study_frames(zurich_study({2024, 3, 31}, 60, 4 * 60, 30));
  std::vector<std::string> times;
  for (const StudyFrame& f : gap) times.push_back(study_frame_time(f).substr(11));
  EXPECT_EQ(times, (std::vector<std::string>{"01:00:00+01:00", "01:30:00+01:00", "03:00:00+02:00", "03:30:00+02:00",
                                             "04:00:00+02:00"}));
  EXPECT_EQ(gap[2].utc.unix_seconds - gap[1].utc.unix_seconds, 30.0 * 60.0);  // 01:30 CET → 03:00 CEST
  // 1..21 December every 10 days, 09:00-15:00 hourly: three days of seven frames, numbered in order.
  StudyOptions o = zurich_study({2024, 12, 1}, 9 * 60, 15 * 60, 60);
  o.schedule.last_date = {2024, 12, 21};
  o.schedule.day_step = 10;
  const std::vector<StudyFrame> days = study_frames(o);
  ASSERT_EQ(days.size(), 21u);
  EXPECT_EQ(days[7].local.day, 11);
  EXPECT_EQ(days[7].local.hour, 9);
  EXPECT_EQ(days[20].local.day, 21);
  EXPECT_EQ(days[20].local.hour, 15);
  for (size_t i = 0; i < days.size(); ++i) EXPECT_EQ(days[i].index, static_cast<int>(i));
  // Slices interleave: frame k is in slice k mod n + 1.
  FrameSlice second{2, 4};
  const std::vector<size_t> mine = slice_frames(days, second);
  EXPECT_EQ(mine, (std::vector<size_t>{1, 5, 9, 13, 17}));
}

TEST(Study, SunriseToSunsetFramesCoverTheDayAndPolarNightHasNone) {
  StudyOptions o = zurich_study({2024, 12, 21}, 0, 0, 20);
  o.schedule.window = DayWindow::sunrise_to_sunset;
  const std::vector<StudyFrame> frames = study_frames(o);
  const SunTimes day = sun_times({2024, 12, 21}, o.zone, o.site, o.solar);
  ASSERT_FALSE(frames.empty());
  // The first frame's 20 minutes reach past sunrise, the one before would not; likewise at sunset.
  const double half = 10.0 * 60.0;
  EXPECT_GT(frames.front().utc.unix_seconds + half, day.sunrise->unix_seconds);
  EXPECT_LE(frames.front().utc.unix_seconds + half - 2 * half, day.sunrise->unix_seconds);
  EXPECT_LT(frames.back().utc.unix_seconds - half, day.sunset->unix_seconds);
  EXPECT_GE(frames.back().utc.unix_seconds - half + 2 * half, day.sunset->unix_seconds);
  for (const StudyFrame& f : frames) EXPECT_EQ(f.local.minute % 20, 0);
  // Tromsø in midwinter: the sun does not rise, there is nothing to render.
  StudyOptions polar = o;
  polar.site = {69.6492, 18.9553, 0.0};
  polar.zone = load_time_zone("Europe/Oslo");
  EXPECT_TRUE(study_frames(polar).empty());
  // ... and in midsummer it does not set: the whole day's grid, sun up in every frame.
  polar.schedule.first_date = polar.schedule.last_date = {2024, 6, 21};
  const std::vector<StudyFrame> midnight_sun = study_frames(polar);
  EXPECT_EQ(midnight_sun.size(), 72u);
  for (const StudyFrame& f : midnight_sun) EXPECT_TRUE(f.sun_up);
}

TEST(Study, BadOptionsAreRejected) {
  const StudyOptions good = zurich_study({2024, 12, 21}, 9 * 60, 15 * 60, 60);
  EXPECT_NO_THROW(validate_study_options(good));
  const auto rejects = [&](auto change) {
    StudyOptions o = good;
    change(o);
    EXPECT_THROW(validate_study_options(o), Error);
  };
  rejects([](StudyOptions& o) { o.site.latitude_deg = 90.5; });
  rejects([](StudyOptions& o) { o.site.longitude_deg = -181.0; });
  rejects([](StudyOptions& o) { o.site.latitude_deg = NAN; });
  rejects([](StudyOptions& o) { o.schedule.step_minutes = 0; });
  rejects([](StudyOptions& o) { o.schedule.from_minutes = 16 * 60; });
  rejects([](StudyOptions& o) { o.schedule.to_minutes = 1440; });
  rejects([](StudyOptions& o) { o.schedule.first_date = {2024, 2, 30}; });
  rejects([](StudyOptions& o) { o.schedule.last_date = {2024, 12, 20}; });
  rejects([](StudyOptions& o) { o.schedule.day_step = 0; });
  rejects([](StudyOptions& o) { o.slice = {4, 3}; });
  rejects([](StudyOptions& o) { o.slice = {0, 3}; });
  rejects([](StudyOptions& o) { o.sun_angular_diameter_deg = -1.0; });
  rejects([](StudyOptions& o) {
    o.sun_angular_diameter_deg = 0.53;
    o.render.spp = 64;
    o.sun_shadow_samples = 65;
  });
  rejects([](StudyOptions& o) { o.render.width = 0; });
  // 3 years of every minute is 1.6 million frames: refused before any is computed.
  StudyOptions long_study = good;
  long_study.schedule = {{2020, 1, 1}, {2022, 12, 31}, 1, DayWindow::clock, 0, 1439, 1};
  EXPECT_THROW(study_frames(long_study), Error);
  // Without a diameter the sun traces one ray per sample, whatever sun_shadow_samples says.
  StudyOptions hard = good;
  hard.render.spp = 64;
  hard.sun_shadow_samples = 4096;
  EXPECT_NO_THROW(validate_study_options(hard));
}

TEST(Study, FrameNamesCarryTimestampsOrNumbers) {
  StudyFrame f;
  f.index = 3;
  f.local = {2024, 12, 21, 9, 5, 0.0};
  EXPECT_EQ(study_frame_path("frame_{timestamp}.exr", f), "frame_2024-12-21T0905.exr");
  EXPECT_EQ(study_frame_path("f%05d.png", f), "f00003.png");
  EXPECT_EQ(study_frame_path("%d_{timestamp}_100%%.exr", f), "3_2024-12-21T0905_100%.exr");
  EXPECT_THROW(study_frame_path("frame.exr", f), Error);
  EXPECT_THROW(study_frame_path("f%s.exr", f), Error);
  EXPECT_THROW(study_frame_path("f%5d.exr", f), Error);
  // Hour and minute alone repeat over a range of days; the timestamp has the date.
  StudyOptions o = zurich_study({2024, 12, 20}, 9 * 60, 10 * 60, 60);
  o.schedule.last_date = {2024, 12, 21};
  const std::vector<StudyFrame> frames = study_frames(o);
  EXPECT_NO_THROW(check_study_frame_paths("{timestamp}.exr", frames));
  EXPECT_NO_THROW(check_study_frame_paths("%04d.exr", frames));
  EXPECT_NO_THROW(check_study_frame_paths("exr/%04d.exr", frames));
  // Nothing is written outside the study's folder.
  EXPECT_THROW(check_study_frame_paths("../%04d.exr", frames), Error);
  EXPECT_THROW(check_study_frame_paths("a/../../%04d.exr", frames), Error);
  EXPECT_THROW(check_study_frame_paths("/tmp/%04d.exr", frames), Error);
}

TEST(Study, PlanViewLooksDownWithNorthUp) {
  const Scene scene = pole_scene();
  const Vec3 centre(3.0f, 0.0f, -2.0f);
  for (double north_deg : {0.0, 90.0}) {
    const Camera plan = plan_view_camera(scene, centre, 10.0f, {UpAxis::y, north_deg}, 200, 100);
    const CameraRays rays = prepare_camera(plan, 200, 100);
    EXPECT_NEAR(rays.forward.y, -1.0f, 1e-6f);
    EXPECT_GT(rays.origin.y, kPoleHeight);  // above everything
    // The middle of the top edge is 10 m north of the centre; the middle of the right edge 20 m east.
    const Vec3 top = generate_ray(rays, Vec2(100.0f, 0.0f)).origin, right = generate_ray(rays, Vec2(200.0f, 50.0f)).origin;
    const Vec3 north = north_deg == 0.0 ? Vec3(0, 0, -1) : Vec3(1, 0, 0);
    const Vec3 east = north_deg == 0.0 ? Vec3(1, 0, 0) : Vec3(0, 0, 1);
    EXPECT_NEAR(glm::dot(top - centre, north), 10.0f, 1e-4f);
    EXPECT_NEAR(glm::dot(right - centre, east), 20.0f, 1e-4f);
  }
}

TEST(Study, FingerprintChangesWithWhatTheMapDependsOn) {
  const Scene scene = pole_scene();
  const Camera camera = down_camera();
  const StudyOptions o = zurich_study({2024, 12, 21}, 9 * 60, 15 * 60, 60);
  const auto hash = [&](const Scene& s, const Camera& c, const StudyOptions& options) {
    return study_fingerprint(s, "pole", c, options, study_frames(options)).hash;
  };
  const uint64_t base = hash(scene, camera, o);
  EXPECT_EQ(hash(scene, camera, o), base);
  StudyOptions sliced = o;
  sliced.slice = {2, 5};
  EXPECT_EQ(hash(scene, camera, sliced), base);  // slices of one study share it
  Scene moved = scene;
  moved.meshes[1].positions[0].y += 0.001f;
  EXPECT_NE(hash(moved, camera, o), base);
  Camera turned = camera;
  turned.xmag = 21.0f;
  EXPECT_NE(hash(scene, turned, o), base);
  StudyOptions later = o;
  later.schedule.to_minutes = 16 * 60;
  EXPECT_NE(hash(scene, camera, later), base);
  StudyOptions denver = o;
  denver.zone = load_time_zone("America/Denver");
  EXPECT_NE(hash(scene, camera, denver), base);
  StudyOptions soft = o;
  soft.sun_angular_diameter_deg = 0.53;
  EXPECT_NE(hash(scene, camera, soft), base);
}

}  // namespace
}  // namespace phongrt
