// The glTF loader against values derived by hand (transforms, strides, sparse and normalized data, strip and
// fan winding, texture transforms, material mapping, lights, cameras, instancing), against hostile files (each
// must fail with the file and the JSON path of the fault, or warn and load), and against the real models in
// /work/shared/scenes (triangle counts from their MANIFEST.md, renders free of NaN, model-specific facts).
#include "phongrt/error.h"
#include "phongrt/image_io.h"
#include "phongrt/render.h"
#include "phongrt/scene_gltf.h"
#include "phongrt/surface.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

namespace phongrt {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kData = std::string(PHONGRT_TEST_DATA) + "/gltf/";
const std::string kScenes = PHONGRT_SHARED_SCENES;

constexpr int kFloat = 5126, kUByte = 5121, kUShort = 5123, kUInt = 5125, kByte = 5120, kShort = 5122;

// ---- Building small glTF files in the test ---------------------------------------------------------------------

std::string base64(const std::vector<uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
    out += kAlphabet[n >> 18 & 63];
    out += kAlphabet[n >> 12 & 63];
    out += i + 1 < bytes.size() ? kAlphabet[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

/// A glTF document under construction: one binary buffer and the JSON describing it.
struct GltfBuilder {
  json doc = {{"asset", {{"version", "2.0"}}}};
  std::vector<uint8_t> bin;

  /// Appends raw bytes (4-byte aligned) as a new buffer view; returns its index.
  int view(const void* data, size_t size, int stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (stride) v["byteStride"] = stride;
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
    doc["bufferViews"].push_back(v);
    return static_cast<int>(doc["bufferViews"].size() - 1);
  }
  int accessor(json a) {
    doc["accessors"].push_back(a);
    return static_cast<int>(doc["accessors"].size() - 1);
  }
  /// A tightly packed accessor of `values`.
  template <class T>
  int data(const std::vector<T>& values, int component, const std::string& type, bool normalized = false) {
    const int components = type == "SCALAR" ? 1 : type[3] - '0';
    const int v = view(values.data(), values.size() * sizeof(T));
    return accessor({{"bufferView", v}, {"componentType", component}, {"type", type},
                     {"count", values.size() / components}, {"normalized", normalized}});
  }
  int add(const char* array, json value) {
    doc[array].push_back(value);
    return static_cast<int>(doc[array].size() - 1);
  }
  /// The unit right triangle (0,0,0), (1,0,0), (0,1,0) as a mesh with one primitive.
  int triangle_mesh(json extra = json::object()) {
    const int pos = data(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}, kFloat, "VEC3");
    json primitive = {{"attributes", {{"POSITION", pos}}}};
    primitive.update(extra);
    return add("meshes", {{"primitives", {primitive}}});
  }
  void scene(std::vector<int> roots) {
    doc["scenes"] = json::array({{{"nodes", roots}}});
    doc["scene"] = 0;
  }
  json buffer_entry(const std::string& uri) const {
    json b = {{"byteLength", bin.size()}};
    if (!uri.empty()) b["uri"] = uri;
    return b;
  }
  /// Writes dir/name.gltf with the buffer as a data URI (or as name.bin beside it).
  std::string write(const fs::path& dir, const std::string& name, bool external_bin = false) const {
    json out = doc;
    if (!bin.empty()) {
      if (external_bin) {
        std::ofstream(dir / (name + ".bin"), std::ios::binary).write(reinterpret_cast<const char*>(bin.data()), bin.size());
        out["buffers"] = json::array({buffer_entry(name + ".bin")});
      } else {
        out["buffers"] = json::array({buffer_entry("data:application/octet-stream;base64," + base64(bin))});
      }
    }
    const fs::path path = dir / (name + ".gltf");
    std::ofstream(path) << out.dump(1);
    return path.string();
  }
  /// The bytes of a .glb holding the document and the buffer as its BIN chunk (glTF 2.0 spec §4.4).
  std::vector<uint8_t> glb(const std::string& json_text_override = "") const {
    json out = doc;
    if (!bin.empty()) out["buffers"] = json::array({buffer_entry("")});
    std::string text = json_text_override.empty() ? out.dump() : json_text_override;
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> file;
    const auto u32 = [&](uint32_t v) {
      for (int i = 0; i < 4; ++i) file.push_back(static_cast<uint8_t>(v >> (8 * i)));
    };
    u32(0x46546C67);  // "glTF"
    u32(2);
    u32(static_cast<uint32_t>(12 + 8 + text.size() + (b.empty() ? 0 : 8 + b.size())));
    u32(static_cast<uint32_t>(text.size()));
    u32(0x4E4F534A);
    file.insert(file.end(), text.begin(), text.end());
    if (!b.empty()) {
      u32(static_cast<uint32_t>(b.size()));
      u32(0x004E4942);
      file.insert(file.end(), b.begin(), b.end());
    }
    return file;
  }
};

/// A temporary folder per test, removed afterwards.
class GltfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("phongrt_gltf_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write_bytes(const std::string& name, const std::vector<uint8_t>& bytes) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return path.string();
  }
  Scene load(const GltfBuilder& builder, const LoadOptions& options = {}) const {
    return load_gltf(builder.write(dir_, "model"), options);
  }

  fs::path dir_;
};

/// Expects load_gltf(path) to throw an Error naming `path`, with `location` in its location and `what` in its
/// message.
void expect_error(const std::string& path, const std::string& location, const std::string& what,
                  const LoadOptions& options = {}) {
  try {
    load_gltf(path, options);
    ADD_FAILURE() << path << " loaded, expected an error at " << location;
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(e.location().find(location), std::string::npos) << "location: " << e.location() << "; " << e.what();
    EXPECT_NE(e.message().find(what), std::string::npos) << "message: " << e.message();
  }
}

bool has_warning(const Scene& scene, const std::string& text) {
  for (const std::string& w : scene.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

void expect_vec3_near(Vec3 got, Vec3 want, float tolerance) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], tolerance) << "component " << c;
}

// ---- Geometry and transforms, by hand ---------------------------------------------------------------------------

TEST_F(GltfTest, TrsAndMatrixHierarchyGivesHandComputedWorldPositions) {
  GltfBuilder b;
  const int mesh = b.triangle_mesh();
  // grandparent: matrix translating by (0, 0, 10); parent: T(1,2,3)·R(90° about Y)·S(2); child: T(1,0,0).
  const float h = std::sqrt(0.5f);
  b.add("nodes", {{"name", "grandparent"}, {"children", {1}},
                  {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 10, 1}}});
  b.add("nodes", {{"name", "parent"}, {"children", {2}}, {"translation", {1, 2, 3}},
                  {"rotation", {0, h, 0, h}}, {"scale", {2, 2, 2}}});
  b.add("nodes", {{"name", "child"}, {"mesh", mesh}, {"translation", {1, 0, 0}}});
  b.scene({0});
  const Scene scene = load(b);
  ASSERT_EQ(scene.instances.size(), 1u);
  ASSERT_EQ(scene.objects, std::vector<std::string>{"child"});
  const Instance& instance = scene.instances[0];
  const Mesh& m = scene.meshes[instance.mesh];
  // p → p + (1,0,0) → ×2 → R_y(90°): (x,y,z) → (z, y, −x) → + (1,2,3) → + (0,0,10).
  const Vec3 expected[3] = {{1, 2, 11}, {1, 2, 9}, {1, 4, 11}};
  for (int i = 0; i < 3; ++i) expect_vec3_near(transform_point(instance.world_from_object, m.positions[i]), expected[i], 1e-5f);
  EXPECT_FALSE(instance.flips_winding);
  EXPECT_TRUE(m.normals.empty());  // no NORMAL: flat face normals, as the spec requires
}

