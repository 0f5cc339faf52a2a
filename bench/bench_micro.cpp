// bench_micro.cpp — micro-benchmarks of the per-sample hot functions (Google Benchmark): the reflection
// models, sample patterns, surface-point construction, and a small whole render.
#include "phongrt/accel.h"
#include "phongrt/default_scene.h"
#include "phongrt/reflection.h"
#include "phongrt/render.h"
#include "phongrt/sampling.h"
#include "phongrt/surface.h"

#include <benchmark/benchmark.h>

namespace {
using namespace phongrt;

void BM_ReflectLight(benchmark::State& state) {
  ReflectionParams params;
  params.model = state.range(0) ? ReflectionModel::blinn_phong : ReflectionModel::phong;
  const Vec3 n = glm::normalize(Vec3(0.1f, 0.2f, 1.0f)), l = glm::normalize(Vec3(0.5f, 0.3f, 0.8f));
  Vec3 v = glm::normalize(Vec3(-0.2f, 0.1f, 1.0f));
  for (auto _ : state) {
    benchmark::DoNotOptimize(reflect_light(n, l, v, params));
    v.x += 1e-9f;
  }
}
BENCHMARK(BM_ReflectLight)->Arg(0)->Arg(1);

void BM_SobolOwen(benchmark::State& state) {
  uint32_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sobol_owen_2d(i++, 12345u));
}
BENCHMARK(BM_SobolOwen);

void BM_SobolOwenLanes(benchmark::State& state) {  // a packet's 16 points per iteration
  uint32_t index[kMaxLanes], seed[kMaxLanes];
  float u[kMaxLanes], v[kMaxLanes];
  for (int i = 0; i < kMaxLanes; ++i) index[i] = static_cast<uint32_t>(i), seed[i] = 12345u + static_cast<uint32_t>(i);
  for (auto _ : state) {
    sobol_owen_2d_lanes(kMaxLanes, index, seed, u, v);
    benchmark::DoNotOptimize(u);
    benchmark::DoNotOptimize(v);
    for (uint32_t& i : index) i += kMaxLanes;
  }
  state.SetItemsProcessed(state.iterations() * kMaxLanes);
}
BENCHMARK(BM_SobolOwenLanes);

void BM_MakeSurfacePoint(benchmark::State& state) {
  const Scene scene = make_default_scene();
  uint32_t prim = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(make_surface_point(scene, 1, prim, Vec2(0.2f, 0.3f), Vec3(0, 0, -1)));
    prim = (prim + 1) % 320;
  }
}
BENCHMARK(BM_MakeSurfacePoint);

void BM_RenderDefaultScene(benchmark::State& state) {
  const Scene scene = make_default_scene();
  const Accel accel(scene);
  RenderOptions options;
  options.width = 320;
  options.height = 180;
  options.spp = static_cast<int>(state.range(0));
  RenderStats stats;
  uint64_t rays = 0;
  for (auto _ : state) {
    const Film film = render(scene, accel, scene.cameras[0], options, &stats);
    benchmark::DoNotOptimize(film.beauty.data());
    rays += stats.primary_rays + stats.shadow_rays;
  }
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(rays) / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderDefaultScene)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
