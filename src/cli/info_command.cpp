// cli/info_command.cpp — `phongrt info SCENE [--json]`: what a scene holds (objects, meshes, instances,
// triangles, materials, textures, lights, cameras, bounds, render settings), whether the headlight or an
// auto-framed camera will stand in, and every warning; as text or as one JSON object.
#include "commands.h"
#include "scene_args.h"

#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/scene_load.h"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <memory>

namespace phongrt::cli {
namespace {

struct InfoArgs {
  SceneArgs scene;
  bool json = false;
};

const char* light_type(const Light& light) {
  if (const auto* point = std::get_if<PointLight>(&light.shape)) return point->radius > 0.0f ? "sphere" : "point";
  if (std::holds_alternative<DirectionalLight>(light.shape)) return "directional";
  if (std::holds_alternative<SpotLight>(light.shape)) return "spot";
  if (std::holds_alternative<DiskLight>(light.shape)) return "disk";
  return "quad";
}

const char* shading_name(ShadingMode mode) {
  switch (mode) {
    case ShadingMode::flat:
      return "flat";
    case ShadingMode::gouraud:
      return "gouraud";
    case ShadingMode::phong:
      return "phong";
  }
  return "phong";
}

const char* model_name(ReflectionModel model) { return model == ReflectionModel::phong ? "phong" : "blinn-phong"; }

// A float as the shortest decimal that reads back as it (0.8f prints "0.8", not "0.800000011920929").
double num(float v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  return std::strtod(std::string(text, end).c_str(), nullptr);
}

nlohmann::ordered_json vec(Vec3 v) { return {num(v.x), num(v.y), num(v.z)}; }

nlohmann::ordered_json describe(const LoadedScene& loaded) {
  const Scene& scene = loaded.scene;
  nlohmann::ordered_json info;
  info["scene"] = loaded.source;
  info["objects"] = scene.objects;
  info["meshes"] = scene.meshes.size();
  info["instances"] = scene.instances.size();
  size_t mesh_triangles = 0;
  for (const Mesh& mesh : scene.meshes) mesh_triangles += mesh.triangle_count();
  info["triangles"] = triangle_count(scene);
  info["mesh_triangles"] = mesh_triangles;
  auto& materials = info["materials"] = nlohmann::ordered_json::array();
  for (const Material& m : scene.materials) {
    materials.push_back({{"name", m.name},
                         {"base_color", vec(m.base_color)},
                         {"diffuse", vec(m.diffuse)},
                         {"specular", vec(m.specular)},
                         {"shininess", num(m.shininess)},
                         {"shininess_model", model_name(m.shininess_model)},
                         {"texture", m.base_color_texture.valid() ? nlohmann::ordered_json(m.base_color_texture.texture)
                                                                  : nlohmann::ordered_json()},
                         {"double_sided", m.double_sided}});
  }
  auto& textures = info["textures"] = nlohmann::ordered_json::array();
  for (const Texture& t : scene.textures) {
    textures.push_back({{"name", t.name}, {"width", t.width}, {"height", t.height}});
  }
  // Lights and cameras in full (placement, units, falloff): what an external engine needs to match the view.
  auto& lights = info["lights"] = nlohmann::ordered_json::array();
  std::vector<std::string> light_names;
  for (const Light& l : scene.lights) light_names.push_back(l.name);
  const std::vector<std::string> layers = light_layer_names(light_names);
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    lights.push_back(nlohmann::ordered_json::parse(light_record(scene.lights[i], layers[i])));
  }
  auto& cameras = info["cameras"] = nlohmann::ordered_json::array();
  for (const Camera& c : scene.cameras) cameras.push_back(nlohmann::ordered_json::parse(camera_record(c)));
  const Bounds bounds = world_bounds(scene);
  info["bounds"] = bounds.empty() ? nlohmann::ordered_json()
                                  : nlohmann::ordered_json{{"min", vec(bounds.lower)}, {"max", vec(bounds.upper)}};
  info["headlight"] = scene.lights.empty();
  info["auto_camera"] = scene.cameras.empty();
  // What render adds: the camera framing the scene (its distance depends on the image's aspect; recorded for
  // the default 960x540) and the headlight, whose direction follows the camera's orientation only.
  const RenderOptions defaults;
  const Camera view = scene.cameras.empty()
                          ? auto_frame_camera(scene, static_cast<float>(defaults.width) / static_cast<float>(defaults.height))
                          : scene.cameras.front();
  if (scene.cameras.empty() && !bounds.empty()) info["framing_camera"] = nlohmann::ordered_json::parse(camera_record(view));
  if (scene.lights.empty()) {
    const Light light = headlight(view);
    info["headlight_light"] = nlohmann::ordered_json::parse(light_record(light, light_layer_names({light.name})[0]));
  }
  auto& settings = info["settings"] = nlohmann::ordered_json::object();
  const SceneSettings& s = loaded.settings;
  if (s.width) settings["width"] = *s.width;
  if (s.height) settings["height"] = *s.height;
  if (s.spp) settings["spp"] = *s.spp;
  if (s.shading) settings["shading"] = shading_name(*s.shading);
  if (s.model) settings["model"] = model_name(*s.model);
  if (s.output) settings["output"] = *s.output;
  if (s.ao_samples) settings["ao_samples"] = *s.ao_samples;
  if (s.ao_distance) settings["ao_distance"] = num(*s.ao_distance);
  info["warnings"] = scene.warnings;
  return info;
}

std::string text(Vec3 v) { return fmt::format("({:.4g}, {:.4g}, {:.4g})", v.x, v.y, v.z); }

void print_text(const LoadedScene& loaded) {
  const Scene& scene = loaded.scene;
  fmt::print("scene: {}\n", loaded.source);
  fmt::print("objects: {}\n", scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) fmt::print("  {} {}\n", i, scene.objects[i]);
  size_t mesh_triangles = 0;
  for (const Mesh& mesh : scene.meshes) mesh_triangles += mesh.triangle_count();
  fmt::print("meshes: {} ({} triangles)\n", scene.meshes.size(), mesh_triangles);
  fmt::print("instances: {}\n", scene.instances.size());
  fmt::print("triangles: {}\n", triangle_count(scene));
  fmt::print("materials: {}\n", scene.materials.size());
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& m = scene.materials[i];
    fmt::print("  {} {}: kd {} ks {} shininess {:.4g} ({}){}{}\n", i, m.name, text(m.diffuse), text(m.specular),
               m.shininess, model_name(m.shininess_model),
               m.base_color_texture.valid() ? fmt::format(", texture {}", m.base_color_texture.texture) : "",
               m.double_sided ? ", double-sided" : "");
  }
  fmt::print("textures: {}\n", scene.textures.size());
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    fmt::print("  {} {} {}x{}\n", i, scene.textures[i].name, scene.textures[i].width, scene.textures[i].height);
  }
  fmt::print("lights: {}\n", scene.lights.size());
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    fmt::print("  {} {} '{}' intensity {:.4g} color {}{}\n", i, light_type(l), l.name, l.intensity, text(l.color),
               l.enabled ? "" : " (disabled)");
  }
  fmt::print("cameras: {}\n", scene.cameras.size());
  for (size_t i = 0; i < scene.cameras.size(); ++i) {
    const Camera& c = scene.cameras[i];
    fmt::print("  {} '{}' {}\n", i, c.name, c.projection == Projection::perspective ? "perspective" : "orthographic");
  }
  const Bounds bounds = world_bounds(scene);
  if (bounds.empty()) {
    fmt::print("bounds: empty\n");
  } else {
    fmt::print("bounds: {} .. {}\n", text(bounds.lower), text(bounds.upper));
  }
  fmt::print("headlight: {}\n", scene.lights.empty() ? "yes (the scene has no lights)" : "no");
  if (scene.cameras.empty()) fmt::print("camera: none; render frames the whole scene automatically\n");
  const SceneSettings& s = loaded.settings;
  std::string settings;
  const auto add = [&settings](const std::string& item) { settings += (settings.empty() ? "" : ", ") + item; };
  if (s.width) add(fmt::format("width {}", *s.width));
  if (s.height) add(fmt::format("height {}", *s.height));
  if (s.spp) add(fmt::format("spp {}", *s.spp));
  if (s.shading) add(fmt::format("shading {}", shading_name(*s.shading)));
  if (s.model) add(fmt::format("model {}", model_name(*s.model)));
  if (s.output) add(fmt::format("output {}", *s.output));
  if (s.ao_samples) add(fmt::format("ao_samples {}", *s.ao_samples));
  if (s.ao_distance) add(fmt::format("ao_distance {:.4g}", *s.ao_distance));
  fmt::print("settings: {}\n", settings.empty() ? "none" : settings);
  fmt::print("warnings: {}\n", scene.warnings.size());
  for (const std::string& w : scene.warnings) fmt::print("  {}\n", w);
}

int run_info(const InfoArgs& args) {
  const LoadedScene loaded = load_scene(args.scene.scene, args.scene.load);
  if (args.json) {
    fmt::print("{}\n", describe(loaded).dump(2));
  } else {
    print_text(loaded);
  }
  return 0;
}

}  // namespace

void add_info_command(CLI::App& app, Runner& run) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a scene: objects, meshes, materials, lights, cameras, warnings");
  add_scene_flags(cmd, args->scene);
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->callback([args, &run] { run = [args] { return run_info(*args); }; });
}

}  // namespace phongrt::cli
