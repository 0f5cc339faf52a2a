// cli/cli_util.h — small parsers the subcommands share: "x,y,z" vectors, local "HH:MM" times, dates,
// "i/n" slices, the scene argument, and the CLI11 value maps of the shading flags.
#pragma once

#include "phongrt/math.h"
#include "phongrt/reflection.h"
#include "phongrt/scene.h"
#include "phongrt/shading.h"
#include "phongrt/timezone.h"

#include <map>
#include <string>

namespace phongrt::cli {

/// "1.5,0,-2" → Vec3; throws Error naming `flag` for anything but three finite numbers.
Vec3 parse_vec3(const std::string& text, const std::string& flag);

/// Local "HH:MM" (00:00..23:59, one- or two-digit hour) → minutes after midnight; throws Error naming `flag`.
int parse_clock_minutes(const std::string& text, const std::string& flag);

/// "YYYY-MM-DD" → a valid Gregorian date; throws Error naming `flag`.
CivilDate parse_date(const std::string& text, const std::string& flag);

/// "i/n" with 1 ≤ i ≤ n → {i, n}; throws Error naming `flag`.
std::pair<int, int> parse_slice(const std::string& text, const std::string& flag);

/// The scene a SCENE argument names: "default" (or empty) is the built-in scene.
Scene load_scene_argument(const std::string& name);

/// Values of --shading and --model.
const std::map<std::string, ShadingMode>& shading_mode_names();
const std::map<std::string, ReflectionModel>& reflection_model_names();

}  // namespace phongrt::cli