TEST_F(GltfTest, InterleavedAttributesFollowByteStride) {
  GltfBuilder b;
  // Three vertices of 5 floats each (x, y, z, u, v): stride 20.
  const std::vector<float> interleaved = {0, 0, 0, 0.1f, 0.2f, 1, 0, 0, 0.3f, 0.4f, 0, 1, 0, 0.5f, 0.6f};
  const int v = b.view(interleaved.data(), interleaved.size() * 4, 20);
  const int pos = b.accessor({{"bufferView", v}, {"componentType", kFloat}, {"count", 3}, {"type", "VEC3"}});
  const int uv = b.accessor({{"bufferView", v}, {"byteOffset", 12}, {"componentType", kFloat}, {"count", 3}, {"type", "VEC2"}});
  const int mesh = b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}}}}}}});
  b.add("nodes", {{"mesh", mesh}});
  b.scene({0});
  const Mesh m = load(b).meshes.at(0);
  ASSERT_EQ(m.positions.size(), 3u);
  expect_vec3_near(m.positions[1], Vec3(1, 0, 0), 0.0f);
  expect_vec3_near(m.positions[2], Vec3(0, 1, 0), 0.0f);
  ASSERT_EQ(m.uvs[0].size(), 3u);
  EXPECT_EQ(m.uvs[0][0], Vec2(0.1f, 0.2f));
  EXPECT_EQ(m.uvs[0][2], Vec2(0.5f, 0.6f));
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2}));  // non-indexed: vertices in order
}

TEST_F(GltfTest, SparseAccessorsReplaceTheNamedElements) {
  GltfBuilder b;
  const std::vector<float> base = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 2, 0, 3, 3, 0};
  const int base_view = b.view(base.data(), base.size() * 4);
  const std::vector<uint16_t> which = {1, 4};
  const std::vector<float> values = {5, 5, 5, 7, 7, 7};
  const int index_view = b.view(which.data(), which.size() * 2);
  const int value_view = b.view(values.data(), values.size() * 4);
  const json sparse = {{"count", 2},
                       {"indices", {{"bufferView", index_view}, {"componentType", kUShort}}},
                       {"values", {{"bufferView", value_view}}}};
  const int pos = b.accessor({{"bufferView", base_view}, {"componentType", kFloat}, {"count", 6}, {"type", "VEC3"}, {"sparse", sparse}});
  // The same substitution without a bufferView: the base is all zeros.
  const int zero_based = b.accessor({{"componentType", kFloat}, {"count", 6}, {"type", "VEC3"}, {"sparse", sparse}});
  const int mesh = b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", pos}, {"NORMAL", zero_based}}}}}}});
  b.add("nodes", {{"mesh", mesh}});
  b.scene({0});
  const Mesh m = load(b).meshes.at(0);
  ASSERT_EQ(m.positions.size(), 6u);
  expect_vec3_near(m.positions[0], Vec3(0, 0, 0), 0.0f);
  expect_vec3_near(m.positions[1], Vec3(5, 5, 5), 0.0f);
  expect_vec3_near(m.positions[3], Vec3(1, 1, 0), 0.0f);
  expect_vec3_near(m.positions[4], Vec3(7, 7, 7), 0.0f);
  ASSERT_EQ(m.normals.size(), 6u);
  expect_vec3_near(m.normals[0], Vec3(0), 0.0f);
  expect_vec3_near(m.normals[1], Vec3(5, 5, 5), 0.0f);
  expect_vec3_near(m.normals[4], Vec3(7, 7, 7), 0.0f);
}

TEST_F(GltfTest, NormalizedAndQuantizedAttributesUseTheSpecFormulas) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"KHR_mesh_quantization"};
  b.doc["extensionsRequired"] = {"KHR_mesh_quantization"};
  // KHR_mesh_quantization: normalized i16 positions, c/32767 with −32768 clamped to −1 ...
  const int pos = b.data(std::vector<int16_t>{32767, -32768, 0, 0, 16384, 0, -16384, 0, 32767}, kShort, "VEC3", true);
  // ... normalized i8 normals, max(c/127, −1) ...
  const int nrm = b.data(std::vector<int8_t>{127, 0, 0, 0, -128, 0, 0, 0, -127}, kByte, "VEC3", true);
  // ... normalized u8 and u16 texcoords, c/255 and c/65535.
  const int uv0 = b.data(std::vector<uint8_t>{0, 255, 51, 102, 255, 0}, kUByte, "VEC2", true);
  const int uv1 = b.data(std::vector<uint16_t>{65535, 0, 13107, 32768, 0, 65535}, kUShort, "VEC2", true);
  const int mesh = b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv0}, {"TEXCOORD_1", uv1}}}}}}});
  // Non-normalized u16 positions are plain integers.
  const int raw = b.data(std::vector<uint16_t>{1, 2, 3, 4, 5, 6, 7, 8, 9}, kUShort, "VEC3", false);
  const int mesh2 = b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", raw}}}}}}});
  b.add("nodes", {{"mesh", mesh}});
  b.add("nodes", {{"mesh", mesh2}});
  b.scene({0, 1});
  const Scene scene = load(b);
  ASSERT_TRUE(scene.warnings.empty()) << scene.warnings[0];
  const Mesh& m = scene.meshes.at(0);
  expect_vec3_near(m.positions[0], Vec3(1, -1, 0), 1e-7f);
  expect_vec3_near(m.positions[1], Vec3(0, 16384 / 32767.0f, 0), 1e-7f);
  expect_vec3_near(m.positions[2], Vec3(-16384 / 32767.0f, 0, 1), 1e-7f);
  expect_vec3_near(m.normals[0], Vec3(1, 0, 0), 1e-7f);
  expect_vec3_near(m.normals[1], Vec3(0, -1, 0), 1e-7f);
  expect_vec3_near(m.normals[2], Vec3(0, 0, -1), 1e-7f);
  EXPECT_NEAR(m.uvs[0][0].x, 0.0f, 1e-7f);
  EXPECT_NEAR(m.uvs[0][0].y, 1.0f, 1e-7f);
  EXPECT_NEAR(m.uvs[0][1].x, 0.2f, 1e-7f);
  EXPECT_NEAR(m.uvs[0][1].y, 0.4f, 1e-7f);
  EXPECT_NEAR(m.uvs[1][0].x, 1.0f, 1e-7f);
  EXPECT_NEAR(m.uvs[1][1].x, 0.2f, 1e-7f);
  EXPECT_NEAR(m.uvs[1][1].y, 32768 / 65535.0f, 1e-7f);
  expect_vec3_near(scene.meshes.at(1).positions[2], Vec3(7, 8, 9), 0.0f);
}

TEST_F(GltfTest, StripsAndFansBecomeTrianglesWithOneWinding) {
  GltfBuilder b;
  // Strip vertices zig-zag up the plane z = 0; fan vertices circle v0 counter-clockwise (seen from +Z).
  const int strip_pos = b.data(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 2, 0}, kFloat, "VEC3");
  const int strip_idx = b.data(std::vector<uint32_t>{0, 1, 2, 3, 4}, kUInt, "SCALAR");
  const int fan_pos = b.data(std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0}, kFloat, "VEC3");
  const int mesh = b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", strip_pos}}}, {"indices", strip_idx}, {"mode", 5}},
                                                    {{"attributes", {{"POSITION", fan_pos}}}, {"mode", 6}}}}});
  b.add("nodes", {{"mesh", mesh}});
  b.scene({0});
  const Scene scene = load(b);
  ASSERT_EQ(scene.meshes.size(), 2u);
  // glTF 2.0 §3.7.2.1: strip p_i = {v_i, v_{i+1+i%2}, v_{i+2−i%2}}; fan p_i = {v_{i+1}, v_{i+2}, v_0}.
  EXPECT_EQ(scene.meshes[0].indices, (std::vector<uint32_t>{0, 1, 2, 1, 3, 2, 2, 3, 4}));
  EXPECT_EQ(scene.meshes[1].indices, (std::vector<uint32_t>{1, 2, 0, 2, 3, 0, 3, 4, 0}));
  for (const Mesh& m : scene.meshes) {
    for (size_t t = 0; t < m.triangle_count(); ++t) {
      const Vec3 a = m.positions[m.indices[3 * t]], b1 = m.positions[m.indices[3 * t + 1]], c = m.positions[m.indices[3 * t + 2]];
      EXPECT_GT(glm::cross(b1 - a, c - a).z, 0.0f) << m.name << " triangle " << t << " is clockwise";
    }
  }
  EXPECT_EQ(triangle_count(scene), 6u);
}

TEST_F(GltfTest, MeshUsedByThreeNodesIsStoredOnce) {
  GltfBuilder b;
  const int mesh = b.triangle_mesh();
  b.doc["meshes"][mesh]["name"] = "tri";
  for (int i = 0; i < 3; ++i) b.add("nodes", {{"mesh", mesh}, {"translation", {2.0 * i, 0, 0}}});
  b.doc["nodes"][0]["name"] = "first";
  b.scene({0, 1, 2});
  const Scene scene = load(b);
  EXPECT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.instances.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(scene.instances[i].mesh, 0u);
    EXPECT_EQ(scene.instances[i].world_from_object[3].x, 2.0f * i);
  }
  // Object names: the node's name, else the mesh's.
  EXPECT_EQ(scene.objects, (std::vector<std::string>{"first", "tri", "tri"}));
  EXPECT_EQ(triangle_count(scene), 3u);
}

