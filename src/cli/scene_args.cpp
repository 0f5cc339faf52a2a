// cli/scene_args.cpp — the loader flags shared by the subcommands that read a scene.
#include "scene_args.h"

#include <fmt/core.h>

#include <cstdio>
#include <map>

namespace phongrt::cli {

void add_scene_flags(CLI::App* cmd, SceneArgs& args) {
  cmd->add_option("scene", args.scene, "Scene: 'default' (built in), a .gltf/.glb, an .obj or a .json scene file")
      ->capture_default_str();
  cmd->add_option("--gltf-scene", args.load.gltf_scene, "glTF scene index (default: the file's default scene)")
      ->check(CLI::Range(0, 1 << 20));
  cmd->add_flag("--allow-outside-paths", args.load.allow_outside_paths,
                "Follow paths in files that lead outside the file's folder");
  cmd->add_flag("--ignore-required-extensions", args.load.ignore_required_extensions,
                "Render glTF files that require extensions phongrt does not support");
  cmd->add_option("--up-axis", args.load.up_axis, "Up axis of OBJ files (Z-up files are turned to Y-up)")
      ->transform(choices(std::map<std::string, UpAxis>{{"y", UpAxis::y}, {"z", UpAxis::z}}))
      ->default_str("y");
}

void print_warnings(const Scene& scene) {
  for (const std::string& warning : scene.warnings) fmt::print(stderr, "phongrt: warning: {}\n", warning);
}

}  // namespace phongrt::cli
