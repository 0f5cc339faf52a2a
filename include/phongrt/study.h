// phongrt/study.h — sun and shadow studies: a site, a time zone and a schedule of local times become frames
// with the sun's position (solar.h); the camera's primary hits are traced once and only the sun's shadow
// rays are traced per frame; per pixel, exact integer counts of sunlit shadow samples add up to a sun-hours
// map that slices of a study (--frames i/n) can be merged into, bit for bit. docs/shadow-studies.md.
#pragma once

#include "phongrt/accel.h"
#include "phongrt/camera.h"
#include "phongrt/colormap.h"
#include "phongrt/legend.h"
#include "phongrt/film.h"
#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/scene.h"
#include "phongrt/shading.h"
#include "phongrt/solar.h"
#include "phongrt/surface.h"
#include "phongrt/timezone.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace phongrt {

/// Which times of each day a study renders.
enum class DayWindow {
  clock,              ///< from_minutes, from + step, ... up to and including to_minutes (local wall clock)
  sunrise_to_sunset,  ///< the local grid 00:00, step, 2·step, ... whose frames' intervals overlap the day
};

/// The study's calendar: days, and the local times of each day. Every frame stands for the `step_minutes`
/// centred on its time (so 09:00-15:00 in steps of 60 min, seven frames, stands for 08:30-15:30).
struct StudySchedule {
  CivilDate first_date;
  CivilDate last_date;  ///< inclusive; equal to first_date for a one-day study
  int day_step = 1;     ///< every day_step-th day from first_date
  DayWindow window = DayWindow::sunrise_to_sunset;
  int from_minutes = 9 * 60;  ///< clock window: local minutes after midnight, 0..1439
  int to_minutes = 15 * 60;   ///< clock window: inclusive, ≥ from_minutes
  int step_minutes = 60;      ///< 1..1440
};

/// Which of a study's frames this run renders: frame k belongs to slice (k mod count) + 1.
struct FrameSlice {
  int index = 1;  ///< 1..count
  int count = 1;
};

/// Largest number of frames a study may have.
inline constexpr int kMaxStudyFrames = 1000000;

/// Largest spp × sun shadow samples: the sunlit-sample counts then reconstruct exactly from the float
/// visibility layer (see visible_sample_count) and a pixel's count over kMaxStudyFrames fits 32 bits.
inline constexpr int kMaxStudySamplesPerPixel = 4096;

/// What a study run reports while it works.
struct StudyProgress {
  enum class Phase { tracing_primary_hits, rendering_frames, done };
  Phase phase = Phase::tracing_primary_hits;
  int frames_done = 0;
  int frames_total = 0;          ///< frames of this run's slice
  double fraction = 0.0;         ///< of the whole run, in [0, 1]
  double elapsed_seconds = 0.0;
  double eta_seconds = 0.0;      ///< remaining, from the frames' work so far (0 until some is done)
};

struct StudyOptions {
  SiteLocation site;
  SolarOptions solar;     ///< refraction on by default
  TimeZone zone;          ///< what the schedule's local times are read in
  StudySchedule schedule;
  SceneNorth north;       ///< where true north lies in the scene
  double sun_angular_diameter_deg = 0.0;  ///< 0: a hard-edged sun; 0.53: the real sun's soft edges
  int sun_shadow_samples = 16;            ///< shadow rays per pixel sample when the sun has a diameter
  Color sun_color{1.0f};
  float sun_intensity = 1.0f;             ///< the sun's DirectionalLight intensity
  Color sky_ambient{0.2f};                ///< ambient light ia while the sun is up (0 at night)
  bool keep_lights = false;  ///< keep the scene's own lights (and its ambient) next to the sun
  RenderOptions render;      ///< image size, samples, shading; light.visibility is always added
  uint64_t max_memory_bytes = 0;  ///< memory budget; hit records are cached up to a quarter of it (0 = default)
  FrameSlice slice;
  std::function<void(const StudyProgress&)> progress;  ///< at most every 0.1 s and at the end
  const std::atomic<bool>* cancel = nullptr;                  ///< set it to stop between frames, tiles or bands of rows
};

/// One time step of a study.
struct StudyFrame {
  int index = 0;               ///< 0-based over the whole study (all slices)
  CivilTime local;             ///< the wall-clock time scheduled, in the study's zone
  int32_t utc_offset_seconds = 0;  ///< the zone's offset at that instant
  UtcTime utc;
  SolarPosition sun;
  bool sun_up = false;         ///< sun.above_horizon: the sun lights the scene in this frame
};

/// The AOVs of a study's frame images: every layer but the occluder ids, unless asked for (naming the
/// occluder takes closest-hit shadow rays instead of any-hit ones).
AovSet study_frame_aovs(bool occluders = false);

/// Throws Error when the options cannot make a study (site, dates, window, step, slice, samples, size).
void validate_study_options(const StudyOptions& options);