TEST_F(GltfTest, GpuInstancingAddsInstancesInTheNodesSpace) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  const int mesh = b.triangle_mesh();
  const int t = b.data(std::vector<float>{0, 0, 0, 10, 0, 0, 0, 10, 0}, kFloat, "VEC3");
  const int s = b.data(std::vector<float>{1, 1, 1, 2, 2, 2, 1, 1, 1}, kFloat, "VEC3");
  b.add("nodes", {{"mesh", mesh}, {"translation", {0, 0, 5}},
                  {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", t}, {"SCALE", s}}}}}}}});
  b.scene({0});
  const Scene scene = load(b);
  ASSERT_TRUE(scene.warnings.empty()) << scene.warnings[0];
  EXPECT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.instances.size(), 3u);
  // world = node · T_i · S_i: vertex (1,0,0) of instance 1 lands at (0,0,5) + (10,0,0) + 2·(1,0,0).
  expect_vec3_near(transform_point(scene.instances[0].world_from_object, Vec3(0)), Vec3(0, 0, 5), 1e-6f);
  expect_vec3_near(transform_point(scene.instances[1].world_from_object, Vec3(1, 0, 0)), Vec3(12, 0, 5), 1e-6f);
  expect_vec3_near(transform_point(scene.instances[2].world_from_object, Vec3(0)), Vec3(0, 10, 5), 1e-6f);
}

TEST_F(GltfTest, NegativeScaleFlipsTheWinding) {
  GltfBuilder b;
  const int mesh = b.triangle_mesh();
  b.add("nodes", {{"mesh", mesh}, {"scale", {1, 1, -1}}});
  b.scene({0});
  const Scene scene = load(b);
  ASSERT_EQ(scene.instances.size(), 1u);
  EXPECT_TRUE(scene.instances[0].flips_winding);  // det = −1
}

// ---- Materials and textures ---------------------------------------------------------------------------------------

TEST_F(GltfTest, MetallicRoughnessMapsOntoPhongParameters) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"KHR_materials_specular", "KHR_materials_emissive_strength"};
  b.add("materials", {{"name", "m"},
                      {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.4, 0.2, 0.5}}, {"metallicFactor", 0.25}, {"roughnessFactor", 0.5}}},
                      {"emissiveFactor", {1, 0.5, 0}},
                      {"alphaMode", "MASK"},
                      {"alphaCutoff", 0.3},
                      {"doubleSided", true},
                      {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4}}},
                                      {"KHR_materials_specular", {{"specularFactor", 0.5}, {"specularColorFactor", {1, 0.5, 30}}}}}}});
  b.add("materials", {{"pbrMetallicRoughness", {{"metallicFactor", 0}, {"roughnessFactor", 1}}}});
  b.add("materials", {{"pbrMetallicRoughness", {{"metallicFactor", 0}, {"roughnessFactor", 0}}}, {"alphaMode", "BLEND"}});
  for (int i = 0; i < 3; ++i) b.add("nodes", {{"mesh", b.triangle_mesh({{"material", i}})}});
  b.add("nodes", {{"mesh", b.triangle_mesh()}});  // no material: the spec's default
  b.scene({0, 1, 2, 3});
  const Scene scene = load(b);
  ASSERT_EQ(scene.materials.size(), 4u);

  const Material& m = scene.materials[0];
  EXPECT_EQ(m.name, "m");
  expect_vec3_near(m.base_color, Color(0.8f, 0.4f, 0.2f), 1e-7f);
  expect_vec3_near(m.diffuse, Color(0.6f, 0.3f, 0.15f), 1e-6f);         // base·(1 − 0.25)
  expect_vec3_near(m.specular_tint, Color(0.2f, 0.1f, 0.05f), 1e-6f);   // base·0.25
  // KHR_materials_specular: 0.5·min(0.04·(1, 0.5, 30), 1) = (0.02, 0.01, 0.5), times (1 − metallic).
  expect_vec3_near(m.specular, Color(0.015f, 0.0075f, 0.375f), 1e-6f);
  // α = 0.5² = 0.25, n = 2/α² − 2 = 2/0.0625 − 2 = 30.
  EXPECT_NEAR(m.shininess, 30.0f, 1e-4f);
  EXPECT_EQ(m.shininess_model, ReflectionModel::blinn_phong);
  expect_vec3_near(m.emission, Color(4, 2, 0), 1e-6f);  // emissiveFactor × emissiveStrength
  EXPECT_FLOAT_EQ(m.alpha, 0.5f);
  EXPECT_EQ(m.alpha_mode, AlphaMode::mask);
  EXPECT_FLOAT_EQ(m.alpha_cutoff, 0.3f);
  EXPECT_TRUE(m.double_sided);
  EXPECT_FALSE(m.base_color_texture.valid());
  EXPECT_FALSE(m.emission_texture.valid());

  // Dielectric default: ks = 0.04; roughness 1 → n = 0, clamped to 1; roughness 0 → the 8192 ceiling.
  expect_vec3_near(scene.materials[1].specular, Color(0.04f), 1e-7f);
  expect_vec3_near(scene.materials[1].diffuse, Color(1.0f), 0.0f);
  EXPECT_EQ(scene.materials[1].shininess, 1.0f);
  EXPECT_EQ(scene.materials[2].shininess, 8192.0f);
  EXPECT_EQ(scene.materials[2].alpha_mode, AlphaMode::blend);
  EXPECT_TRUE(has_warning(scene, "BLEND is rendered opaque"));
  EXPECT_EQ(std::count_if(scene.warnings.begin(), scene.warnings.end(),
                          [](const std::string& w) { return w.find("BLEND") != std::string::npos; }), 1);
  // The spec's default material: base colour 1, metallic 1, roughness 1 → all specular, no diffuse.
  const Material& d = scene.materials[3];
  EXPECT_EQ(d.name, "default");
  expect_vec3_near(d.diffuse, Color(0.0f), 0.0f);
  expect_vec3_near(d.specular, Color(0.0f), 0.0f);
  expect_vec3_near(d.specular_tint, Color(1.0f), 0.0f);
}

/// A PNG of w × h texels with a distinct colour per texel, for texture tests.
std::vector<uint8_t> small_png(const fs::path& dir) {
  Film film = make_film(2, 2, AovSet{}, 0);
  film.beauty = {Vec4(1, 0, 0, 1), Vec4(0, 1, 0, 1), Vec4(0, 0, 1, 1), Vec4(1, 1, 1, 1)};
  const fs::path path = dir / "texture.png";
  write_image(path.string(), film);
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {});
}

