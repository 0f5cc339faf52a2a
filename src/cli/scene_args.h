// cli/scene_args.h — what the subcommands that read a scene share: the flags that become LoadOptions, the
// shading and colour-map choices, picking the camera, and printing what the loaders noticed (Scene::warnings)
// as "phongrt: warning: ..." lines.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "phongrt/colormap.h"
#include "phongrt/scene_load.h"
#include "phongrt/shading.h"

namespace phongrt::cli {

struct SceneArgs {
  std::string scene = "default";
  LoadOptions load;
};

/// Adds the positional scene argument and the loader flags (--gltf-scene, --allow-outside-paths,
/// --ignore-required-extensions, --up-axis) to `cmd`.
void add_scene_flags(CLI::App* cmd, SceneArgs& args);

/// A validator that maps the names in `map` (any case) to their enum values, and lists just the names in
/// --help ("phong|gouraud|flat") rather than CLI11's "value in {...} OR {...}".
template <typename E>
CLI::Validator choices(const std::map<std::string, E>& map) {
  std::string names;
  for (const auto& entry : map) names += (names.empty() ? "" : "|") + entry.first;
  CLI::Validator validator = CLI::CheckedTransformer(map, CLI::ignore_case);
  validator.description(names);
  return validator;
}

/// Whether a flag was given (flags a subcommand does not have, null here, never are).
inline bool given(const CLI::Option* flag) { return flag && flag->count() > 0; }

/// --shading phong|gouraud|flat and --model phong|blinn-phong.
CLI::Option* add_shading_flag(CLI::App* cmd, ShadingMode& mode);
CLI::Option* add_model_flag(CLI::App* cmd, ReflectionModel& model);

/// --colormap viridis|magma|inferno|turbo, for the image `what` describes.
CLI::Option* add_color_map_flag(CLI::App* cmd, ColorMap& map, const std::string& what);

/// The camera `wanted` names (a name first, else an index; nullptr = none asked for), else the scene's first,
/// else one that frames the whole scene at `aspect` (then `framed` is set). Throws Error naming the scene's
/// cameras when `wanted` matches none.
Camera choose_camera(const Scene& scene, const std::string& scene_name, const std::string* wanted, float aspect,
                     bool& framed);

/// Prints every warning of the scene as "phongrt: warning: <file>: <what>" on stderr.
void print_warnings(const Scene& scene);

}  // namespace phongrt::cli