/// Every frame of the study, in time order, with the sun's position. Clock times the zone's clocks skip
/// (a spring-forward gap) are left out; times they repeat are taken once, at the earlier instant.
std::vector<StudyFrame> study_frames(const StudyOptions& options);

/// The indices (into `frames`) of the frames that `slice` renders.
std::vector<size_t> slice_frames(const std::vector<StudyFrame>& frames, const FrameSlice& slice);

/// Name of the sun's light (and of its EXR layers light.sun.*).
inline constexpr const char* kStudySunName = "sun";

/// Turns `scene` into a study's scene: the sun becomes light 0 (named kStudySunName), and the scene's own
/// lights are dropped unless options.keep_lights.
void add_study_sun(Scene& scene, const StudyOptions& options);

/// The sun light of one frame: a directional light along sunlight_direction(), disabled below the horizon.
Light study_sun_light(const StudyFrame& frame, const StudyOptions& options);

/// A plan view: orthographic, looking down the scene's up axis at `centre` from above the scene's bounds,
/// with true north at the top of the image and `half_height_m` metres from the centre to the top edge.
Camera plan_view_camera(const Scene& scene, Vec3 centre, float half_height_m, const SceneNorth& north, int width,
                        int height);

/// The integer number of sunlit shadow samples behind a pixel's visibility value, for `samples` =
/// spp × shadow samples. Throws Error when `visibility` is not such a count over `samples` (to 0.01),
/// which would make the sun-hours map inexact.
uint32_t visible_sample_count(float visibility, uint32_t samples);

/// The exact per-pixel tallies of (part of) a study, from which the sun-hours map follows.
struct SunHoursCounts {
  int width = 0, height = 0;
  uint32_t spp = 1;                   ///< pixel samples
  uint32_t shadow_samples = 1;        ///< sun shadow rays per pixel sample
  int step_minutes = 60;              ///< what one frame stands for
  uint32_t frames = 0;                ///< frames tallied (sun up or not)
  uint32_t sun_up_frames = 0;         ///< of which the sun was up
  uint32_t study_frames = 0;          ///< frames of the whole study
  int days = 0;                       ///< days of the whole study
  FrameSlice slice;                   ///< which part; {1, 1} for a whole study or a merge of all parts
  uint64_t study_hash = 0;            ///< study_fingerprint().hash: parts of one study share it
  std::string study_description;      ///< the JSON text that was hashed
  std::vector<uint32_t> sunlit;       ///< per pixel: Σ over frames of its sunlit shadow samples
  std::vector<uint32_t> covered;      ///< per pixel: its pixel samples that hit a surface (0..spp)

  size_t pixel_count() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  /// Shadow samples of one pixel in one frame: spp × shadow_samples.
  uint32_t samples_per_pixel() const { return spp * shadow_samples; }
};

/// Hours in direct sun of pixel p: sunlit / (spp·shadow samples) × step.
double sun_hours(const SunHoursCounts& counts, size_t p);
/// Hours in shadow of pixel p while the sun is up: covered share × daylight hours − sun hours.
double shadow_hours(const SunHoursCounts& counts, size_t p);
/// Hours with the sun up over the tallied frames: sun_up_frames × step.
double daylight_hours(const SunHoursCounts& counts);

/// What identifies a study for merging: a JSON description of everything the sun-hours map depends on
/// (geometry, camera, samples, site, frames' instants) and its 64-bit FNV-1a hash.
struct StudyFingerprint {
  std::string description;
  uint64_t hash = 0;
};

StudyFingerprint study_fingerprint(const Scene& scene, const std::string& scene_name, const Camera& camera,
                                   const StudyOptions& options, const std::vector<StudyFrame>& frames);

/// Where a cached hit's shadow rays towards a distant light start, for any direction of the light:
/// shadow_ray_origin()'s terminator-lifted point and its offset along the geometric normal (surface.h)
/// depend on the light only through the side of the surface it is on, so they are computed once per sample.
/// 48 bytes, where a frame would otherwise read the 180-byte SurfacePoint.
struct SunShadowStart {
  Vec3 lifted{0.0f};            ///< the position after Hanika's lift (the position itself where there is none)
  Vec3 offset{0.0f};            ///< shadow_offset(sp) × the geometric normal, component by component
  Vec3 geometric_normal{0.0f};  ///< the side of the surface the offset goes to
  Vec3 facing_normal{0.0f};     ///< mode_normal(sp, mode): the light reaches the sample only from this side
};

/// The shadow-ray start of the hit `sp` under shading `mode`.
SunShadowStart sun_shadow_start(const SurfacePoint& sp, ShadingMode mode);

/// The shadow ray towards a distant light along unit `to_light`: bit for bit shadow_ray(sp, ls) for the
/// LightSample ls = {to_light, kInfinity, ...} of `start`'s hit.
Ray sun_shadow_ray(const SunShadowStart& start, Vec3 to_light);

