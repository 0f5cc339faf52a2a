// cli/scene_args.cpp — the loader flags shared by the subcommands that read a scene.
#include "scene_args.h"

#include "phongrt/error.h"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>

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
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, UpAxis>{{"y", UpAxis::y}, {"z", UpAxis::z}}))
      ->default_str("y");
}

CLI::Option* add_shading_flag(CLI::App* cmd, ShadingMode& mode) {
  return cmd->add_option("--shading", mode, "Where the reflection model is evaluated")
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, ShadingMode>{
          {"phong", ShadingMode::phong}, {"gouraud", ShadingMode::gouraud}, {"flat", ShadingMode::flat}}))
      ->default_str("phong");
}

CLI::Option* add_model_flag(CLI::App* cmd, ReflectionModel& model) {
  return cmd->add_option("--model", model, "Specular lobe")
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, ReflectionModel>{{"phong", ReflectionModel::phong},
                                                                 {"blinn-phong", ReflectionModel::blinn_phong}}))
      ->default_str("blinn-phong");
}

CLI::Option* add_color_map_flag(CLI::App* cmd, ColorMap& map, const std::string& what) {
  return cmd->add_option("--colormap", map, "Colour map of " + what)
      ->type_name("NAME")
      ->transform(choices(std::map<std::string, ColorMap>{{"viridis", ColorMap::viridis},
                                                          {"magma", ColorMap::magma},
                                                          {"inferno", ColorMap::inferno},
                                                          {"turbo", ColorMap::turbo}}))
      ->default_str("viridis");
}

Camera choose_camera(const Scene& scene, const std::string& scene_name, const std::string* wanted, float aspect,
                     bool& framed) {
  framed = false;
  if (wanted) {
    if (const std::optional<size_t> index = find_camera(scene, *wanted)) return scene.cameras[*index];
    const bool digits = !wanted->empty() &&
                        std::all_of(wanted->begin(), wanted->end(), [](unsigned char c) { return std::isdigit(c); });
    if (digits && wanted->size() < 10 && std::stoul(*wanted) < scene.cameras.size()) {
      return scene.cameras[std::stoul(*wanted)];
    }
    std::string names;
    for (size_t i = 0; i < scene.cameras.size(); ++i) {
      names += fmt::format("{}{} '{}'", i ? ", " : "", i, scene.cameras[i].name);
    }
    throw Error("", "--camera " + *wanted,
                fmt::format("no such camera in {} ({})", scene_name,
                            names.empty() ? "it has none" : "its cameras: " + names));
  }
  if (!scene.cameras.empty()) return scene.cameras.front();
  framed = true;
  return auto_frame_camera(scene, aspect);
}

void print_warnings(const Scene& scene) {
  for (const std::string& warning : scene.warnings) fmt::print(stderr, "phongrt: warning: {}\n", warning);
}

}  // namespace phongrt::cli
