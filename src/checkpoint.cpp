// checkpoint.cpp — input hashing and the checkpoint file format (little-endian, versioned):
// "PHRTCKP1", version, input hash, width, height, tile size, AOV bits, light count, tile states, then
// every allocated film buffer as (byte count, bytes).
#include "phongrt/checkpoint.h"

#include "phongrt/error.h"
#include "phongrt/image_io.h"

#include <atomic>
#include <cstring>
#include <fstream>
#include <type_traits>

namespace phongrt {
namespace {

constexpr char kMagic[8] = {'P', 'H', 'R', 'T', 'C', 'K', 'P', '1'};
constexpr uint32_t kVersion = 1;

// FNV-1a, 64-bit, over explicitly listed fields (never over struct padding).
struct Hasher {
  uint64_t h = 0xcbf29ce484222325ull;
  void bytes(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  }
  template <typename T>
  void add(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&value, sizeof(T));
  }
  template <typename T, typename A>
  void add(const std::vector<T, A>& v) {
    add(v.size());
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  void add(const std::string& s) {
    add(s.size());
    bytes(s.data(), s.size());
  }
  template <typename T>
  void add(const std::optional<T>& o) {
    add(o.has_value());
    if (o) add(*o);
  }
};

void hash_texture_ref(Hasher& h, const TextureRef& r) {
  h.add(r.texture), h.add(r.texcoord), h.add(r.wrap_s), h.add(r.wrap_t), h.add(r.uv_transform);
}

// f(buffer) for each of the film's buffers in file order (for_each_layer's); absent AOVs are empty.
template <typename FilmT, typename F>
void for_each_buffer(FilmT& film, F&& f) {
  for_each_layer(film, [&](auto layer, size_t) { f(film.*layer); });
}

}  // namespace

uint64_t render_input_hash(const Scene& scene, const Camera& camera, const RenderOptions& o) {
  Hasher h;
  for (const Mesh& m : scene.meshes) {
    h.add(m.positions), h.add(m.normals), h.add(m.uvs[0]), h.add(m.uvs[1]), h.add(m.indices), h.add(m.material);
  }
  for (const Instance& i : scene.instances) h.add(i.mesh), h.add(i.object), h.add(i.world_from_object);
  for (const Material& m : scene.materials) {
    h.add(m.base_color), h.add(m.diffuse), h.add(m.specular), h.add(m.specular_tint), h.add(m.ambient);
    h.add(m.shininess), h.add(m.shininess_model), h.add(m.model), h.add(m.emission), h.add(m.alpha);
    h.add(m.alpha_mode), h.add(m.alpha_cutoff), h.add(m.double_sided);
    for (const TextureRef* ref : m.texture_refs()) hash_texture_ref(h, *ref);
    h.add(m.metallic_roughness.metallic), h.add(m.metallic_roughness.roughness), h.add(m.metallic_roughness.dielectric_f0);
  }
  for (const Texture& t : scene.textures) h.add(t.width), h.add(t.height), h.add(t.texels);
  for (const Light& l : scene.lights) {
    h.add(l.shape.index());
    std::visit([&](const auto& shape) { h.add(shape); }, l.shape);
    h.add(l.color), h.add(l.intensity), h.add(l.attenuation), h.add(l.range), h.add(l.shadow_samples);
    h.add(l.enabled), h.add(l.cast_shadows);
  }
  h.add(scene.ambient), h.add(scene.background);
  h.add(camera.projection), h.add(camera.world_from_camera), h.add(camera.yfov_radians), h.add(camera.aspect);
  h.add(camera.xmag), h.add(camera.ymag), h.add(camera.znear), h.add(camera.zfar);
  h.add(o.width), h.add(o.height), h.add(o.spp), h.add(o.filter), h.add(o.gaussian_sigma), h.add(o.seed);
  h.add(o.tile_size), h.add(o.background), h.add(o.aovs.bits);
  const ShadingOptions& s = o.shading;
  h.add(s.mode), h.add(s.model), h.add(s.normalization), h.add(s.shininess), h.add(s.specular);
  h.add(s.ambient_light), h.add(s.shadows), h.add(s.ao_samples), h.add(s.ao_distance);
  return h.h;
}

Checkpoint snapshot_checkpoint(const Film& film, const std::vector<uint8_t>& tile_state, int tile_size,
                               uint64_t input_hash) {
  Checkpoint checkpoint;
  checkpoint.input_hash = input_hash;
  checkpoint.tile_size = tile_size;
  checkpoint.tile_state.resize(tile_state.size());
  for (size_t t = 0; t < tile_state.size(); ++t) {
    checkpoint.tile_state[t] = std::atomic_ref<uint8_t>(const_cast<uint8_t&>(tile_state[t])).load(std::memory_order_acquire);
  }
  checkpoint.film = make_film(film.width, film.height, film.aovs, film.light_count);
  const int tiles_x = (film.width + tile_size - 1) / tile_size;
  const size_t pixels = film.pixel_count();
  for (size_t t = 0; t < tile_state.size(); ++t) {
    if (!checkpoint.tile_state[t]) continue;
    const int x0 = static_cast<int>(t % tiles_x) * tile_size, y0 = static_cast<int>(t / tiles_x) * tile_size;
    const int x1 = std::min(x0 + tile_size, film.width), y1 = std::min(y0 + tile_size, film.height);
    Film& out = checkpoint.film;
    for_each_layer(film, [&](auto layer, size_t planes) {
      const auto& src = film.*layer;
      auto& dst = out.*layer;
      for (size_t l = 0; l < (src.empty() ? 0 : planes); ++l) {
        for (int y = y0; y < y1; ++y) {
          const size_t row = l * pixels + film.index(x0, y);
          std::copy(src.begin() + row, src.begin() + row + (x1 - x0), dst.begin() + row);
        }
      }
    });
  }
  return checkpoint;
}

void write_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
  write_atomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    const auto put = [&](const auto& value) { out.write(reinterpret_cast<const char*>(&value), sizeof(value)); };
    out.write(kMagic, sizeof(kMagic));
    const Film& film = checkpoint.film;
    put(kVersion), put(checkpoint.input_hash), put(int32_t(film.width)), put(int32_t(film.height));
    put(int32_t(checkpoint.tile_size)), put(film.aovs.bits), put(uint32_t(film.light_count));
    put(uint64_t(checkpoint.tile_state.size()));
    out.write(reinterpret_cast<const char*>(checkpoint.tile_state.data()), static_cast<std::streamsize>(checkpoint.tile_state.size()));
    for_each_buffer(film, [&](const auto& buffer) {
      const uint64_t bytes = buffer.size() * sizeof(buffer[0]);
      put(bytes);
      out.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(bytes));
    });
    out.close();
    if (!out) throw Error(path, "", "cannot write the checkpoint", ErrorKind::output);
  });
}

