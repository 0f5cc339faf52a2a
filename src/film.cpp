// film.cpp — AOV names and buffer allocation.
#include "phongrt/film.h"

#include "huge_pages.h"

namespace phongrt {

std::string_view aov_name(Aov aov) {
  switch (aov) {
    case Aov::beauty: return "beauty";
    case Aov::ambient: return "ambient";
    case Aov::emission: return "emission";
    case Aov::normal: return "N";
    case Aov::position: return "P";
    case Aov::depth: return "Z";
    case Aov::albedo: return "albedo";
    case Aov::object_id: return "object_id";
    case Aov::primitive_id: return "primitive_id";
    case Aov::material_id: return "material_id";
    case Aov::light_diffuse: return "light.diffuse";
    case Aov::light_specular: return "light.specular";
    case Aov::light_visibility: return "light.visibility";
    case Aov::light_occluder: return "light.occluder";
    case Aov::count_: break;
  }
  return "?";
}

AovSet AovSet::all() {
  AovSet set;
  set.bits = (1u << static_cast<uint32_t>(Aov::count_)) - 1u;
  return set;
}

Film make_film(int width, int height, AovSet aovs, size_t light_count) {
  Film film;
  film.width = width;
  film.height = height;
  film.aovs = aovs;
  film.light_count = light_count;
  const size_t n = film.pixel_count();
  assign_on_huge_pages(film.beauty, n, Vec4(0.0f));
  const auto alloc = [&](auto& buffer, Aov aov, auto value, size_t layers = 1) {
    if (aovs.has(aov)) assign_on_huge_pages(buffer, n * layers, value);
  };
  alloc(film.ambient, Aov::ambient, Color(0.0f));
  alloc(film.emission, Aov::emission, Color(0.0f));
  alloc(film.normal, Aov::normal, Color(0.0f));
  alloc(film.position, Aov::position, Color(0.0f));
  alloc(film.albedo, Aov::albedo, Color(0.0f));
  alloc(film.depth, Aov::depth, std::numeric_limits<float>::infinity());
  alloc(film.object_id, Aov::object_id, kNoId);
  alloc(film.primitive_id, Aov::primitive_id, kNoId);
  alloc(film.material_id, Aov::material_id, kNoId);
  alloc(film.light_diffuse, Aov::light_diffuse, Color(0.0f), light_count);
  alloc(film.light_specular, Aov::light_specular, Color(0.0f), light_count);
  alloc(film.light_visibility, Aov::light_visibility, 0.0f, light_count);
  alloc(film.light_occluder, Aov::light_occluder, kNoId, light_count);
  return film;
}

uint64_t film_pixel_bytes(AovSet aovs, size_t light_count) {
  // A pixel of no light and of one: a hostile scene's millions of lights are counted, not allocated.
  const auto bytes = [&](size_t lights) {
    const Film one = make_film(1, 1, aovs, lights);
    uint64_t sum = 0;
    for_each_layer(one, [&](auto layer, size_t) { sum += (one.*layer).size() * sizeof((one.*layer)[0]); });
    return sum;
  };
  const uint64_t unlit = bytes(0);
  return unlit + static_cast<uint64_t>(light_count) * (bytes(1) - unlit);
}

}  // namespace phongrt
