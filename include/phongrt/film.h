// phongrt/film.h — the render's output buffers (AOVs): the beauty image and, on request, its parts —
// ambient, emission, per-light diffuse/specular/visibility/occluder — and surface data (N, P, Z, albedo,
// ids). Colour AOVs are filtered averages of the pixel's samples; data AOVs (N, P, Z, ids) come from the
// pixel's sample nearest its centre, so they are never blends of two surfaces.
#pragma once

#include "phongrt/math.h"
#include "phongrt/scene.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <string>
#include <string_view>
#include <vector>

namespace phongrt {

/// The allocator of the film's layers: storage starting on a 64-byte cache line, so that a row of a tile (16 pixels:
/// 256 bytes of beauty, 64 of a float layer) covers whole lines instead of straddling one more, which the tile on
/// its left writes too.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  CacheLineAllocator() noexcept = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) noexcept {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlignment)); }
  // The unsized form: clang declares the sized one only under -fsized-deallocation.
  void deallocate(T* p, size_t) noexcept { ::operator delete(p, kAlignment); }
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) noexcept { return true; }
};

/// One layer of a film: a std::vector whose storage starts on a cache line.
template <typename T>
using FilmLayer = std::vector<T, CacheLineAllocator<T>>;

enum class Aov : uint32_t {
  beauty,
  ambient,
  emission,
  normal,      ///< world shading normal "N"
  position,    ///< world position "P"
  depth,       ///< camera-space depth along −Z "Z"
  albedo,
  object_id,
  primitive_id,
  material_id,
  light_diffuse,
  light_specular,
  light_visibility,
  light_occluder,
  count_,
};

/// The AOV's name on the command line and in files ("N", "light.diffuse", ...).
std::string_view aov_name(Aov aov);

/// A set of AOVs. Beauty is always present.
struct AovSet {
  uint32_t bits = 1u << static_cast<uint32_t>(Aov::beauty);

  bool has(Aov aov) const { return (bits >> static_cast<uint32_t>(aov)) & 1u; }
  AovSet& add(Aov aov) {
    bits |= 1u << static_cast<uint32_t>(aov);
    return *this;
  }
  bool any_per_light() const {
    return has(Aov::light_diffuse) || has(Aov::light_specular) || has(Aov::light_visibility) ||
           has(Aov::light_occluder);
  }
  static AovSet all();
};

struct Film {
  int width = 0, height = 0;
  AovSet aovs;
  size_t light_count = 0;
  FilmLayer<Vec4> beauty;  ///< linear RGB; A = share of samples that hit a surface
  FilmLayer<Color> ambient, emission, normal, position, albedo;
  FilmLayer<float> depth;  ///< +∞ where no surface
  FilmLayer<uint32_t> object_id, primitive_id, material_id;
  /// Per-light layers, light-major: [light · width · height + pixel].
  FilmLayer<Color> light_diffuse, light_specular;
  FilmLayer<float> light_visibility;
  FilmLayer<uint32_t> light_occluder;

  size_t pixel_count() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  size_t index(int x, int y) const { return static_cast<size_t>(y) * static_cast<size_t>(width) + x; }
};

/// Allocates the buffers of `aovs` for a width × height image with `light_count` lights.
Film make_film(int width, int height, AovSet aovs, size_t light_count);

/// Calls f(layer, planes) for every layer member of Film (a pointer to it) with the count of its per-pixel planes:
/// one per light for the per-light layers, else one. A layer the film lacks is an empty vector. The one list of the
/// layers, in one order: a checkpoint file's, and the one in which the render pairs a tile's own film with the
/// frame's.
template <typename F>
void for_each_layer(const Film& film, F&& f) {
  f(&Film::beauty, size_t{1});
  f(&Film::ambient, size_t{1}), f(&Film::emission, size_t{1}), f(&Film::normal, size_t{1});
  f(&Film::position, size_t{1}), f(&Film::albedo, size_t{1}), f(&Film::depth, size_t{1});
  f(&Film::object_id, size_t{1}), f(&Film::primitive_id, size_t{1}), f(&Film::material_id, size_t{1});
  f(&Film::light_diffuse, film.light_count), f(&Film::light_specular, film.light_count);
  f(&Film::light_visibility, film.light_count), f(&Film::light_occluder, film.light_count);
}

/// Bytes a pixel of a film of `aovs` with `light_count` lights takes, over all its layers.
uint64_t film_pixel_bytes(AovSet aovs, size_t light_count);

}  // namespace phongrt
