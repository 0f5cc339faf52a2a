// image_io.cpp — display-image encoding, layered EXR output, atomic file replacement, image reading.
#include "phongrt/image_io.h"

#include "phongrt/error.h"
#include "phongrt/version.h"
#include "png_read.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>

namespace phongrt {
namespace fs = std::filesystem;
namespace {

std::string lowercase_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

float tone_map(float x, ToneMap op) {
  switch (op) {
    case ToneMap::reinhard:
      return x / (1.0f + x);
    case ToneMap::aces:
      // Narkowicz 2015, "ACES Filmic Tone Mapping Curve".
      return (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
    case ToneMap::none:
    default:
      return x;
  }
}

void write_display(const std::string& temp_path, const std::string& path, ImageFormat format, const Film& film,
                   const OutputOptions& options) {
  const bool sixteen_bit = format == ImageFormat::tiff;
  const int channels = 3;
  OIIO::ImageSpec spec(film.width, film.height, channels, sixteen_bit ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", options.srgb ? "sRGB" : "Linear");
  spec.attribute("Software", "phongrt");
  if (format == ImageFormat::jpeg) spec.attribute("CompressionQuality", 95);
  for (const auto& [key, value] : options.metadata) spec.attribute("phongrt:" + key, value);

  const size_t n = film.pixel_count() * channels;
  const float scale = sixteen_bit ? 65535.0f : 255.0f;
  std::vector<uint16_t> wide;
  std::vector<uint8_t> narrow;
  if (sixteen_bit) {
    wide.resize(n);
  } else {
    narrow.resize(n);
  }
  for (size_t p = 0; p < film.pixel_count(); ++p) {
    for (int c = 0; c < channels; ++c) {
      const float q = std::floor(display_encode(film.beauty[p][c], options) * scale + 0.5f);
      if (sixteen_bit) {
        wide[p * channels + c] = static_cast<uint16_t>(q);
      } else {
        narrow[p * channels + c] = static_cast<uint8_t>(q);
      }
    }
  }
  auto out = OIIO::ImageOutput::create(temp_path);
  if (!out) throw Error(path, "", "cannot create an image writer: " + OIIO::geterror(), ErrorKind::output);
  if (!out->open(temp_path, spec)) throw Error(path, "", "cannot write: " + out->geterror(), ErrorKind::output);
  const bool ok = sixteen_bit ? out->write_image(OIIO::TypeDesc::UINT16, wide.data())
                              : out->write_image(OIIO::TypeDesc::UINT8, narrow.data());
  if (!ok || !out->close()) throw Error(path, "", "cannot write: " + out->geterror(), ErrorKind::output);
}

// Adds channels `prefix` + suffixes, reading `components` floats from `base` with a stride of `stride` bytes.
void add_float_channels(Imf::Header& header, Imf::FrameBuffer& frame, const std::string& prefix,
                        const std::vector<std::string>& suffixes, const float* base, size_t stride, int width,
                        Imf::PixelType file_type) {
  for (size_t c = 0; c < suffixes.size(); ++c) {
    const std::string name = prefix.empty() ? suffixes[c] : prefix + "." + suffixes[c];
    header.channels().insert(name, Imf::Channel(file_type));
    frame.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(base + c)), stride,
                                  stride * static_cast<size_t>(width)));
  }
}

void add_uint_channel(Imf::Header& header, Imf::FrameBuffer& frame, const std::string& name, const uint32_t* base,
                      int width) {
  header.channels().insert(name, Imf::Channel(Imf::UINT));
  frame.insert(name, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(const_cast<uint32_t*>(base)), sizeof(uint32_t),
                                sizeof(uint32_t) * static_cast<size_t>(width)));
}