TEST_F(GltfTest, SamplerMagFilterNearestSamplesTheNearestTexel) {
  // glTF samplers: magFilter 9728 is NEAREST, 9729 LINEAR (the GL enums).
  for (const int mag : {9728, 9729}) {
    GltfBuilder b;
    small_png(dir_);
    b.add("images", {{"uri", "texture.png"}});
    b.add("samplers", {{"magFilter", mag}, {"minFilter", 9728}});
    b.add("textures", {{"source", 0}, {"sampler", 0}});
    b.add("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}});
    b.add("nodes", {{"mesh", b.triangle_mesh({{"material", 0}})}});
    b.scene({0});
    const Scene scene = load(b);
    const TextureRef& ref = scene.materials.at(0).base_color_texture;
    ASSERT_TRUE(ref.valid());
    EXPECT_EQ(ref.filter, mag == 9728 ? TextureFilter::nearest : TextureFilter::linear) << mag;
  }
}

TEST_F(GltfTest, TextureTransformComposesOffsetRotationScale) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"KHR_texture_transform"};
  const std::vector<uint8_t> png = small_png(dir_);
  b.add("images", {{"uri", "texture.png"}});
  b.add("samplers", {{"wrapS", 33071}, {"wrapT", 33648}});
  b.add("textures", {{"source", 0}, {"sampler", 0}});
  const double quarter_turn = kPi / 2;
  b.add("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}, {"extensions",
      {{"KHR_texture_transform", {{"offset", {0.25, 0.5}}, {"rotation", quarter_turn}, {"scale", {2, 3}}, {"texCoord", 1}}}}}}}}},
      {"emissiveTexture", {{"index", 0}}}, {"emissiveFactor", {1, 1, 1}}});
  const int mesh = b.triangle_mesh({{"material", 0}});
  b.doc["meshes"][mesh]["primitives"][0]["attributes"]["TEXCOORD_1"] = b.data(std::vector<float>{0, 0, 1, 0, 0, 1}, kFloat, "VEC2");
  b.add("nodes", {{"mesh", mesh}});
  b.scene({0});
  const Scene scene = load(b);
  ASSERT_TRUE(scene.warnings.empty()) << scene.warnings[0];
  ASSERT_EQ(scene.textures.size(), 1u);  // one image, decoded once for both uses
  const TextureRef& ref = scene.materials.at(0).base_color_texture;
  ASSERT_TRUE(ref.valid());
  EXPECT_EQ(ref.texcoord, 1);  // the extension's texCoord overrides the textureInfo's
  EXPECT_EQ(ref.wrap_s, WrapMode::clamp_to_edge);
  EXPECT_EQ(ref.wrap_t, WrapMode::mirrored_repeat);
  EXPECT_EQ(ref.filter, TextureFilter::linear);  // the sampler names no magFilter
  // T·R·S with a quarter turn: S(u, v) = (2u, 3v); R(x, y) = (cos·x + sin·y, −sin·x + cos·y) = (3v, −2u);
  // T adds (0.25, 0.5): uv' = (3v + 0.25, 0.5 − 2u).
  const auto apply = [&](Vec2 p) { return Vec2(ref.uv_transform * Vec3(p, 1.0f)); };
  const Vec2 a = apply(Vec2(1, 0)), c = apply(Vec2(0, 1)), o = apply(Vec2(0, 0));
  EXPECT_NEAR(a.x, 0.25f, 1e-6f);
  EXPECT_NEAR(a.y, -1.5f, 1e-6f);
  EXPECT_NEAR(c.x, 3.25f, 1e-6f);
  EXPECT_NEAR(c.y, 0.5f, 1e-6f);
  EXPECT_NEAR(o.x, 0.25f, 1e-6f);
  EXPECT_NEAR(o.y, 0.5f, 1e-6f);
  // The emissive use of the same texture has no transform: identity matrix, TEXCOORD_0.
  const TextureRef& emissive = scene.materials[0].emission_texture;
  ASSERT_TRUE(emissive.valid());
  EXPECT_EQ(emissive.texcoord, 0);
  EXPECT_EQ(emissive.uv_transform, Mat3(1.0f));
  // sRGB-decoded texels, row 0 at the top: texel (1, 0) is the stored green.
  const Texture& t = scene.textures[0];
  ASSERT_EQ(t.width, 2);
  EXPECT_NEAR(t.texels[1].g, 1.0f, 1e-6f);
  EXPECT_NEAR(t.texels[1].r, 0.0f, 1e-6f);
}

