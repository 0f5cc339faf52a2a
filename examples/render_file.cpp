// examples/render_file.cpp — phongrt as a library: load a scene (or the built-in one), render it with
// Blinn-Phong at 4 samples per pixel, and write a PNG. Usage: render_file SCENE OUTPUT.png
#include "phongrt/accel.h"
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/scene_load.h"

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SCENE OUTPUT.png\n", argv[0]);
    return 2;
  }
  try {
    const phongrt::LoadedScene loaded = phongrt::load_scene(argv[1]);  // "default", .gltf/.glb, .obj, .json
    const phongrt::Scene& scene = loaded.scene;
    const phongrt::Camera camera =
        scene.cameras.empty() ? phongrt::auto_frame_camera(scene, 16.0f / 9.0f) : scene.cameras.front();
    const phongrt::Accel accel(scene);  // the Embree BVH
    phongrt::RenderOptions options;
    options.width = 640;
    options.height = 360;
    options.spp = 4;
    options.shading.model = phongrt::ReflectionModel::blinn_phong;
    const phongrt::Film film = phongrt::render(scene, accel, camera, options);
    phongrt::write_image(argv[2], film);  // atomic: a temporary file renamed when complete
    std::printf("wrote %s\n", argv[2]);
    return 0;
  } catch (const phongrt::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