void write_exr(const std::string& temp_path, const std::string& path, const Film& film, const OutputOptions& options) {
  Imf::Header header(film.width, film.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const auto& [key, value] : options.metadata) header.insert("phongrt:" + key, Imf::StringAttribute(value));
  Imf::FrameBuffer frame;
  const Imf::PixelType colour_type = options.half_float ? Imf::HALF : Imf::FLOAT;
  const int w = film.width;
  const std::vector<std::string> rgb = {"R", "G", "B"}, xyz = {"X", "Y", "Z"};
  const auto colour_layer = [&](const std::string& name, const FilmLayer<Color>& buffer, size_t offset = 0) {
    if (!buffer.empty()) {
      add_float_channels(header, frame, name, rgb, &buffer[offset].x, sizeof(Color), w, colour_type);
    }
  };
  // The beauty is the unnamed default layer, as compositing tools expect.
  add_float_channels(header, frame, "", {"R", "G", "B", "A"}, &film.beauty[0].x, sizeof(Vec4), w, colour_type);
  colour_layer("ambient", film.ambient);
  colour_layer("emission", film.emission);
  colour_layer("albedo", film.albedo);
  if (!film.normal.empty()) add_float_channels(header, frame, "N", xyz, &film.normal[0].x, sizeof(Vec3), w, Imf::FLOAT);
  if (!film.position.empty()) {
    add_float_channels(header, frame, "P", xyz, &film.position[0].x, sizeof(Vec3), w, Imf::FLOAT);
  }
  if (!film.depth.empty()) add_float_channels(header, frame, "", {"Z"}, film.depth.data(), sizeof(float), w, Imf::FLOAT);
  if (!film.object_id.empty()) add_uint_channel(header, frame, "object_id", film.object_id.data(), w);
  if (!film.primitive_id.empty()) add_uint_channel(header, frame, "primitive_id", film.primitive_id.data(), w);
  if (!film.material_id.empty()) add_uint_channel(header, frame, "material_id", film.material_id.data(), w);
  const size_t pixels = film.pixel_count();
  for (size_t l = 0; l < film.light_count; ++l) {
    const std::string layer =
        "light." + (l < options.light_layer_names.size() ? options.light_layer_names[l] : "light" + std::to_string(l));
    colour_layer(layer + ".diffuse", film.light_diffuse, l * pixels);
    colour_layer(layer + ".specular", film.light_specular, l * pixels);
    if (!film.light_visibility.empty()) {
      add_float_channels(header, frame, layer, {"visibility"}, &film.light_visibility[l * pixels], sizeof(float), w,
                         colour_type);
    }
    if (!film.light_occluder.empty()) {
      add_uint_channel(header, frame, layer + ".occluder", &film.light_occluder[l * pixels], w);
    }
  }
  try {
    Imf::OutputFile file(temp_path.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(film.height);
  } catch (const std::exception& e) {
    throw Error(path, "", std::string("cannot write: ") + e.what(), ErrorKind::output);
  }
}

}  // namespace

ImageFormat image_format_for(const std::string& path) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".png") return ImageFormat::png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::jpeg;
  if (ext == ".tif" || ext == ".tiff") return ImageFormat::tiff;
  if (ext == ".exr") return ImageFormat::exr;
  throw Error(path, "", "unsupported output format '" + ext + "' (use .png, .jpg, .tif or .exr)", ErrorKind::input);
}

float display_encode(float linear, const OutputOptions& options) {
  float x = linear * std::exp2(options.exposure_ev);
  if (!(x > 0.0f)) return 0.0f;  // also maps NaN to black
  x = std::min(tone_map(x, options.tone_map), 1.0f);
  if (!options.srgb) return x;
  return std::min(srgb_encode(x), 1.0f);  // 1.055·1 − 0.055 may round above 1
}

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  // Hidden, unique per process and call, same extension (writers pick the format by it). Built by appends:
  // GCC 12 warns falsely (-Wrestrict, bug 105651) on `"." + string`.
  std::string name(".");
  name.append(target.stem().string()).append(".tmp-").append(std::to_string(::getpid()));
  name.append("-").append(std::to_string(counter.fetch_add(1))).append(target.extension().string());
  const fs::path temp = folder / name;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw Error(path, "", "cannot write: folder '" + folder.string() + "' does not exist", ErrorKind::output);
  }
  try {
    write(temp.string());
    fs::rename(temp, target);
  } catch (const fs::filesystem_error& e) {
    fs::remove(temp, ec);
    throw Error(path, "", std::string("cannot write: ") + e.code().message(), ErrorKind::output);
  } catch (...) {
    fs::remove(temp, ec);
    throw;
  }
}