TEST_F(GltfTest, TextureOnAThirdUvSetWarnsAndIsDropped) {
  GltfBuilder b;
  small_png(dir_);
  b.add("images", {{"uri", "texture.png"}});
  b.add("textures", {{"source", 0}});
  b.add("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}, {"texCoord", 2}}}}}});
  b.add("nodes", {{"mesh", b.triangle_mesh({{"material", 0}})}});
  b.scene({0});
  const Scene scene = load(b);
  EXPECT_FALSE(scene.materials.at(0).base_color_texture.valid());
  EXPECT_TRUE(has_warning(scene, "TEXCOORD_2 is not supported"));
}

TEST_F(GltfTest, NormalAndOcclusionMapsWarnThatTheyAreNotRead) {
  GltfBuilder b;
  small_png(dir_);
  b.add("images", {{"uri", "texture.png"}});
  b.add("textures", {{"source", 0}});
  b.add("materials", {{"normalTexture", {{"index", 0}}}, {"occlusionTexture", {{"index", 0}}}});
  b.add("materials", json::object());
  b.add("nodes", {{"mesh", b.triangle_mesh({{"material", 0}})}});
  b.scene({0});
  const Scene scene = load(b);
  EXPECT_TRUE(has_warning(scene, "materials[0].normalTexture: normal maps are not supported"));
  EXPECT_TRUE(has_warning(scene, "materials[0].occlusionTexture: occlusion maps are not supported"));
  EXPECT_EQ(scene.warnings.size(), 2u);  // nothing about the material without maps
}

TEST_F(GltfTest, MaterialsWithoutTexturesCarryNone) {
  GltfBuilder b;
  b.add("materials", {{"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 1}}}}});
  b.add("nodes", {{"mesh", b.triangle_mesh({{"material", 0}})}});
  b.scene({0});
  const Scene scene = load(b);
  EXPECT_TRUE(scene.textures.empty());
  EXPECT_FALSE(scene.materials.at(0).base_color_texture.valid());
  EXPECT_FALSE(scene.materials.at(0).emission_texture.valid());
}

// ---- Lights and cameras -----------------------------------------------------------------------------------------

TEST_F(GltfTest, PunctualLightsTakeTheirNodesPlaceAndDirection) {
  GltfBuilder b;
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"name", "key"}, {"type", "spot"}, {"color", {1, 0.5, 0.25}}, {"intensity", 5}, {"range", 7},
       {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.6}}}},
      {{"type", "directional"}, {"intensity", 3}},
      {{"type", "point"}}};
  // Spot: at (1,2,3), turned 45° about X: −Z → (0, sin 45°, −cos 45°).
  const double s = std::sin(kPi / 8), c = std::cos(kPi / 8);
  b.add("nodes", {{"translation", {1, 2, 3}}, {"rotation", {s, 0, 0, c}},
                  {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  // Directional under a parent scaled by 3: turned 90° about Y, −Z → (−1, 0, 0), still unit length.
  const double h = std::sqrt(0.5);
  b.add("nodes", {{"scale", {3, 3, 3}}, {"children", {2}}});
  b.add("nodes", {{"rotation", {0, h, 0, h}}, {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});
  b.add("nodes", {{"translation", {0, 4, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
  b.scene({0, 1, 3});
  const Scene scene = load(b);
  ASSERT_EQ(scene.lights.size(), 3u);

  const Light& spot = scene.lights[0];
  EXPECT_EQ(spot.name, "key");
  EXPECT_EQ(spot.attenuation, Attenuation::gltf);
  EXPECT_FLOAT_EQ(spot.range, 7.0f);
  EXPECT_FLOAT_EQ(spot.intensity, 5.0f);
  expect_vec3_near(spot.color, Color(1, 0.5f, 0.25f), 1e-7f);
  const auto& cone = std::get<SpotLight>(spot.shape);
  expect_vec3_near(cone.position, Vec3(1, 2, 3), 1e-6f);
  expect_vec3_near(cone.direction, Vec3(0, std::sqrt(0.5f), -std::sqrt(0.5f)), 1e-6f);
  EXPECT_FLOAT_EQ(cone.inner_cone_radians, 0.2f);
  EXPECT_FLOAT_EQ(cone.outer_cone_radians, 0.6f);
  EXPECT_EQ(cone.falloff, SpotFalloff::gltf);

  const Light& sun = scene.lights[1];
  EXPECT_EQ(sun.name, "light1");  // unnamed: "light<i>"
  expect_vec3_near(std::get<DirectionalLight>(sun.shape).direction, Vec3(-1, 0, 0), 1e-6f);
  EXPECT_FLOAT_EQ(sun.intensity, 3.0f);

  const Light& point = scene.lights[2];
  expect_vec3_near(std::get<PointLight>(point.shape).position, Vec3(0, 4, 0), 0.0f);
  EXPECT_FLOAT_EQ(point.range, 0.0f);  // no range: no window
  expect_vec3_near(point.color, Color(1.0f), 0.0f);
}

TEST_F(GltfTest, CamerasKeepTheirProjectionAndLoseTheirScale) {
  GltfBuilder b;
  b.add("cameras", {{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"aspectRatio", 2.0}, {"znear", 0.1}, {"zfar", 100}}}});
  b.add("cameras", {{"name", "top"}, {"type", "orthographic"}, {"orthographic", {{"xmag", 3}, {"ymag", 2}, {"znear", 0.5}, {"zfar", 50}}}});
  b.add("cameras", {{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.01}}}});
  b.add("nodes", {{"scale", {2, 2, 2}}, {"children", {1}}});
  b.add("nodes", {{"name", "eye"}, {"camera", 0}, {"translation", {0, 0, 5}}});
  b.add("nodes", {{"camera", 1}, {"translation", {0, 10, 0}}});
  b.add("nodes", {{"camera", 2}});
  b.scene({0, 2, 3});
  const Scene scene = load(b);
  ASSERT_EQ(scene.cameras.size(), 3u);
  const Camera& eye = scene.cameras[0];
  EXPECT_EQ(eye.name, "eye");  // unnamed camera: its node's name
  EXPECT_EQ(eye.projection, Projection::perspective);
  EXPECT_FLOAT_EQ(eye.yfov_radians, 0.5f);
  ASSERT_TRUE(eye.aspect.has_value());
  EXPECT_FLOAT_EQ(*eye.aspect, 2.0f);
  EXPECT_FLOAT_EQ(eye.znear, 0.1f);
  EXPECT_FLOAT_EQ(eye.zfar, 100.0f);
  // Placed by the world transform (parent scale 2 moves it to z = 10), with the scale removed.
  expect_vec3_near(Vec3(eye.world_from_camera[3]), Vec3(0, 0, 10), 1e-6f);
  for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(glm::length(Vec3(eye.world_from_camera[axis])), 1.0f, 1e-6f);
  const Camera& top = scene.cameras[1];
  EXPECT_EQ(top.name, "top");
  EXPECT_EQ(top.projection, Projection::orthographic);
  EXPECT_FLOAT_EQ(top.xmag, 3.0f);
  EXPECT_FLOAT_EQ(top.ymag, 2.0f);
  EXPECT_FLOAT_EQ(top.znear, 0.5f);
  EXPECT_FLOAT_EQ(top.zfar, 50.0f);
  EXPECT_FALSE(scene.cameras[2].aspect.has_value());  // no aspectRatio: the image's
  EXPECT_EQ(scene.cameras[2].zfar, kInfinity);         // no zfar: infinite
  EXPECT_EQ(scene.cameras[2].name, "camera2");
}

TEST_F(GltfTest, SceneWithoutLightsKeepsLightsEmptyAndAmbientDefault) {
  GltfBuilder b;
  b.add("nodes", {{"mesh", b.triangle_mesh()}});
  b.scene({0});
  const Scene scene = load(b);
  EXPECT_TRUE(scene.lights.empty());
  expect_vec3_near(scene.ambient, Color(0.1f), 0.0f);
  EXPECT_TRUE(scene.warnings.empty());
}

TEST_F(GltfTest, ZeroScaleHidesTheMeshAndEmptyScenesWarn) {
  GltfBuilder b;
  b.add("nodes", {{"mesh", b.triangle_mesh()}, {"scale", {1, 0, 1}}});
  b.scene({0});
  const Scene scene = load(b);
  EXPECT_TRUE(scene.instances.empty());  // a singular transform has no normal matrix: not placed
  EXPECT_TRUE(has_warning(scene, "nodes[0]: a transform with zero scale hides its mesh"));
  EXPECT_TRUE(has_warning(scene, "nothing to render"));
}

TEST_F(GltfTest, SceneOptionPicksAnotherScene) {
  GltfBuilder b;
  const int mesh = b.triangle_mesh();
  b.add("nodes", {{"mesh", mesh}});
  b.add("nodes", {{"mesh", mesh}});
  b.add("nodes", {{"mesh", mesh}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}, {{"nodes", {1, 2}}}});
  b.doc["scene"] = 0;
  const std::string path = b.write(dir_, "scenes");
  EXPECT_EQ(load_gltf(path).instances.size(), 1u);
  LoadOptions options;
  options.gltf_scene = 1;
  EXPECT_EQ(load_gltf(path, options).instances.size(), 2u);
  options.gltf_scene = 2;
  expect_error(path, "scenes", "scene 2 requested", options);
}

TEST_F(GltfTest, ExternalBufferAndGlbLoadTheSameTriangle) {
  GltfBuilder b;
  b.add("nodes", {{"mesh", b.triangle_mesh({{"indices", 1}})}});
  b.data(std::vector<uint16_t>{0, 1, 2}, kUShort, "SCALAR");
  b.scene({0});
  const Scene external = load_gltf(b.write(dir_, "ext", true));
  const Scene binary = load_gltf(write_bytes("model.glb", b.glb()));
  for (const Scene* s : {&external, &binary}) {
    ASSERT_EQ(s->meshes.size(), 1u);
    EXPECT_EQ(s->meshes[0].indices, (std::vector<uint32_t>{0, 1, 2}));
    expect_vec3_near(s->meshes[0].positions[2], Vec3(0, 1, 0), 0.0f);
    EXPECT_TRUE(s->warnings.empty());
  }
  // A .bin longer than byteLength: the extra bytes are ignored, with a warning.
  std::ofstream(dir_ / "ext.bin", std::ios::binary | std::ios::app) << "padding!";
  const Scene padded = load_gltf((dir_ / "ext.gltf").string());
  EXPECT_EQ(padded.meshes.at(0).indices, (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_TRUE(has_warning(padded, "more than byteLength"));
}

// ---- Hostile files: an Error naming the file and the faulty element, never a crash --------------------------------

TEST(GltfHostile, IndexOutOfRange) {
  expect_error(kData + "index_out_of_range.gltf", "meshes[0].primitives[0].indices", "index 5 at position 2 is out of range");
}

TEST(GltfHostile, TruncatedBin) {
  expect_error(kData + "truncated_bin.gltf", "buffers[0]", "truncated");
}

TEST(GltfHostile, MissingBin) {
  expect_error(kData + "missing_bin.gltf", "buffers[0].uri", "'does_not_exist.bin' not found");
}

TEST(GltfHostile, NonFinitePosition) {
  expect_error(kData + "nan_position.gltf", "meshes[0].primitives[0].attributes.POSITION", "vertex 1 of accessors[0] is not finite");
}

TEST(GltfHostile, NodeCycle) {
  expect_error(kData + "node_cycle.gltf", "nodes[", "cycle");
}

TEST(GltfHostile, NodeWithTwoParents) {
  expect_error(kData + "two_parents.gltf", "nodes[1].children[0]", "already has parent node 0");
}

TEST(GltfHostile, SceneRootThatIsAChild) {
  expect_error(kData + "not_a_root.gltf", "scenes[0].nodes[0]", "is not a root");
}

TEST(GltfHostile, AccessorClaimingBillionsOfElements) {
  expect_error(kData + "huge_count.gltf", "accessors[0]", "count 3000000000");
}

TEST(GltfHostile, UriOutsideTheFolderIsRefusedUnlessAllowed) {
  expect_error(kData + "uri_dotdot.gltf", "buffers[0].uri", "outside the scene's folder");
  expect_error(kData + "uri_dotdot_encoded.gltf", "buffers[0].uri", "outside the scene's folder");
  expect_error(kData + "uri_absolute.gltf", "buffers[0].uri", "absolute path");
  LoadOptions allow;
  allow.allow_outside_paths = true;
  EXPECT_EQ(triangle_count(load_gltf(kData + "uri_dotdot.gltf", allow)), 1u);  // ../gltf/triangle.bin exists
}

TEST(GltfHostile, DataUriOfAbsurdSize) {
  expect_error(kData + "data_uri_size.gltf", "buffers[0].uri", "data URI holds 40 bytes, but byteLength says 1000000000000");
}

TEST(GltfHostile, JsonBombIsRefusedBeforeParsing) {
  expect_error(kData + "deep_nesting.gltf", "line 2", "nests deeper than 64 levels");
}

TEST(GltfHostile, RequiredExtensionIsAnErrorUnlessIgnored) {
  const std::string path = kData + "required_extension.gltf";
  expect_error(path, "extensionsRequired[0]", "KHR_draco_mesh_compression");
  LoadOptions ignore;
  ignore.ignore_required_extensions = true;
  const Scene scene = load_gltf(path, ignore);
  EXPECT_EQ(triangle_count(scene), 1u);
  // One warning per unsupported extension: draco (required, ignored) and sheen (used); lights are supported.
  EXPECT_EQ(scene.warnings.size(), 2u);
  EXPECT_TRUE(has_warning(scene, "KHR_draco_mesh_compression"));
  EXPECT_TRUE(has_warning(scene, "KHR_materials_sheen"));
}

TEST(GltfHostile, UnsupportedUsedExtensionsWarnOnceEach) {
  const Scene scene = load_gltf(kData + "used_extension.gltf");
  ASSERT_EQ(scene.warnings.size(), 2u);
  EXPECT_TRUE(has_warning(scene, "extensionsUsed[0]: extension KHR_materials_sheen is not supported"));
  EXPECT_TRUE(has_warning(scene, "extensionsUsed[1]: extension KHR_materials_clearcoat is not supported"));
}

TEST(GltfHostile, StrideSmallerThanTheElement) {
  expect_error(kData + "stride_too_small.gltf", "accessors[0]", "byteStride 8 of bufferViews[0] is smaller than the 12-byte element");
}

TEST(GltfHostile, BufferViewPastItsBuffer) {
  expect_error(kData + "view_past_buffer.gltf", "bufferViews[1]", "run past the end of buffers[0]");
}

TEST(GltfHostile, SparseIndexOutOfRange) {
  expect_error(kData + "sparse_index_out_of_range.gltf", "accessors[0].sparse.indices", "names element 7 of only 3");
}

TEST(GltfHostile, MissingTextureWarnsAndLoadsWithoutIt) {
  const Scene scene = load_gltf(kData + "missing_texture.gltf");
  EXPECT_EQ(triangle_count(scene), 1u);
  EXPECT_TRUE(scene.textures.empty());
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_FALSE(scene.materials[0].base_color_texture.valid());
  expect_vec3_near(scene.materials[0].base_color, Color(0.5f, 0.25f, 1.0f), 0.0f);  // the factor stays
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_TRUE(has_warning(scene, "images[0]: file 'no_such_texture.png' not found"));
}

TEST(GltfHostile, UndecodableTextureWarnsAndLoadsWithoutIt) {
  const Scene scene = load_gltf(kData + "undecodable_texture.gltf");
  EXPECT_EQ(triangle_count(scene), 1u);
  EXPECT_TRUE(scene.textures.empty());
  EXPECT_FALSE(scene.materials.at(0).base_color_texture.valid());
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_TRUE(has_warning(scene, "images[0]: cannot be decoded"));
}

TEST(GltfHostile, PointsAndLinesAreSkippedWithOneWarning) {
  const Scene scene = load_gltf(kData + "lines_and_points.gltf");
  EXPECT_EQ(scene.meshes.size(), 1u);  // only the TRIANGLES primitive
  EXPECT_EQ(triangle_count(scene), 1u);
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_TRUE(has_warning(scene, "points and lines are not rendered"));
}

TEST(GltfHostile, NoSuchFile) {
  expect_error(kData + "no_such_file.gltf", "", "no such file");
}

TEST_F(GltfTest, AbsoluteAndSymlinkedUrisAreRefusedUnlessAllowed) {
  GltfBuilder b;
  b.add("nodes", {{"mesh", b.triangle_mesh()}});
  b.scene({0});
  // The buffer lives outside the scene's folder: once by absolute path, once behind a symbolic link.
  const fs::path scene_dir = dir_ / "scene";
  fs::create_directories(scene_dir);
  b.write(dir_, "outside", true);  // writes dir_/outside.bin
  fs::create_symlink(dir_ / "outside.bin", scene_dir / "link.bin");
  json doc = b.doc;
  doc["buffers"] = json::array({b.buffer_entry((dir_ / "outside.bin").string())});
  std::ofstream(scene_dir / "absolute.gltf") << doc.dump();
  doc["buffers"] = json::array({b.buffer_entry("link.bin")});
  std::ofstream(scene_dir / "linked.gltf") << doc.dump();

  const std::string absolute = (scene_dir / "absolute.gltf").string(), linked = (scene_dir / "linked.gltf").string();
  expect_error(absolute, "buffers[0].uri", "absolute path");
  expect_error(linked, "buffers[0].uri", "through a symbolic link");
  LoadOptions allow;
  allow.allow_outside_paths = true;
  EXPECT_EQ(triangle_count(load_gltf(absolute, allow)), 1u);
  EXPECT_EQ(triangle_count(load_gltf(linked, allow)), 1u);
}

TEST_F(GltfTest, MalformedGlbContainers) {
  GltfBuilder b;
  b.add("nodes", {{"mesh", b.triangle_mesh()}});
  b.scene({0});
  const std::vector<uint8_t> good = b.glb();
  ASSERT_EQ(triangle_count(load_gltf(write_bytes("good.glb", good))), 1u);

  std::vector<uint8_t> bytes(good.begin(), good.begin() + 8);
  expect_error(write_bytes("short.glb", bytes), "GLB header", "shorter than the 12-byte header");
  bytes.assign(good.begin(), good.end() - 8);
  expect_error(write_bytes("truncated.glb", bytes), "GLB header", "(truncated)");
  bytes = good;
  bytes[0] = 'X';
  expect_error(write_bytes("magic.glb", bytes), "GLB header", "magic");
  bytes = good;
  bytes[4] = 1;
  expect_error(write_bytes("version.glb", bytes), "GLB header", "version 1");
  bytes = good;
  bytes[12] = 0xff, bytes[13] = 0xff;  // JSON chunk length beyond the file
  expect_error(write_bytes("json_chunk.glb", bytes), "GLB chunk 0", "does not fit");
  bytes = good;
  bytes[16] = 'X';
  expect_error(write_bytes("json_type.glb", bytes), "GLB chunk 0", "not of type JSON");
  const size_t bin_header = 20 + (good[12] | good[13] << 8);
  bytes = good;
  bytes[bin_header + 4] = 'X';
  expect_error(write_bytes("bin_type.glb", bytes), "GLB chunk 1", "not of type BIN");
  bytes = good;
  bytes[bin_header] += 4;  // BIN chunk length beyond the file
  expect_error(write_bytes("bin_length.glb", bytes), "GLB chunk 1", "fits the file");

  // A buffer that wants more than the BIN chunk holds, and one with no BIN chunk at all.
  json doc = b.doc;
  doc["buffers"] = json::array({{{"byteLength", b.bin.size() + 100}}});
  expect_error(write_bytes("greedy.glb", b.glb(doc.dump())), "buffers[0].byteLength", "(truncated)");
  GltfBuilder no_bin;
  no_bin.doc["buffers"] = json::array({{{"byteLength", 36}}});
  expect_error(write_bytes("no_bin.glb", no_bin.glb()), "buffers[0]", "the file has none");

  // A JSON bomb inside the JSON chunk.
  const std::string bomb = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(1000, '[') + std::string(1000, ']') + "}";
  expect_error(write_bytes("bomb.glb", GltfBuilder{}.glb(bomb)), "GLB JSON chunk, line 1", "nests deeper than 64 levels");
}

TEST_F(GltfTest, MemoryLimitIsCheckedBeforeAllocating) {
  GltfBuilder b;
  // 2·10^9 vertices that no buffer backs (an accessor without bufferView is all zeros): 24 GB of positions.
  const int pos = b.accessor({{"componentType", kFloat}, {"count", 2000000000}, {"type", "VEC3"}});
  b.add("nodes", {{"mesh", b.add("meshes", {{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}})}});
  b.scene({0});
  LoadOptions options;
  options.max_memory_bytes = uint64_t(1) << 30;
  expect_error(b.write(dir_, "huge"), "", "the largest item is meshes[0].primitives[0]", options);

  // A small valid file under a tiny cap is refused too, naming the limit.
  GltfBuilder small;
  small.add("nodes", {{"mesh", small.triangle_mesh()}});
  small.scene({0});
  options.max_memory_bytes = 100;
  expect_error(small.write(dir_, "small"), "", "limit", options);
}

TEST_F(GltfTest, MalformedReferencesNameTheirElement) {
  // Each case breaks one reference of an otherwise valid document.
  const auto base = [] {
    GltfBuilder b;
    b.add("nodes", {{"mesh", b.triangle_mesh()}});
    b.scene({0});
    return b;
  };
  struct Case {
    const char* name;
    std::function<void(GltfBuilder&)> edit;
    const char* location;
    const char* what;
  };
  const std::vector<Case> cases = {
      {"mesh", [](GltfBuilder& b) { b.doc["nodes"][0]["mesh"] = 7; }, "nodes[0].mesh", "mesh 7 does not exist"},
      {"child", [](GltfBuilder& b) { b.doc["nodes"][0]["children"] = {9}; }, "nodes[0].children[0]", "node 9 does not exist"},
      {"self", [](GltfBuilder& b) { b.doc["nodes"][0]["children"] = {0}; }, "nodes[0].children[0]", "its own child"},
      {"root", [](GltfBuilder& b) { b.doc["scenes"][0]["nodes"] = {4}; }, "scenes[0].nodes[0]", "node 4 does not exist"},
      {"position", [](GltfBuilder& b) { b.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 5; },
       "meshes[0].primitives[0].attributes.POSITION", "accessor 5 does not exist"},
      {"type", [](GltfBuilder& b) { b.doc["accessors"][0]["type"] = "VEC2"; }, "accessors[0].type", "expected VEC3"},
      {"component", [](GltfBuilder& b) { b.doc["accessors"][0]["componentType"] = 5124; }, "accessors[0].componentType", "not a glTF component type"},
      {"material", [](GltfBuilder& b) { b.doc["meshes"][0]["primitives"][0]["material"] = 3; },
       "meshes[0].primitives[0].material", "material 3 does not exist"},
      {"mode", [](GltfBuilder& b) { b.doc["meshes"][0]["primitives"][0]["mode"] = 9; }, "meshes[0].primitives[0].mode", "not a primitive mode"},
      {"view", [](GltfBuilder& b) { b.doc["bufferViews"][0]["buffer"] = 2; }, "bufferViews[0].buffer", "buffer 2 does not exist"},
      {"stride", [](GltfBuilder& b) { b.doc["bufferViews"][0]["byteStride"] = 6; }, "bufferViews[0].byteStride", "multiple of 4"},
      {"offset", [](GltfBuilder& b) { b.doc["accessors"][0]["byteOffset"] = 4; }, "accessors[0]", "byteOffset 4"},
      {"negative offset", [](GltfBuilder& b) { b.doc["accessors"][0]["byteOffset"] = -4; }, "accessors[0].byteOffset", "not a non-negative integer"},
      {"both uri and view", [](GltfBuilder& b) { b.doc["images"] = {{{"uri", "a.png"}, {"bufferView", 0}}}; }, "images[0]", "exactly one of uri and bufferView"},
      {"duplicate root", [](GltfBuilder& b) { b.doc["scenes"][0]["nodes"] = {0, 0}; }, "scenes[0].nodes[1]", "listed twice"},
      {"int", [](GltfBuilder& b) { b.doc["nodes"][0]["mesh"] = 4294967296; }, "nodes[0].mesh", "out of range"},
      {"matrix", [](GltfBuilder& b) { b.doc["nodes"][0]["matrix"] = {1, 0, 0}; }, "nodes[0].matrix", "16 numbers expected"},
      {"quaternion", [](GltfBuilder& b) { b.doc["nodes"][0]["rotation"] = {0, 0, 0, 0}; }, "nodes[0].rotation", "length 0"},
      {"camera", [](GltfBuilder& b) { b.doc["nodes"][0]["camera"] = 0; }, "nodes[0].camera", "camera 0 does not exist"},
      {"yfov", [](GltfBuilder& b) {
         b.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 4.0}, {"znear", 0.1}}}}};
         b.doc["nodes"][0]["camera"] = 0;
       }, "cameras[0].perspective.yfov", "(0, π)"},
      {"light", [](GltfBuilder& b) { b.doc["nodes"][0]["extensions"]["KHR_lights_punctual"]["light"] = 0; },
       "nodes[0].extensions.KHR_lights_punctual.light", "light 0 does not exist"},
      {"cone", [](GltfBuilder& b) {
         b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "spot"}, {"spot", {{"innerConeAngle", 0.9}, {"outerConeAngle", 0.5}}}}};
         b.doc["nodes"][0]["extensions"]["KHR_lights_punctual"]["light"] = 0;
       }, "extensions.KHR_lights_punctual.lights[0].spot", "innerConeAngle ≤ outerConeAngle"},
      {"texture", [](GltfBuilder& b) {
         b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 2}}}}}}};
         b.doc["meshes"][0]["primitives"][0]["material"] = 0;
       }, "materials[0].pbrMetallicRoughness.baseColorTexture.index", "texture 2 does not exist"},
      {"version", [](GltfBuilder& b) { b.doc["asset"]["version"] = "1.0"; }, "asset.version", "only glTF 2.x"},
      {"scheme", [](GltfBuilder& b) { b.doc["images"] = {{{"uri", "file:///etc/passwd"}}}; }, "images[0].uri", "URI scheme"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    GltfBuilder b = base();
    c.edit(b);
    expect_error(b.write(dir_, c.name), c.location, c.what);
  }
}

