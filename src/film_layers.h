// film_layers.h — every layer of a Film, in one order (internal to the library): the checkpoint file's order, and
// the order in which the render loop pairs the frame's film with a tile's own.
#pragma once

#include "phongrt/film.h"

#include <cstddef>

namespace phongrt {

/// Calls f(layer, planes) for every layer member of Film (a pointer to it) with the count of its per-pixel planes:
/// one per light for the per-light layers, else one. A layer the film lacks is an empty vector.
template <typename F>
void for_each_layer(const Film& film, F&& f) {
  f(&Film::beauty, size_t{1});
  f(&Film::ambient, size_t{1}), f(&Film::emission, size_t{1}), f(&Film::normal, size_t{1});
  f(&Film::position, size_t{1}), f(&Film::albedo, size_t{1}), f(&Film::depth, size_t{1});
  f(&Film::object_id, size_t{1}), f(&Film::primitive_id, size_t{1}), f(&Film::material_id, size_t{1});
  f(&Film::light_diffuse, film.light_count), f(&Film::light_specular, film.light_count);
  f(&Film::light_visibility, film.light_count), f(&Film::light_occluder, film.light_count);
}

}  // namespace phongrt