void write_image(const std::string& path, const Film& film, const OutputOptions& options) {
  const ImageFormat format = image_format_for(path);
  write_atomically(path, [&](const std::string& temp) {
    if (format == ImageFormat::exr) {
      write_exr(temp, path, film, options);
    } else {
      write_display(temp, path, format, film, options);
    }
  });
}

Image read_image(const std::string& path) {
  const auto check_size = [&](int64_t width, int64_t height, int64_t channels) {
    if (width * height * channels > (int64_t(1) << 30)) {
      throw Error(path, "", "image is too large (" + std::to_string(width) + "x" + std::to_string(height) + ")");
    }
  };
  // A PNG's samples come from libpng first (png_read.h: a corrupt file is one line, without libpng's own print),
  // then its metadata from OpenImageIO, which only reads the header of a file known to decode.
  png_read::Samples png;
  if (png_read::is_png_file(path)) {
    const png_read::Input input{{}, path, path};
    const png_read::Header header = png_read::read_header(input);
    check_size(header.width, header.height, header.channels);
    png = png_read::read_samples(input);
  }
  // Pixels as stored: OpenImageIO would otherwise premultiply the colour of straight-alpha files (PNG) by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw Error(path, "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1) {
    throw Error(path, "", "unsupported image layout");
  }
  check_size(spec.width, spec.height, spec.nchannels);
  if (!png.bytes.empty() && (png.width != spec.width || png.height != spec.height || png.channels != spec.nchannels)) {
    throw Error(path, "", "unsupported image layout (libpng and OpenImageIO disagree on it)");
  }
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.nchannels;
  image.channel_names = spec.channelnames;
  const std::string colour_space = spec.get_string_attribute("oiio:ColorSpace");
  image.srgb_encoded = colour_space == "sRGB" || (colour_space.empty() && !spec.format.is_floating_point());
  image.pixels.resize(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  if (!png.bytes.empty()) {
    png_read::convert_to_float(png, image.pixels.data());
    return image;
  }
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data())) {
    throw Error(path, "", "cannot decode image: " + in->geterror());
  }
  // OpenImageIO normalises integer channels into [0, 1]; id channels (UINT) want their integer back.
  for (int c = 0; c < spec.nchannels; ++c) {
    if (spec.channelformat(c) != OIIO::TypeDesc::UINT) continue;
    for (size_t i = c; i < image.pixels.size(); i += spec.nchannels) {
      image.pixels[i] = static_cast<float>(std::round(static_cast<double>(image.pixels[i]) * 4294967295.0));
    }
  }
  return image;
}

std::vector<std::string> light_layer_names(const std::vector<std::string>& light_names) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (size_t i = 0; i < light_names.size(); ++i) {
    std::string name;
    for (char c : light_names[i]) {
      name += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
    }
    if (name.empty()) name = "light" + std::to_string(i);
    std::string unique = name;
    for (int k = 2; used.count(unique); ++k) unique = name + "_" + std::to_string(k);
    used.insert(unique);
    names.push_back(unique);
  }
  return names;
}