// ---- The real models of /work/shared/scenes ------------------------------------------------------------------------

struct RealModel {
  const char* file;
  size_t triangles;  ///< MANIFEST.md, "Tris in scene"
};

const RealModel kRealModels[] = {
    {"Box/Box.gltf", 12},
    {"BoxTextured/BoxTextured.gltf", 12},
    {"BoxTextured-Binary/BoxTextured.glb", 12},
    {"BoxTextured-Embedded/BoxTextured.gltf", 12},
    {"Duck/Duck.gltf", 4212},
    {"LightsPoint/LightsPoint.gltf", 2},
    {"LightsSpot/LightsSpot.gltf", 2},
    {"NegativeScaleMirror/one_face_123_mirror.gltf", 1},
    {"SheenCloth/SheenCloth.gltf", 115200},
    {"TwoSidedPlane/TwoSidedPlane.gltf", 2},
};

/// Loads a model of the shared folder, or skips the test when the folder is absent.
#define LOAD_SHARED(var, file)                                                            \
  if (!fs::exists(kScenes + "/" + (file))) GTEST_SKIP() << kScenes << " is not available"; \
  const Scene var = load_gltf(kScenes + "/" + (file))

RenderOptions small_render(int width, int height) {
  RenderOptions options;
  options.width = width;
  options.height = height;
  options.aovs.add(Aov::light_diffuse).add(Aov::light_specular);
  return options;
}