/// Called after each rendered frame with its film (light 0 is the sun); e.g. to write the frame's image.
using StudyFrameSink = std::function<void(const StudyFrame&, const Film&)>;

/// Writes a study's frames on background threads while it renders on: write() copies a frame's film into
/// one of `slots` buffers and runs the given writer for it on one of `threads` threads (frames are separate
/// files, so several are written at once); it waits while every buffer is taken. Whatever the writer needs of
/// the frame's moment (metadata of the scene's current sun) must be captured by it, not read when it runs.
/// The first exception a writer throws is thrown again by the next write() or by finish(); no writer starts
/// after it.
class FrameWriter {
 public:
  /// `threads` ≥ 1 writer threads, `slots` ≥ 1 film buffers (each the size of one frame's film).
  FrameWriter(int threads, int slots);
  ~FrameWriter();  ///< finishes the writes under way and those queued; never throws
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  /// Queues `writer` to run for a copy of `film`.
  void write(const Film& film, std::function<void(const Film&)> writer);
  /// Waits until every queued write is done and stops the threads; throws the first write error. No write()
  /// after it.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct StudyStats {
  double trace_seconds = 0.0;    ///< primary hits and what every frame shares (the cache), once
  double frames_seconds = 0.0;   ///< shading and shadow rays of every frame (sink calls excluded)
  double sink_seconds = 0.0;     ///< time spent in the frame sink (writing images)
  uint64_t primary_rays = 0;
  uint64_t shadow_rays = 0;
  bool kept_surfaces = false;    ///< memory allowed caching the hits' surface records (kept where frames read them)
  bool shaded_frames = false;    ///< frames were shaded (a sink wants images); else only shadow rays traced
  bool sun_only_shading = false; ///< frames after the first re-shaded only the sun's light (the rest cached)
  bool cancelled = false;
};

/// Renders the frames of options.slice: traces the primary hits once, then per frame sets the sun
/// (scene.lights[0], as add_study_sun left it) and shades the cached hits into one reused Film for the
/// sink: the first frame fully (render_hits), the others, when the memory budget allows, by re-shading only
/// the sun's light over what does not change (the same film, bit for bit). Without a sink only the sun's
/// shadow rays are traced (the same rays, the same tallies). Returns the slice's tallies (study_hash and
/// description left empty: see study_fingerprint).
SunHoursCounts run_study(Scene& scene, const Accel& accel, const Camera& camera, const std::vector<StudyFrame>& frames,
                         const StudyOptions& options, const StudyFrameSink& sink = {}, StudyStats* stats = nullptr);

/// Adds up the tallies of a study's parts. Throws Error (naming the parts' `names`) unless they come from
/// one study (same hash, size, samples and coverage) and hold each slice 1..n exactly once.
SunHoursCounts merge_sun_hours(const std::vector<SunHoursCounts>& parts, const std::vector<std::string>& names);

/// Writes the tallies as an EXR: sun_hours, shadow_hours (FLOAT) and the exact sunlit and covered counts
/// (UINT), with the study's description, hash and slice in the header. Atomic.
void write_sun_hours_exr(const std::string& path, const SunHoursCounts& counts);

/// Reads what write_sun_hours_exr wrote; throws Error for any other or damaged file.
SunHoursCounts read_sun_hours_exr(const std::string& path);

/// Writes the false-colour PNG of the sun hours (0 h → the map's first colour, the daylight hours → its
/// last; blended with grey by the pixel's coverage) with a legend strip below marked in hours, through
/// write_color_mapped_image. Atomic. LegendInfo::labels_drawn is false when the legend font is missing.
LegendInfo write_sun_hours_png(const std::string& path, const SunHoursCounts& counts, ColorMap map = ColorMap::viridis);

/// The frame's image path: `pattern` with "{timestamp}" replaced by the local time (2024-12-21T0900)
/// and a printf-style "%d" / "%05d" by the frame index. Throws Error for a pattern with neither.
std::string study_frame_path(const std::string& pattern, const StudyFrame& frame);

/// Throws Error when `pattern` gives two frames the same path, or leads outside the output folder.
void check_study_frame_paths(const std::string& pattern, const std::vector<StudyFrame>& frames);

/// The local time of a frame as ISO 8601 with its offset: 2024-12-21T09:00:00+01:00.
std::string study_frame_time(const StudyFrame& frame);

/// The sun table, one row per frame: frame,time,azimuth_deg,elevation_deg (azimuth clockwise from true
/// north, elevation refracted when the options say so; both to 1e-6°).
std::string sun_csv(const std::vector<StudyFrame>& frames);

/// Header attributes for a frame's image: the render's (render_metadata) plus the sun's time and angles.
std::vector<std::pair<std::string, std::string>> study_frame_metadata(const StudyFrame& frame, const RenderRecord& record);

}  // namespace phongrt