namespace {

using Json = nlohmann::ordered_json;

Json vec_json(Vec3 v) { return Json::array({v.x, v.y, v.z}); }

std::string_view attenuation_name(Attenuation a) {
  switch (a) {
    case Attenuation::inverse_square: return "inverse_square";
    case Attenuation::gltf: return "gltf";
    case Attenuation::none: default: return "none";
  }
}

Json light_json(const Light& light, const std::string& layer) {
  Json j;
  j["layer"] = layer;
  j["name"] = light.name;
  std::visit(
      [&](const auto& shape) {
        using T = std::decay_t<decltype(shape)>;
        if constexpr (std::is_same_v<T, PointLight>) {
          j["type"] = shape.radius > 0.0f ? "sphere" : "point";
          j["position"] = vec_json(shape.position);
          if (shape.radius > 0.0f) j["radius"] = shape.radius;
        } else if constexpr (std::is_same_v<T, DirectionalLight>) {
          j["type"] = "directional";
          j["direction"] = vec_json(shape.direction);
          j["angular_diameter_deg"] = glm::degrees(shape.angular_diameter_radians);
        } else if constexpr (std::is_same_v<T, SpotLight>) {
          j["type"] = "spot";
          j["position"] = vec_json(shape.position);
          j["direction"] = vec_json(shape.direction);
          j["inner_cone_deg"] = glm::degrees(shape.inner_cone_radians);
          j["outer_cone_deg"] = glm::degrees(shape.outer_cone_radians);
        } else if constexpr (std::is_same_v<T, DiskLight>) {
          j["type"] = "disk";
          j["position"] = vec_json(shape.position);
          j["normal"] = vec_json(shape.normal);
          j["radius"] = shape.radius;
        } else {
          j["type"] = "quad";
          j["corner"] = vec_json(shape.corner);
          j["edge1"] = vec_json(shape.edge1);
          j["edge2"] = vec_json(shape.edge2);
        }
      },
      light.shape);
  j["color"] = vec_json(light.color);
  j["intensity"] = light.intensity;
  j["attenuation"] = attenuation_name(light.attenuation);
  if (light.range > 0.0f) j["range"] = light.range;
  j["shadow_samples"] = light.shadow_samples;
  j["enabled"] = light.enabled;
  j["cast_shadows"] = light.cast_shadows;
  return j;
}

Json camera_json(const Camera& camera) {
  const Mat4 m = rigid_camera_transform(camera.world_from_camera);
  Json j;
  j["name"] = camera.name;
  j["projection"] = camera.projection == Projection::perspective ? "perspective" : "orthographic";
  j["position"] = vec_json(Vec3(m[3]));
  j["forward"] = vec_json(-Vec3(m[2]));
  j["up"] = vec_json(Vec3(m[1]));
  if (camera.projection == Projection::perspective) {
    j["yfov_deg"] = glm::degrees(camera.yfov_radians);
  } else {
    j["xmag"] = camera.xmag;
    j["ymag"] = camera.ymag;
  }
  if (camera.aspect) j["aspect"] = *camera.aspect;
  j["znear"] = camera.znear;
  return j;
}

Json settings_json(const RenderOptions& o) {
  static constexpr const char* modes[] = {"flat", "gouraud", "phong"};
  static constexpr const char* models[] = {"phong", "blinn-phong"};
  static constexpr const char* normalizations[] = {"classic", "normalized", "three"};
  Json j;
  j["width"] = o.width;
  j["height"] = o.height;
  j["spp"] = o.spp;
  j["filter"] = o.filter == PixelFilter::box ? "box" : "gaussian";
  j["seed"] = o.seed;
  j["shading"] = modes[static_cast<int>(o.shading.mode)];
  j["model"] = models[static_cast<int>(o.shading.model)];
  j["normalization"] = normalizations[static_cast<int>(o.shading.normalization)];
  j["shadows"] = o.shading.shadows;
  if (o.shading.shininess) j["shininess"] = *o.shading.shininess;
  if (o.shading.ao_samples > 0) {
    j["ao_samples"] = o.shading.ao_samples;
    j["ao_distance"] = o.shading.ao_distance;
  }
  return j;
}

std::vector<std::string> names_of_lights(const Scene& scene) {
  std::vector<std::string> names;
  for (const Light& light : scene.lights) names.push_back(light.name);
  return light_layer_names(names);
}

}  // namespace

std::string camera_record(const Camera& camera) { return camera_json(camera).dump(); }

std::string light_record(const Light& light, const std::string& layer) { return light_json(light, layer).dump(); }