/// The share of the image's samples that hit a surface (beauty alpha, averaged).
double coverage(const Film& film) {
  double sum = 0.0;
  for (const Vec4& p : film.beauty) sum += p.a;
  return sum / static_cast<double>(film.pixel_count());
}

TEST(GltfRealModels, LoadWithTheManifestTriangleCountsAndRenderCleanly) {
  if (!fs::exists(kScenes)) GTEST_SKIP() << kScenes << " is not available";
  for (const RealModel& model : kRealModels) {
    SCOPED_TRACE(model.file);
    Scene scene = load_gltf(kScenes + "/" + model.file);
    EXPECT_EQ(triangle_count(scene), model.triangles);
    const Camera camera = scene.cameras.empty() ? auto_frame_camera(scene, 96.0f / 72.0f) : scene.cameras[0];
    if (scene.lights.empty()) scene.lights.push_back(headlight(camera));
    const Film film = test::render_scene(scene, camera, small_render(96, 72));
    for (const Vec4& p : film.beauty) ASSERT_TRUE(std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b) && std::isfinite(p.a));
    // Auto-framing fits the bounding sphere into the 40° vertical field with a 5% margin: its disc has an
    // angular radius of asin(sin 20°/1.05) = 18.97°, i.e. 0.944·tan 20°, and covers π·(0.944·36)²/(96·72) =
    // 52.5% of the image — no object can cover more. The Duck uses its own camera; it must be in view.
    const double share = coverage(film);
    EXPECT_GT(share, 0.005);
    if (scene.cameras.empty()) {
      EXPECT_LT(share, 0.55);
    }
  }
}

TEST(GltfRealModels, AutoFramedBoxCoversWhatItsSilhouetteGivesByHand) {
  LOAD_SHARED(box, "Box/Box.gltf");
  // A unit cube seen along d = (sin 30° cos 20°, sin 20°, cos 30° cos 20°) = (0.470, 0.342, 0.814) shows an
  // (orthographic) silhouette of |dx| + |dy| + |dz| = 1.626 unit squares; its bounding sphere's disc is
  // π·(√3/2)² = 2.356. So the box covers 1.626/2.356 = 69% of the disc's 52.5%: about 36% of the image.
  // Tolerance ±4%: perspective at ~2.9 sphere radii enlarges the near faces a little, and edge pixels count.
  const Camera camera = auto_frame_camera(box, 96.0f / 72.0f);
  Scene lit = box;
  lit.lights.push_back(headlight(camera));
  EXPECT_NEAR(coverage(test::render_scene(lit, camera, small_render(96, 72))), 0.36, 0.04);
}