Checkpoint read_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "", "cannot open the checkpoint");
  const auto fail = [&](const std::string& what) -> void { throw Error(path, "", "not a valid checkpoint: " + what); };
  const auto get = [&](auto& value) {
    in.read(reinterpret_cast<char*>(&value), sizeof(value));
    if (!in) fail("truncated");
  };
  char magic[8];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) fail("bad magic number");
  uint32_t version;
  get(version);
  if (version != kVersion) fail("unsupported version " + std::to_string(version));
  Checkpoint checkpoint;
  int32_t width, height, tile_size;
  uint32_t aov_bits, lights;
  uint64_t tiles;
  get(checkpoint.input_hash), get(width), get(height), get(tile_size), get(aov_bits), get(lights), get(tiles);
  RenderOptions check;
  check.width = width;
  check.height = height;
  check.tile_size = tile_size;
  try {
    validate_render_options(check);
  } catch (const Error& e) {
    fail(e.message());
  }
  if (lights > 4096 || aov_bits >= (1u << static_cast<uint32_t>(Aov::count_))) fail("bad header");
  if (tiles != tile_count(check)) fail("tile count does not match the image size");
  checkpoint.tile_size = tile_size;
  checkpoint.tile_state.resize(tiles);
  in.read(reinterpret_cast<char*>(checkpoint.tile_state.data()), static_cast<std::streamsize>(tiles));
  if (!in) fail("truncated");
  for (uint8_t s : checkpoint.tile_state) {
    if (s > 1) fail("bad tile state");
  }
  AovSet aovs;
  aovs.bits = aov_bits;
  checkpoint.film = make_film(width, height, aovs, lights);
  for_each_buffer(checkpoint.film, [&](auto& buffer) {
    uint64_t bytes;
    get(bytes);
    if (bytes != buffer.size() * sizeof(buffer[0])) fail("buffer size does not match the header");
    in.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(bytes));
    if (!in) fail("truncated");
  });
  if (in.peek() != std::char_traits<char>::eof()) fail("trailing bytes");
  return checkpoint;
}

}  // namespace phongrt