std::vector<std::pair<std::string, std::string>> render_metadata(const RenderRecord& record) {
  std::vector<std::pair<std::string, std::string>> metadata = {{"version", std::string(version())},
                                                                {"scene", record.scene_name}};
  if (record.camera) metadata.emplace_back("camera", camera_json(*record.camera).dump());
  if (record.scene) {
    Json lights = Json::array();
    const std::vector<std::string> layers = names_of_lights(*record.scene);
    for (size_t i = 0; i < record.scene->lights.size(); ++i) lights.push_back(light_json(record.scene->lights[i], layers[i]));
    metadata.emplace_back("lights", lights.dump());
  }
  if (record.options) metadata.emplace_back("settings", settings_json(*record.options).dump());
  return metadata;
}

std::string render_sidecar(const RenderRecord& record) {
  Json j;
  j["phongrt_version"] = std::string(version());
  j["scene"] = record.scene_name;
  j["image"] = record.image_path;
  if (record.options) {
    Json aovs = Json::array();
    for (uint32_t a = 0; a < static_cast<uint32_t>(Aov::count_); ++a) {
      if (record.options->aovs.has(static_cast<Aov>(a))) aovs.push_back(std::string(aov_name(static_cast<Aov>(a))));
    }
    j["aovs"] = aovs;
    j["settings"] = settings_json(*record.options);
  }
  j["no_id"] = kNoId;
  if (record.scene) {
    const Scene& scene = *record.scene;
    Json objects = Json::array(), materials = Json::array(), lights = Json::array();
    for (size_t i = 0; i < scene.objects.size(); ++i) objects.push_back({{"id", i}, {"name", scene.objects[i]}});
    for (size_t i = 0; i < scene.materials.size(); ++i) materials.push_back({{"id", i}, {"name", scene.materials[i].name}});
    const std::vector<std::string> layers = names_of_lights(scene);
    for (size_t i = 0; i < scene.lights.size(); ++i) lights.push_back(light_json(scene.lights[i], layers[i]));
    j["objects"] = objects;
    j["materials"] = materials;
    j["lights"] = lights;
  }
  if (record.camera) j["camera"] = camera_json(*record.camera);
  return j.dump(2) + "\n";
}

void write_text_file(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw Error(path, "", "cannot write", ErrorKind::output);
  });
}

std::vector<std::string> write_light_images(const std::string& image_path, const Film& film,
                                            const std::vector<std::string>& layer_names, const OutputOptions& options) {
  if (film.light_diffuse.empty() || film.light_specular.empty() || film.light_visibility.empty()) {
    throw Error(image_path, "", "per-light images need the light.diffuse, light.specular and light.visibility AOVs",
                ErrorKind::output);
  }
  const fs::path base(image_path);
  const std::string ext = image_format_for(image_path) == ImageFormat::exr ? ".png" : base.extension().string();
  const size_t pixels = film.pixel_count();
  std::vector<std::string> written;
  for (size_t l = 0; l < film.light_count; ++l) {
    const std::string layer = l < layer_names.size() ? layer_names[l] : "light" + std::to_string(l);
    Film lit = make_film(film.width, film.height, AovSet{}, 0);
    Film mask = make_film(film.width, film.height, AovSet{}, 0);
    for (size_t p = 0; p < pixels; ++p) {
      lit.beauty[p] = Vec4(film.light_diffuse[l * pixels + p] + film.light_specular[l * pixels + p], 1.0f);
      const float v = film.light_visibility[l * pixels + p];
      mask.beauty[p] = Vec4(v, v, v, 1.0f);
    }
    const fs::path stem = base.parent_path() / base.stem();
    const std::string lit_path = stem.string() + ".light." + layer + ext;
    const std::string mask_path = stem.string() + ".light." + layer + ".shadow" + ext;
    write_image(lit_path, lit, options);
    // The mask holds fractions, not light: stored linearly (visibility 0.5 → 128), no exposure or tone map.
    OutputOptions mask_options;
    mask_options.srgb = false;
    write_image(mask_path, mask, mask_options);
    written.push_back(lit_path);
    written.push_back(mask_path);
  }
  return written;
}

}  // namespace phongrt
