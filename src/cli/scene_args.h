// cli/scene_args.h — what `render` and `info` share: the flags that become LoadOptions, and printing what the
// loaders noticed (Scene::warnings) as "phongrt: warning: ..." lines.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "phongrt/scene_load.h"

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

/// Prints every warning of the scene as "phongrt: warning: <file>: <what>" on stderr.
void print_warnings(const Scene& scene);

}  // namespace phongrt::cli