TEST(GltfRealModels, NegativeScaleMirrorShowsTheFrontOfItsTriangle) {
  LOAD_SHARED(scene, "NegativeScaleMirror/one_face_123_mirror.gltf");
  ASSERT_EQ(scene.instances.size(), 1u);
  EXPECT_TRUE(scene.instances[0].flips_winding);
  EXPECT_TRUE(scene.meshes[0].normals.empty());
  // The file's triangle (1, 0.1, 0), (2, 0.01, 0), (3, 0.11, 0) winds counter-clockwise about +Z. Under
  // scale (−1, −1, −1) normals transform by the inverse-transpose −I, so the front faces world −Z.
  const Vec3 centroid(-2.0f, -0.22f / 3.0f, 0.0f);
  const Accel accel(scene);
  for (const float side : {-1.0f, 1.0f}) {
    Ray ray;
    ray.origin = centroid + Vec3(0, 0, 5 * side);
    ray.direction = Vec3(0, 0, -side);
    HitRef hit;
    ASSERT_LT(accel.intersect(ray, &hit), kInfinity);
    const SurfacePoint sp = make_surface_point(scene, hit.instance, hit.primitive, hit.barycentric, ray.direction);
    EXPECT_EQ(sp.back_face, side > 0.0f) << "seen from z " << (side < 0 ? "< 0 must be the front" : "> 0 must be the back");
    EXPECT_NEAR(sp.geometric_normal.z, -1.0f, 1e-5f);
  }
}

TEST(GltfRealModels, TwoSidedPlaneIsLitFromBehind) {
  LOAD_SHARED(scene, "TwoSidedPlane/TwoSidedPlane.gltf");
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_TRUE(scene.materials[0].double_sided);
  ASSERT_TRUE(scene.materials[0].base_color_texture.valid());
  // The plane spans x, z ∈ [−1, 1] at y = 0 with normals +Y: look at it from below, light from the camera.
  for (const float side : {1.0f, -1.0f}) {
    Scene lit = scene;
    const Camera camera = look_at(Vec3(0, 3 * side, 0.01f), Vec3(0), Vec3(0, 0, -1), glm::radians(40.0f));
    lit.lights.push_back(test::directional_light(Vec3(0, -side, 0)));
    const Film film = test::render_scene(lit, camera, small_render(32, 32));
    // N·L = N·H = 1 on both sides: the light adds kd·t + ks·t (metallic 1 by default: all specular).
    const size_t i = film.index(16, 16);
    EXPECT_GT(luminance(film.light_diffuse[i] + film.light_specular[i]), 0.05f) << (side < 0 ? "back" : "front") << " face is not lit";
  }
}

TEST(GltfRealModels, LightsPointHasThreePointLights) {
  LOAD_SHARED(scene, "LightsPoint/LightsPoint.gltf");
  ASSERT_EQ(scene.lights.size(), 3u);
  const Vec3 positions[3] = {{2, 1, 0}, {-1, 1, -1.7320508f}, {-1, 1, 1.7320508f}};
  const char* names[3] = {"PointLightRed", "PointLightGreen", "PointLightBlue"};
  for (int i = 0; i < 3; ++i) {
    const Light& light = scene.lights[i];
    EXPECT_EQ(light.name, names[i]);
    EXPECT_FLOAT_EQ(light.intensity, 450.0f);
    EXPECT_FLOAT_EQ(light.range, 10.0f);
    EXPECT_EQ(light.attenuation, Attenuation::gltf);
    expect_vec3_near(std::get<PointLight>(light.shape).position, positions[i], 1e-6f);
    EXPECT_NEAR(light.color[i], 0.8f, 1e-6f);
    EXPECT_EQ(light.color[(i + 1) % 3], 0.0f);
  }
}

TEST(GltfRealModels, LightsSpotConesPointDown) {
  LOAD_SHARED(scene, "LightsSpot/LightsSpot.gltf");
  ASSERT_EQ(scene.lights.size(), 3u);
  const float ranges[3] = {0.0f, 0.0f, 40.0f};  // only the blue one has a range
  for (int i = 0; i < 3; ++i) {
    const auto& spot = std::get<SpotLight>(scene.lights[i].shape);
    // e.g. SpotRed's rotation (−0.7071, 0, 0, 0.7071) is −90° about X, turning −Z into −Y.
    expect_vec3_near(spot.direction, Vec3(0, -1, 0), 1e-5f);
    EXPECT_NEAR(spot.position.y, 5.0f, 1e-5f);
    EXPECT_NEAR(spot.inner_cone_radians, 0.31415927f, 1e-6f);
    EXPECT_NEAR(spot.outer_cone_radians, 0.52359879f, 1e-6f);
    EXPECT_FLOAT_EQ(scene.lights[i].range, ranges[i]);
    EXPECT_FLOAT_EQ(scene.lights[i].intensity, 450.0f);
  }
}

TEST(GltfRealModels, DuckCameraKeepsItsAspectAndFieldOfView) {
  LOAD_SHARED(scene, "Duck/Duck.gltf");
  ASSERT_EQ(scene.cameras.size(), 1u);
  const Camera& camera = scene.cameras[0];
  ASSERT_TRUE(camera.aspect.has_value());
  EXPECT_FLOAT_EQ(*camera.aspect, 1.5f);
  EXPECT_NEAR(camera.yfov_radians, 0.6605925559997559f, 1e-7f);
  EXPECT_FLOAT_EQ(camera.znear, 1.0f);
  // The camera node's translation (400.1, 463.3, −431.1) under the root's scale 0.01, scale removed after.
  expect_vec3_near(Vec3(camera.world_from_camera[3]), Vec3(4.001130f, 4.632640f, -4.310780f), 1e-5f);
  for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(glm::length(Vec3(camera.world_from_camera[axis])), 1.0f, 1e-5f);
  ASSERT_TRUE(scene.materials.at(0).base_color_texture.valid());
}

TEST(GltfRealModels, BoxTexturedWrapModesDifferBetweenGltfAndGlb) {
  LOAD_SHARED(gltf, "BoxTextured/BoxTextured.gltf");
  LOAD_SHARED(glb, "BoxTextured-Binary/BoxTextured.glb");
  const TextureRef& a = gltf.materials.at(0).base_color_texture;
  const TextureRef& b = glb.materials.at(0).base_color_texture;
  ASSERT_TRUE(a.valid());
  ASSERT_TRUE(b.valid());
  EXPECT_EQ(a.wrap_s, WrapMode::mirrored_repeat);  // sampler wrapS 33648
  EXPECT_EQ(a.wrap_t, WrapMode::clamp_to_edge);    // wrapT 33071
  EXPECT_EQ(b.wrap_s, WrapMode::repeat);
  EXPECT_EQ(b.wrap_t, WrapMode::repeat);
  // Same PNG either way: the .glb's bufferView image decodes to the external file's texels.
  EXPECT_EQ(gltf.textures.at(0).texels, glb.textures.at(0).texels);
}

TEST(GltfRealModels, BoxTexturedEmbeddedLoadsFromDataUris) {
  LOAD_SHARED(embedded, "BoxTextured-Embedded/BoxTextured.gltf");
  LOAD_SHARED(external, "BoxTextured/BoxTextured.gltf");
  EXPECT_TRUE(embedded.warnings.empty());
  ASSERT_EQ(embedded.textures.size(), 1u);
  EXPECT_EQ(embedded.textures[0].texels, external.textures.at(0).texels);
  EXPECT_EQ(embedded.meshes.at(0).positions, external.meshes.at(0).positions);
}

TEST(GltfRealModels, SheenClothLoadsWithItsUvScale) {
  LOAD_SHARED(scene, "SheenCloth/SheenCloth.gltf");  // requires KHR_texture_transform: supported
  const TextureRef& ref = scene.materials.at(0).base_color_texture;
  ASSERT_TRUE(ref.valid());
  // scale (30, −30), no offset, no rotation.
  EXPECT_EQ(ref.uv_transform, Mat3(30, 0, 0, 0, -30, 0, 0, 0, 1));
  // The unsupported sheen extension is reported once, and its normal and occlusion maps (the file's only
  // material has both).
  EXPECT_TRUE(has_warning(scene, "KHR_materials_sheen"));
  EXPECT_TRUE(has_warning(scene, "normalTexture"));
  EXPECT_TRUE(has_warning(scene, "occlusionTexture"));
  EXPECT_EQ(scene.warnings.size(), 3u);
}

}  // namespace
}  // namespace phongrt
