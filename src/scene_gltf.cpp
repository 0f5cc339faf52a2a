// scene_gltf.cpp — glTF 2.0 (.gltf, .glb, data URIs) into a Scene through Debian's tinygltf. Before tinygltf
// sees a byte, this file checks the GLB container, the JSON's nesting, every buffer, buffer view and URI, and
// estimates the memory; afterwards it checks every accessor, index and node before reading them, and maps
// meshes, materials, cameras and KHR_lights_punctual onto phongrt's types (DESIGN.md §2, §6, §9).
#include "phongrt/scene_gltf.h"

#include "phongrt/error.h"
#include "phongrt/texture_io.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <span>

namespace phongrt {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- Limits -------------------------------------------------------------------------------------------------

/// Deepest JSON nesting accepted. glTF's schema nests about ten levels (materials → texture info → extensions →
/// KHR_texture_transform → offset); nlohmann's parser and tinygltf's extras/extensions reader recurse once per
/// level, so a hostile "[[[[…]]]]" is refused before either of them runs.
constexpr int kMaxJsonDepth = 64;
/// tinygltf takes a document's length as an unsigned int and an image's as an int.
constexpr uint64_t kMaxDocumentBytes = 0xffffffffull;
constexpr uint64_t kMaxImageBytes = 0x7fffffffull;
/// Longest data URI accepted: tinygltf's base64 decoder counts characters in an int, and 1 GiB of base64
/// (768 MiB of data) is far beyond any sensible embedded buffer.
constexpr uint64_t kMaxDataUriBytes = uint64_t(1) << 30;
/// What parsing costs per JSON value (nlohmann's 16-byte nodes, ~80 bytes as an object member, tinygltf's
/// copies) and per byte of string (nlohmann's copy, tinygltf's substring, the decoded data and its vector).
constexpr uint64_t kJsonBytesPerValue = 128;
constexpr uint64_t kJsonCopiesPerStringByte = 4;

/// Extensions whose meaning the loader implements; any other required one makes a file unreadable.
const std::set<std::string> kSupportedExtensions = {
    "KHR_lights_punctual",    "KHR_materials_emissive_strength", "KHR_materials_specular",
    "KHR_texture_transform",  "KHR_mesh_quantization",           "EXT_mesh_gpu_instancing",
};

// ---- Small helpers ------------------------------------------------------------------------------------------

std::string at(const std::string& array, size_t i) { return array + "[" + std::to_string(i) + "]"; }

std::string size_text(uint64_t bytes) {
  if (bytes < (uint64_t(1) << 20)) return std::to_string(bytes) + " bytes";
  return std::to_string((bytes + (1u << 19)) >> 20) + " MiB";
}

int component_bytes(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;  // INT (5124) and DOUBLE are not glTF 2.0 component types
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    default: return "a matrix";
  }
}

/// True when `count` elements of `element_bytes`, `stride` apart from `offset`, fit in `length` bytes:
/// offset + stride·(count − 1) + element ≤ length, evaluated without overflow.
bool elements_fit(uint64_t offset, uint64_t stride, uint64_t count, uint64_t element_bytes, uint64_t length) {
  if (offset > length || element_bytes > length - offset) return false;
  if (count <= 1) return true;
  return count - 1 <= (length - offset - element_bytes) / stride;
}

/// One component as a number: the glTF 2.0 spec's formulas for normalized integers (§3.11), plain values
/// otherwise. Read through memcpy: a hostile file's data need not be aligned.
double read_component(const uint8_t* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// ---- Files and URIs -----------------------------------------------------------------------------------------

/// The first `bytes` bytes of a regular file; throws std::runtime_error saying why it cannot be read.
std::vector<uint8_t> read_prefix(const std::string& path, uint64_t bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open '" + path + "'");
  std::vector<uint8_t> data(static_cast<size_t>(bytes));
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(bytes));
  if (static_cast<uint64_t>(in.gcount()) != bytes) throw std::runtime_error("'" + path + "' is shorter than expected");
  return data;
}

/// Size of a regular file, or nothing when there is none at `path`.
std::optional<uint64_t> regular_file_size(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return std::nullopt;
  return static_cast<uint64_t>(size);
}

/// Percent-decoding exactly as tinygltf applies it to file URIs (its dlib::urldecode, including '+' → ' '),
/// so that the checks below see the path tinygltf will ask for.
std::string decode_uri_like_tinygltf(const std::string& uri) {
  const auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += static_cast<char>((hex(uri[i + 1]) << 4) | hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

/// tinygltf's path joining (JoinPath), reproduced to know the exact string its file callbacks receive.
std::string join_like_tinygltf(const std::string& dir, const std::string& file) {
  if (dir.empty()) return file;
  return dir.back() == '/' ? dir + file : dir + "/" + file;
}

/// The data URI prefixes tinygltf decodes (its IsDataURI); other data URIs it would treat as file names.
constexpr std::array<std::string_view, 7> kDataUriPrefixes = {
    "data:application/octet-stream;base64,", "data:image/jpeg;base64,", "data:image/png;base64,",
    "data:image/bmp;base64,",                "data:image/gif;base64,",  "data:text/plain;base64,",
    "data:application/gltf-buffer;base64,",
};

std::optional<size_t> data_uri_payload(const std::string& uri) {
  for (std::string_view prefix : kDataUriPrefixes) {
    if (uri.compare(0, prefix.size(), prefix) == 0) return prefix.size();
  }
  return std::nullopt;
}

/// Bytes tinygltf's base64 decoder produces from `uri` after `payload`: it stops at the first '=' or
/// non-base64 character; every 4 characters give 3 bytes and a tail of k > 1 characters k − 1 more.
uint64_t data_uri_decoded_bytes(const std::string& uri, size_t payload) {
  uint64_t n = 0;
  for (size_t i = payload; i < uri.size(); ++i, ++n) {
    const char c = uri[i];
    const bool base64 = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
    if (!base64) break;
  }
  return n / 4 * 3 + (n % 4 > 1 ? n % 4 - 1 : 0);
}

// ---- The JSON before parsing ---------------------------------------------------------------------------------

struct JsonShape {
  uint64_t values = 1;          ///< approximate count of JSON values (separators and openers)
  uint64_t string_bytes = 0;    ///< bytes inside strings
  uint64_t longest_string = 0;  ///< bytes of the longest string (data URIs are the long ones)
};

/// Measures a JSON text without parsing it: nesting depth (refused beyond kMaxJsonDepth, with the line where
/// it happens), number of values and string bytes (for the memory estimate).
JsonShape scan_json(std::span<const uint8_t> text, const std::string& file, const std::string& part) {
  JsonShape shape;
  int depth = 0;
  bool in_string = false, escaped = false;
  uint64_t line = 1, string_start = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const uint8_t c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      ++shape.string_bytes;
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
        shape.longest_string = std::max<uint64_t>(shape.longest_string, i - string_start);
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      string_start = i;
    } else if (c == '[' || c == '{') {
      ++shape.values;
      if (++depth > kMaxJsonDepth) {
        throw Error(file, part + "line " + std::to_string(line),
                    "JSON nests deeper than " + std::to_string(kMaxJsonDepth) + " levels (refused before parsing)");
      }
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == ',') {
      ++shape.values;
    }
  }
  return shape;
}

/// The JSON and BIN chunks of a .glb (glTF 2.0 spec §4.4), after checking its header and chunk headers the
/// way tinygltf will read them (it accepts only a JSON chunk, optionally followed directly by a BIN chunk).
struct GlbChunks {
  std::span<const uint8_t> json;
  std::span<const uint8_t> bin;
  bool has_bin = false;
  uint32_t length = 0;  ///< the header's total length
};

uint32_t read_u32_le(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

GlbChunks parse_glb(std::span<const uint8_t> bytes, const std::string& file) {
  constexpr uint32_t kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;
  if (bytes.size() < 12) {
    throw Error(file, "GLB header", "file of " + std::to_string(bytes.size()) + " bytes is shorter than the 12-byte header");
  }
  if (std::memcmp(bytes.data(), "glTF", 4) != 0) throw Error(file, "GLB header", "magic is not 'glTF'");
  const uint32_t version = read_u32_le(&bytes[4]);
  if (version != 2) throw Error(file, "GLB header", "version " + std::to_string(version) + " (only 2 is supported)");
  GlbChunks glb;
  glb.length = read_u32_le(&bytes[8]);
  if (glb.length > bytes.size()) {
    throw Error(file, "GLB header", "declares " + std::to_string(glb.length) + " bytes but the file has " +
                                        std::to_string(bytes.size()) + " (truncated)");
  }
  if (glb.length < 20) throw Error(file, "GLB chunk 0", "missing: the file ends before the JSON chunk's header");
  const uint32_t json_length = read_u32_le(&bytes[12]);
  if (read_u32_le(&bytes[16]) != kChunkJson) throw Error(file, "GLB chunk 0", "first chunk is not of type JSON");
  if (json_length < 4 || json_length > glb.length - 20) {
    throw Error(file, "GLB chunk 0", "JSON chunk length " + std::to_string(json_length) + " does not fit the " +
                                         std::to_string(glb.length) + "-byte file");
  }
  glb.json = bytes.subspan(20, json_length);
  const uint64_t bin_header = 20ull + json_length;
  if (bin_header == glb.length) return glb;
  if (bin_header + 8 > glb.length) throw Error(file, "GLB chunk 1", "truncated chunk header");
  const uint32_t bin_length = read_u32_le(&bytes[bin_header]);
  if (read_u32_le(&bytes[bin_header + 4]) != kChunkBin) {
    throw Error(file, "GLB chunk 1", "second chunk is not of type BIN (the only chunk read after JSON)");
  }
  if (bin_length < 4 || bin_length % 4 != 0 || bin_length > glb.length - bin_header - 8) {
    throw Error(file, "GLB chunk 1", "BIN chunk length " + std::to_string(bin_length) +
                                         " is not a multiple of 4 that fits the file");
  }
  glb.bin = bytes.subspan(bin_header + 8, bin_length);
  glb.has_bin = true;
  return glb;
}

// ---- tinygltf callbacks ---------------------------------------------------------------------------------------

/// A file tinygltf may read: where it really is and how many of its bytes to hand over.
struct ApprovedFile {
  std::string path;
  uint64_t bytes = 0;
};

/// What tinygltf may read: exactly the files the pre-check approved.
struct FileAccess {
  std::map<std::string, ApprovedFile> approved;  ///< keyed by the name exactly as tinygltf asks for it
  std::string refusal;                           ///< why a read failed, reported once tinygltf returns
};

bool fs_file_exists(const std::string& path, void* user) {
  return static_cast<FileAccess*>(user)->approved.count(path) > 0;
}

std::string fs_expand_path(const std::string& path, void*) { return path; }

bool fs_read_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto* access = static_cast<FileAccess*>(user);
  const auto it = access->approved.find(path);
  try {
    if (it == access->approved.end()) throw std::runtime_error("refused to read '" + path + "'");
    *out = read_prefix(it->second.path, it->second.bytes);
    return true;
  } catch (const std::exception& e) {
    if (access->refusal.empty()) access->refusal = e.what();
    if (err) *err += e.what();
    return false;
  }
}

bool fs_write_file(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "the loader never writes files";
  return false;
}

/// Image "loader" for tinygltf: keeps the encoded bytes; OpenImageIO decodes them later (texture_io.h).
bool keep_encoded_image(tinygltf::Image* image, const int, std::string* err, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
  if (size < 0 || (size > 0 && bytes == nullptr)) {
    if (err) *err += "invalid image byte count";
    return false;
  }
  image->image.assign(bytes, bytes + size);
  return true;
}

// ---- Reading tinygltf::Value (extensions) safely ---------------------------------------------------------------

const tinygltf::Value* extension(const tinygltf::ExtensionMap& extensions, const char* name) {
  const auto it = extensions.find(name);
  return it == extensions.end() ? nullptr : &it->second;
}

const tinygltf::Value* member(const tinygltf::Value& object, const char* key) {
  if (!object.IsObject() || !object.Has(key)) return nullptr;
  return &object.Get(key);
}

// ---- The loader -------------------------------------------------------------------------------------------------

/// An accessor checked against its buffer view and buffer: everything needed to read it without further checks.
struct AccessorView {
  int index = -1;
  const uint8_t* data = nullptr;  ///< element 0; nullptr when the accessor has no bufferView (all zeros)
  size_t stride = 0, count = 0;
  int component_type = TINYGLTF_COMPONENT_TYPE_FLOAT, components = 0;
  bool normalized = false;
  size_t sparse_count = 0;
  const uint8_t* sparse_indices = nullptr;
  int sparse_index_type = 0;
  const uint8_t* sparse_values = nullptr;
};

/// One glTF primitive that becomes a phongrt Mesh, checked but not yet read.
struct PrimitivePlan {
  std::string path;  ///< "meshes[m].primitives[p]"
  std::string name;
  int gltf_material = -1;
  int mode = TINYGLTF_MODE_TRIANGLES;
  AccessorView position, normal, uv[2], indices;
  bool has_normal = false, has_uv[2] = {false, false}, indexed = false;
  size_t vertex_count = 0, sequence_length = 0, triangle_count = 0;
};

struct MeshPlan {
  bool planned = false;
  std::vector<PrimitivePlan> primitives;
  std::vector<uint32_t> scene_meshes;  ///< one phongrt mesh per planned primitive, once built
};

/// A node reached from the scene's roots, with its world transform.
struct NodeVisit {
  int node = -1;
  glm::dmat4 world{1.0};
};

/// How a material reads one texture, before its image is decoded.
struct TexturePlan {
  int image = -1;
  TextureRef ref;  ///< texture = −1 until the image is decoded
};

class GltfLoader {
 public:
  GltfLoader(const std::string& path, const LoadOptions& options) : path_(path), options_(options) {}

  Scene load() {
    // Read the file; a .glb (by name or by magic) must have a sound container.
    std::string extension = fs::path(path_).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
    std::vector<uint8_t> bytes = read_document();
    GlbChunks glb;
    std::span<const uint8_t> json_text(bytes);
    if (extension == ".glb" || (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0)) {
      glb = parse_glb(bytes, path_);
      json_text = glb.json;
    }
    const GlbChunks* container = glb.json.empty() ? nullptr : &glb;

    // Measure the JSON without parsing it: nesting depth, longest string, parse cost.
    const JsonShape shape = scan_json(json_text, path_, container ? "GLB JSON chunk, " : "");
    if (shape.longest_string > kMaxDataUriBytes) {
      fail("", "a JSON string of " + size_text(shape.longest_string) + " exceeds the limit of " + size_text(kMaxDataUriBytes) +
                   " (tinygltf decodes data URIs with 32-bit counts)");
    }
    estimate_.add("the file itself", bytes.size());
    estimate_.add("parsing the JSON", shape.values * kJsonBytesPerValue + shape.string_bytes * kJsonCopiesPerStringByte);
    estimate_.check(path_, options_.max_memory_bytes);

    // Check what tinygltf trusts (buffers, views, URIs, integer ranges), then let it parse.
    check_document(json_text, container);
    estimate_.check(path_, options_.max_memory_bytes);
    parse_with_tinygltf(bytes, container);
    bytes = {};
    check_buffers_after_parse();

    // Walk the node graph, check and size everything the scene uses, then build it.
    const std::vector<NodeVisit> visits = visit_scene();
    plan(visits);
    estimate_.check(path_, options_.max_memory_bytes);
    build(visits);
    if (scene_.instances.empty()) warn("scenes", "nothing to render: the scene places no triangle mesh");
    scene_.ambient = Color(0.1f);  // the documented default ambient light
    validate_scene(scene_, path_);
    return std::move(scene_);
  }

 private:
  [[noreturn]] void fail(const std::string& location, const std::string& message) const {
    throw Error(path_, location, message);
  }
  void warn(const std::string& location, const std::string& message) {
    scene_.warnings.push_back(path_ + ": " + location + ": " + message);
  }

  // ---- Reading the document and checking it before tinygltf -------------------------------------------------

  std::vector<uint8_t> read_document() {
    const std::optional<uint64_t> size = regular_file_size(path_);
    if (!size) fail("", "no such file");
    if (*size > kMaxDocumentBytes) fail("", "file of " + size_text(*size) + " exceeds tinygltf's 4 GiB limit");
    const uint64_t limit = options_.max_memory_bytes ? options_.max_memory_bytes : default_memory_limit();
    if (*size > limit) fail("", "file of " + size_text(*size) + " exceeds the memory limit of " + size_text(limit));
    try {
      return read_prefix(path_, *size);
    } catch (const std::exception& e) {
      fail("", e.what());
    }
  }

  /// Where relative URIs point: the document's folder, as tinygltf will join it.
  std::string base_dir() const { return fs::path(path_).parent_path().string(); }

  /// A file URI resolved: the name tinygltf will ask the file callbacks for, and the file it means.
  struct ResolvedUri {
    std::string request, path;
  };

  /// Resolves the file URI `uri` after refusing schemes and, unless allowed, absolute paths, ".." and anything
  /// that resolves (through symbolic links) outside the document's folder.
  ResolvedUri resolve_file_uri(const std::string& uri, const std::string& location) const {
    const std::string decoded = decode_uri_like_tinygltf(uri);
    if (decoded.empty()) fail(location, "empty URI");
    if (decoded.find('\0') != std::string::npos) fail(location, "URI contains a NUL byte");
    const size_t colon = decoded.find(':'), slash = decoded.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash)) {
      fail(location, "'" + uri + "' has a URI scheme; only relative file paths and base64 data URIs are read");
    }
    // tinygltf joins even an absolute path onto the folder; the callbacks map that name back.
    const std::string request = join_like_tinygltf(base_dir(), decoded);
    const bool absolute = decoded.front() == '/' || decoded.front() == '\\';
    if (options_.allow_outside_paths) return {request, absolute ? decoded : request};
    if (absolute) {
      fail(location, "'" + uri + "' is an absolute path (refused; allow_outside_paths permits it)");
    }
    size_t start = 0;
    while (start <= decoded.size()) {
      const size_t end = decoded.find_first_of("/\\", start);
      const std::string segment = decoded.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (segment == "..") fail(location, "'" + uri + "' leads outside the scene's folder with '..' (refused)");
      if (end == std::string::npos) break;
      start = end + 1;
    }
    // A symbolic link inside the folder may still lead out of it.
    std::error_code folder_error, target_error;
    const fs::path folder = fs::weakly_canonical(fs::absolute(base_dir().empty() ? "." : base_dir()), folder_error);
    const fs::path resolved = fs::weakly_canonical(fs::absolute(request), target_error);
    if (!folder_error && !target_error) {
      const fs::path relative = resolved.lexically_relative(folder);
      if (relative.empty() || *relative.begin() == "..") {
        fail(location, "'" + uri + "' resolves outside the scene's folder (through a symbolic link; refused)");
      }
    }
    return {request, request};
  }

  /// Lets tinygltf read `file`, handing over at most `bytes` bytes of it.
  void approve(const ResolvedUri& file, uint64_t bytes) {
    auto [it, inserted] = access_.approved.emplace(file.request, ApprovedFile{file.path, bytes});
    if (!inserted) it->second.bytes = std::max(it->second.bytes, bytes);
  }

  /// Checks what tinygltf would trust blindly: the version, required extensions, integer ranges (it narrows
  /// integers to int), buffers against their files or chunks, buffer views against buffers (it reads images from
  /// views unchecked) and image URIs. Adds buffers and encoded images to the estimate.
  void check_document(std::span<const uint8_t> text, const GlbChunks* glb) {
    json doc;
    try {
      doc = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
      const auto upto = text.begin() + static_cast<std::ptrdiff_t>(std::min<size_t>(e.byte, text.size()));
      const auto line = 1 + std::count(text.begin(), upto, uint8_t('\n'));
      fail((glb ? "GLB JSON chunk, line " : "line ") + std::to_string(line), std::string("invalid JSON: ") + e.what());
    } catch (const json::exception& e) {
      // Not only syntax: a number out of range (out_of_range.406) or invalid UTF-8 also throws.
      fail(glb ? "GLB JSON chunk" : "", std::string("invalid JSON: ") + e.what());
    }
    if (!doc.is_object()) fail("", "the JSON document is not an object");

    const json* asset = doc.contains("asset") ? &doc["asset"] : nullptr;
    if (!asset || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string()) {
      fail("asset.version", "missing: every glTF file states its version");
    }
    const std::string version = (*asset)["version"].get<std::string>();
    if (version.rfind("2.", 0) != 0) fail("asset.version", "version '" + version + "' (only glTF 2.x is read)");

    std::vector<std::string> path_parts;
    check_integers(doc, path_parts, false);
    check_extension_lists(doc);
    check_buffers(doc, glb);
    check_buffer_views(doc);
    check_accessors(doc);
    check_images(doc);
  }

  /// tinygltf narrows every integer to int (and sizes to size_t): an index of 2^32 would silently become 0.
  /// Refuses integers outside int's range except the byte offsets, lengths and counts (64-bit there).
  void check_integers(const json& value, std::vector<std::string>& parts, bool in_sparse) const {
    if (value.is_object()) {
      for (auto it = value.begin(); it != value.end(); ++it) {
        if (it.key() == "extras") continue;  // application data, never read
        parts.push_back("." + it.key());
        const bool size_key = !in_sparse && (it.key() == "byteLength" || it.key() == "byteOffset" || it.key() == "count");
        if (!(size_key && it.value().is_number_unsigned())) check_integers(it.value(), parts, in_sparse || it.key() == "sparse");
        parts.pop_back();
      }
    } else if (value.is_array()) {
      for (size_t i = 0; i < value.size(); ++i) {
        parts.push_back("[" + std::to_string(i) + "]");
        check_integers(value[i], parts, in_sparse);
        parts.pop_back();
      }
    } else if ((value.is_number_unsigned() && value.get<uint64_t>() > uint64_t(INT_MAX)) ||
               (value.is_number_integer() && !value.is_number_unsigned() && value.get<int64_t>() < INT_MIN)) {
      std::string location;
      for (const std::string& p : parts) location += p;
      if (!location.empty() && location.front() == '.') location.erase(0, 1);
      fail(location, "integer " + value.dump() + " is out of range");
    }
  }

  void check_extension_lists(const json& doc) {
    std::set<std::string> reported;
    if (doc.contains("extensionsRequired")) {
      const json& required = doc["extensionsRequired"];
      if (!required.is_array()) fail("extensionsRequired", "is not an array");
      for (size_t i = 0; i < required.size(); ++i) {
        if (!required[i].is_string()) fail(at("extensionsRequired", i), "is not a string");
        const std::string name = required[i].get<std::string>();
        if (kSupportedExtensions.count(name)) continue;
        if (!options_.ignore_required_extensions) {
          fail(at("extensionsRequired", i), "the file requires " + name + ", which phongrt does not support "
                                            "(ignore_required_extensions renders it anyway)");
        }
        warn(at("extensionsRequired", i), "required extension " + name + " is not supported; rendering without it");
        reported.insert(name);
      }
    }
    if (doc.contains("extensionsUsed")) {
      const json& used = doc["extensionsUsed"];
      if (!used.is_array()) fail("extensionsUsed", "is not an array");
      for (size_t i = 0; i < used.size(); ++i) {
        if (!used[i].is_string()) fail(at("extensionsUsed", i), "is not a string");
        const std::string name = used[i].get<std::string>();
        if (kSupportedExtensions.count(name) || !reported.insert(name).second) continue;
        warn(at("extensionsUsed", i), "extension " + name + " is not supported and is ignored");
      }
    }
  }

  /// An array member of the root, or nullptr; anything but an array is an error.
  const json* root_array(const json& doc, const char* key) const {
    if (!doc.contains(key)) return nullptr;
    const json& value = doc[key];
    if (!value.is_array()) fail(key, "is not an array");
    return &value;
  }

  /// An unsigned integer member: `fallback` when absent, an error when present but not an unsigned integer.
  uint64_t unsigned_member(const json& object, const char* key, const std::string& path,
                           std::optional<uint64_t> fallback) const {
    if (!object.contains(key)) {
      if (!fallback) fail(path + "." + key, "missing");
      return *fallback;
    }
    if (!object[key].is_number_unsigned()) fail(path + "." + key, "is not a non-negative integer");
    return object[key].get<uint64_t>();
  }

  void check_buffers(const json& doc, const GlbChunks* glb) {
    const json* buffers = root_array(doc, "buffers");
    if (!buffers) return;
    std::map<std::string, std::set<uint64_t>> lengths_per_file;
    std::map<std::string, ResolvedUri> files;
    for (size_t i = 0; i < buffers->size(); ++i) {
      const std::string path = at("buffers", i);
      const json& buffer = (*buffers)[i];
      if (!buffer.is_object()) fail(path, "is not a JSON object");
      const uint64_t length = unsigned_member(buffer, "byteLength", path, std::nullopt);
      if (length == 0) fail(path + ".byteLength", "must be at least 1");
      buffer_lengths_.push_back(length);
      if (!buffer.contains("uri")) {
        if (!glb || i != 0) fail(path + ".uri", "missing (only the first buffer of a .glb may use its BIN chunk)");
        if (!glb->has_bin) fail(path, "refers to the GLB's BIN chunk, but the file has none");
        if (length > glb->bin.size()) {
          fail(path + ".byteLength", std::to_string(length) + " bytes, but the BIN chunk holds only " +
                                         std::to_string(glb->bin.size()) + " (truncated)");
        }
        estimate_.add(path + " (BIN chunk)", length);
        continue;
      }
      if (!buffer["uri"].is_string()) fail(path + ".uri", "is not a string");
      const std::string uri = buffer["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) {
        const std::optional<size_t> payload = data_uri_payload(uri);
        if (!payload) fail(path + ".uri", "unsupported data URI (only base64 with a standard media type is read)");
        if (uri.size() > kMaxDataUriBytes) {
          fail(path + ".uri", "data URI of " + size_text(uri.size()) + " exceeds the limit of " + size_text(kMaxDataUriBytes));
        }
        const uint64_t decoded = data_uri_decoded_bytes(uri, *payload);
        if (decoded != length) {
          fail(path + ".uri", "data URI holds " + std::to_string(decoded) + " bytes, but byteLength says " +
                                  std::to_string(length));
        }
        estimate_.add(path + " (data URI)", 2 * length);  // the decoded string and the buffer's copy
        continue;
      }
      const ResolvedUri file = resolve_file_uri(uri, path + ".uri");
      const std::optional<uint64_t> size = regular_file_size(file.path);
      if (!size) fail(path + ".uri", "file '" + uri + "' not found");
      if (*size < length) {
        fail(path, "file '" + uri + "' has " + std::to_string(*size) + " bytes, fewer than byteLength " +
                       std::to_string(length) + " (truncated)");
      }
      if (*size > length) {
        warn(path, "file '" + uri + "' has " + std::to_string(*size) + " bytes, more than byteLength " +
                       std::to_string(length) + "; the rest is ignored");
      }
      lengths_per_file[file.request].insert(length);
      files[file.request] = file;
      estimate_.add(path + " ('" + uri + "')", length);
    }
    // tinygltf insists on exact file sizes; hand over byteLength bytes when every buffer agrees on the length.
    for (const auto& [request, lengths] : lengths_per_file) {
      const ResolvedUri& file = files[request];
      approve(file, lengths.size() == 1 ? *lengths.begin() : regular_file_size(file.path).value_or(0));
    }
  }

  void check_buffer_views(const json& doc) {
    const json* views = root_array(doc, "bufferViews");
    if (!views) return;
    for (size_t i = 0; i < views->size(); ++i) {
      const std::string path = at("bufferViews", i);
      const json& view = (*views)[i];
      if (!view.is_object()) fail(path, "is not a JSON object");
      const uint64_t buffer = unsigned_member(view, "buffer", path, std::nullopt);
      if (buffer >= buffer_lengths_.size()) {
        fail(path + ".buffer", "buffer " + std::to_string(buffer) + " does not exist (" +
                                   std::to_string(buffer_lengths_.size()) + " buffers)");
      }
      const uint64_t offset = unsigned_member(view, "byteOffset", path, 0);
      const uint64_t length = unsigned_member(view, "byteLength", path, std::nullopt);
      if (length == 0) fail(path + ".byteLength", "must be at least 1");
      const uint64_t buffer_length = buffer_lengths_[buffer];
      if (offset > buffer_length || length > buffer_length - offset) {
        fail(path, "bytes " + std::to_string(offset) + " + " + std::to_string(length) + " run past the end of " +
                       at("buffers", buffer) + " (byteLength " + std::to_string(buffer_length) + ")");
      }
      view_lengths_.push_back(length);
      if (view.contains("byteStride")) {
        const uint64_t stride = unsigned_member(view, "byteStride", path, std::nullopt);
        if (stride < 4 || stride > 252 || stride % 4 != 0) {
          fail(path + ".byteStride", std::to_string(stride) + " is not a multiple of 4 in [4, 252]");
        }
      }
    }
  }

  /// tinygltf ignores a negative accessor byteOffset (reading from 0 instead) and a non-integer count.
  void check_accessors(const json& doc) const {
    const json* accessors = root_array(doc, "accessors");
    if (!accessors) return;
    for (size_t i = 0; i < accessors->size(); ++i) {
      const std::string path = at("accessors", i);
      const json& accessor = (*accessors)[i];
      if (!accessor.is_object()) fail(path, "is not a JSON object");
      unsigned_member(accessor, "byteOffset", path, 0);
      unsigned_member(accessor, "count", path, std::nullopt);
    }
  }

  void check_images(const json& doc) {
    const json* images = root_array(doc, "images");
    if (!images) return;
    image_problems_.assign(images->size(), "");
    for (size_t i = 0; i < images->size(); ++i) {
      const std::string path = at("images", i);
      const json& image = (*images)[i];
      if (!image.is_object()) fail(path, "is not a JSON object");
      const bool has_uri = image.contains("uri"), has_view = image.contains("bufferView");
      if (has_uri == has_view) fail(path, "needs exactly one of uri and bufferView");
      if (has_view) {
        const uint64_t view = unsigned_member(image, "bufferView", path, std::nullopt);
        if (view >= view_lengths_.size()) fail(path + ".bufferView", "buffer view " + std::to_string(view) + " does not exist");
        estimate_.add(path + " (encoded)", view_lengths_[view]);
        continue;
      }
      if (!image["uri"].is_string()) fail(path + ".uri", "is not a string");
      const std::string uri = image["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) {
        const std::optional<size_t> payload = data_uri_payload(uri);
        if (!payload) {
          image_problems_[i] = "unsupported data URI (only base64 PNG, JPEG, BMP, GIF are read)";
        } else if (uri.size() > kMaxDataUriBytes) {
          image_problems_[i] = "data URI of " + size_text(uri.size()) + " exceeds the limit of " + size_text(kMaxDataUriBytes);
        } else {
          estimate_.add(path + " (data URI)", 3 * data_uri_decoded_bytes(uri, *payload));
        }
        continue;
      }
      const ResolvedUri file = resolve_file_uri(uri, path + ".uri");
      const std::optional<uint64_t> size = regular_file_size(file.path);
      if (!size) {
        image_problems_[i] = "file '" + uri + "' not found";
      } else if (*size > kMaxImageBytes) {
        image_problems_[i] = "file '" + uri + "' of " + size_text(*size) + " is too large";
      } else {
        approve(file, *size);
        estimate_.add(path + " ('" + uri + "')", 2 * *size);  // tinygltf's read and the kept copy
      }
    }
  }

  // ---- tinygltf -----------------------------------------------------------------------------------------------

  void parse_with_tinygltf(const std::vector<uint8_t>& bytes, const GlbChunks* glb) {
    tinygltf::TinyGLTF parser;
    parser.SetFsCallbacks({&fs_file_exists, &fs_expand_path, &fs_read_file, &fs_write_file, &access_});
    parser.SetImageLoader(&keep_encoded_image, nullptr);
    std::string err, warnings;
    bool ok = false;
    try {
      if (glb) {
        ok = parser.LoadBinaryFromMemory(&model_, &err, &warnings, bytes.data(), glb->length, base_dir(),
                                         tinygltf::REQUIRE_VERSION);
      } else {
        ok = parser.LoadASCIIFromString(&model_, &err, &warnings, reinterpret_cast<const char*>(bytes.data()),
                                        static_cast<unsigned int>(bytes.size()), base_dir(), tinygltf::REQUIRE_VERSION);
      }
    } catch (const std::exception& e) {
      fail("", std::string("tinygltf failed: ") + e.what());
    }
    if (!access_.refusal.empty()) fail("", access_.refusal);
    if (!ok) {
      while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
      std::replace(err.begin(), err.end(), '\n', ';');
      fail("", "tinygltf cannot read the file: " + err);
    }
  }

  /// tinygltf's buffers must be what the pre-check saw (a file may change in between).
  void check_buffers_after_parse() const {
    if (model_.buffers.size() != buffer_lengths_.size()) fail("buffers", "tinygltf read a different number of buffers");
    for (size_t i = 0; i < model_.buffers.size(); ++i) {
      if (model_.buffers[i].data.size() != buffer_lengths_[i]) fail(at("buffers", i), "buffer changed while loading");
    }
  }

  // ---- Accessors -------------------------------------------------------------------------------------------------

  /// Checks accessor `index` (used at `use`) against its buffer view, buffer and sparse storage, and that its
  /// type is one of `types`: after this, every element can be read without a further check.
  AccessorView view_accessor(int index, std::initializer_list<int> types, const std::string& use) const {
    if (index < 0 || static_cast<size_t>(index) >= model_.accessors.size()) {
      fail(use, "accessor " + std::to_string(index) + " does not exist (" + std::to_string(model_.accessors.size()) +
                    " accessors)");
    }
    const tinygltf::Accessor& accessor = model_.accessors[index];
    const std::string path = at("accessors", index);
    const std::string used = " (used as " + use + ")";
    AccessorView view;
    view.index = index;
    view.component_type = accessor.componentType;
    const int csize = component_bytes(accessor.componentType);
    if (csize == 0) fail(path + ".componentType", std::to_string(accessor.componentType) + " is not a glTF component type" + used);
    if (std::find(types.begin(), types.end(), accessor.type) == types.end()) {
      fail(path + ".type", std::string("is ") + type_name(accessor.type) + ", expected " + type_name(*types.begin()) + used);
    }
    view.components = type_components(accessor.type);
    view.normalized = accessor.normalized;
    if (view.normalized && (accessor.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                            accessor.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
      fail(path + ".normalized", "must not be true for float or 32-bit components" + used);
    }
    view.count = accessor.count;
    if (view.count == 0) fail(path + ".count", "must be at least 1" + used);
    const uint64_t element = uint64_t(csize) * view.components;
    if (accessor.bufferView >= 0) {
      const auto [data, length, stride] = buffer_view(accessor.bufferView, path + ".bufferView", used);
      view.stride = stride ? stride : element;
      if (view.stride < element) {
        fail(path, "byteStride " + std::to_string(view.stride) + " of " + at("bufferViews", accessor.bufferView) +
                       " is smaller than the " + std::to_string(element) + "-byte element" + used);
      }
      if (!elements_fit(accessor.byteOffset, view.stride, view.count, element, length)) {
        fail(path, "byteOffset " + std::to_string(accessor.byteOffset) + " + stride " + std::to_string(view.stride) +
                       " × (count " + std::to_string(view.count) + " − 1) + element " + std::to_string(element) +
                       " exceeds the " + std::to_string(length) + " bytes of " + at("bufferViews", accessor.bufferView) + used);
      }
      view.data = data + accessor.byteOffset;
    } else if (accessor.bufferView != -1) {
      fail(path + ".bufferView", "buffer view " + std::to_string(accessor.bufferView) + " does not exist" + used);
    } else {
      view.stride = element;
    }
    if (accessor.sparse.isSparse) {
      const auto& sparse = accessor.sparse;
      const std::string sparse_path = path + ".sparse";
      if (sparse.count < 1 || static_cast<size_t>(sparse.count) > view.count) {
        fail(sparse_path + ".count", std::to_string(sparse.count) + " is not in [1, count " + std::to_string(view.count) + "]" + used);
      }
      view.sparse_count = static_cast<size_t>(sparse.count);
      view.sparse_index_type = sparse.indices.componentType;
      if (view.sparse_index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          view.sparse_index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          view.sparse_index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        fail(sparse_path + ".indices.componentType", "must be an unsigned byte, short or int" + used);
      }
      const auto place = [&](int view_index, int offset, uint64_t bytes_each, const std::string& where) {
        const auto [data, length, stride] = buffer_view(view_index, where + ".bufferView", used);
        (void)stride;  // sparse storage is tightly packed whatever the view says
        if (offset < 0 || !elements_fit(static_cast<uint64_t>(offset), bytes_each, view.sparse_count, bytes_each, length)) {
          fail(where, std::to_string(view.sparse_count) + " entries of " + std::to_string(bytes_each) + " bytes at byteOffset " +
                          std::to_string(offset) + " exceed the " + std::to_string(length) + " bytes of " +
                          at("bufferViews", view_index) + used);
        }
        return data + offset;
      };
      view.sparse_indices = place(sparse.indices.bufferView, sparse.indices.byteOffset,
                                  component_bytes(view.sparse_index_type), sparse_path + ".indices");
      view.sparse_values = place(sparse.values.bufferView, sparse.values.byteOffset, element, sparse_path + ".values");
    }
    return view;
  }

  struct ViewBytes {
    const uint8_t* data;
    uint64_t length;
    uint64_t stride;
  };

  /// A buffer view's bytes, re-checked against the buffer tinygltf holds.
  ViewBytes buffer_view(int index, const std::string& location, const std::string& used) const {
    if (index < 0 || static_cast<size_t>(index) >= model_.bufferViews.size()) {
      fail(location, "buffer view " + std::to_string(index) + " does not exist" + used);
    }
    const tinygltf::BufferView& view = model_.bufferViews[index];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model_.buffers.size()) {
      fail(at("bufferViews", index) + ".buffer", "buffer does not exist" + used);
    }
    const std::vector<unsigned char>& data = model_.buffers[view.buffer].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) {
      fail(at("bufferViews", index), "runs past the end of its buffer" + used);
    }
    return {data.data() + view.byteOffset, view.byteLength, view.byteStride};
  }

  /// Calls store(element, component, value) for every component of every element, base data then sparse
  /// substitutions; sparse indices are checked against the count as they are read.
  template <class Store>
  void read_accessor(const AccessorView& a, Store&& store) const {
    const size_t csize = static_cast<size_t>(component_bytes(a.component_type));
    for (size_t i = 0; i < a.count; ++i) {
      const uint8_t* element = a.data ? a.data + i * a.stride : nullptr;
      for (int c = 0; c < a.components; ++c) {
        store(i, c, element ? read_component(element + c * csize, a.component_type, a.normalized) : 0.0);
      }
    }
    const size_t isize = static_cast<size_t>(component_bytes(a.sparse_index_type));
    const size_t element_bytes = csize * static_cast<size_t>(a.components);
    for (size_t k = 0; k < a.sparse_count; ++k) {
      const double target = read_component(a.sparse_indices + k * isize, a.sparse_index_type, false);
      if (target >= static_cast<double>(a.count)) {
        fail(at("accessors", a.index) + ".sparse.indices", "entry " + std::to_string(k) + " names element " +
                                                              std::to_string(static_cast<uint64_t>(target)) +
                                                              " of only " + std::to_string(a.count));
      }
      const size_t i = static_cast<size_t>(target);
      for (int c = 0; c < a.components; ++c) {
        store(i, c, read_component(a.sparse_values + k * element_bytes + c * csize, a.component_type, a.normalized));
      }
    }
  }

  // ---- The node graph --------------------------------------------------------------------------------------------

  /// The node's local transform: its matrix, or T·R·S (glTF 2.0 spec §3.5.3), checked for size and finiteness.
  glm::dmat4 local_transform(size_t n) const {
    const tinygltf::Node& node = model_.nodes[n];
    const std::string path = at("nodes", n);
    const auto numbers = [&](const std::vector<double>& v, size_t size, const char* key) {
      if (v.size() != size) {
        fail(path + "." + key, std::to_string(size) + " numbers expected, got " + std::to_string(v.size()));
      }
      for (double x : v) {
        if (!std::isfinite(x)) fail(path + "." + key, "is not finite");
      }
    };
    glm::dmat4 m(1.0);
    if (!node.matrix.empty()) {
      numbers(node.matrix, 16, "matrix");
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[4 * c + r];  // column-major, as glTF stores it
      }
      return m;
    }
    glm::dmat4 t(1.0), r(1.0), s(1.0);
    if (!node.translation.empty()) {
      numbers(node.translation, 3, "translation");
      t[3] = glm::dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
    }
    if (!node.rotation.empty()) {
      numbers(node.rotation, 4, "rotation");
      // glTF stores (x, y, z, w); glm's quaternion constructor takes w first.
      glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      const double length = glm::length(q);
      if (!(length > 0.0)) fail(path + ".rotation", "is not a unit quaternion (length 0)");
      r = glm::mat4_cast(q / length);
    }
    if (!node.scale.empty()) {
      numbers(node.scale, 3, "scale");
      s = glm::scale(glm::dmat4(1.0), glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
    }
    return t * r * s;
  }

  /// The scene's nodes with world transforms, after refusing child indices out of range, nodes with two parents,
  /// cycles and scene roots that are not roots. Iterative: a deep hierarchy cannot exhaust the stack.
  std::vector<NodeVisit> visit_scene() {
    const size_t count = model_.nodes.size();
    std::vector<int> parent(count, -1);
    for (size_t n = 0; n < count; ++n) {
      const auto& children = model_.nodes[n].children;
      for (size_t c = 0; c < children.size(); ++c) {
        const int child = children[c];
        const std::string where = at(at("nodes", n) + ".children", c);
        if (child < 0 || static_cast<size_t>(child) >= count) {
          fail(where, "node " + std::to_string(child) + " does not exist (" + std::to_string(count) + " nodes)");
        }
        if (static_cast<size_t>(child) == n) fail(where, "node " + std::to_string(n) + " is its own child (a cycle)");
        if (parent[child] >= 0) {
          fail(where, "node " + std::to_string(child) + " already has parent node " + std::to_string(parent[child]) +
                          " (a node may have one parent)");
        }
        parent[child] = static_cast<int>(n);
      }
    }
    // With one parent each, a cycle is a parent chain that returns to itself: walk each chain once.
    std::vector<uint32_t> walk(count, 0);  // 0 = not yet seen; otherwise the walk that saw it (kDone = ends at a root)
    constexpr uint32_t kDone = 0xffffffffu;
    for (size_t start = 0; start < count; ++start) {
      const uint32_t id = static_cast<uint32_t>(start + 1);
      std::vector<size_t> chain;
      int n = static_cast<int>(start);
      while (n >= 0 && walk[n] == 0) {
        walk[n] = id;
        chain.push_back(static_cast<size_t>(n));
        n = parent[n];
      }
      if (n >= 0 && walk[n] == id) fail(at("nodes", n) + ".children", "the node hierarchy has a cycle through node " + std::to_string(n));
      for (size_t c : chain) walk[c] = kDone;
    }

    // The scene: the option's, the file's default, else the first; without scenes, every root node.
    std::vector<int> roots;
    int chosen = options_.gltf_scene >= 0 ? options_.gltf_scene : model_.defaultScene;
    if (options_.gltf_scene >= 0 && static_cast<size_t>(options_.gltf_scene) >= model_.scenes.size()) {
      fail("scenes", "scene " + std::to_string(options_.gltf_scene) + " requested, but the file has " +
                         std::to_string(model_.scenes.size()));
    }
    if (chosen >= 0 && static_cast<size_t>(chosen) >= model_.scenes.size()) {
      fail("scene", "default scene " + std::to_string(chosen) + " does not exist (" + std::to_string(model_.scenes.size()) + " scenes)");
    }
    if (chosen < 0 && !model_.scenes.empty()) chosen = 0;
    if (chosen >= 0) {
      const auto& nodes = model_.scenes[chosen].nodes;
      std::set<int> seen;
      for (size_t i = 0; i < nodes.size(); ++i) {
        const std::string where = at(at("scenes", chosen) + ".nodes", i);
        const int n = nodes[i];
        if (n < 0 || static_cast<size_t>(n) >= count) fail(where, "node " + std::to_string(n) + " does not exist");
        if (parent[n] >= 0) fail(where, "node " + std::to_string(n) + " is not a root (its parent is node " + std::to_string(parent[n]) + ")");
        if (!seen.insert(n).second) fail(where, "node " + std::to_string(n) + " is listed twice");
        roots.push_back(n);
      }
    } else {
      if (count > 0) warn("scenes", "the file has no scenes; showing every root node");
      for (size_t n = 0; n < count; ++n) {
        if (parent[n] < 0) roots.push_back(static_cast<int>(n));
      }
    }

    std::vector<NodeVisit> visits;
    std::vector<NodeVisit> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, local_transform(*it)});
    while (!stack.empty()) {
      const NodeVisit visit = stack.back();
      stack.pop_back();
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) {
          if (!std::isfinite(visit.world[c][r])) fail(at("nodes", visit.node), "its world transform is not finite");
        }
      }
      visits.push_back(visit);
      const auto& children = model_.nodes[visit.node].children;
      for (auto it = children.rbegin(); it != children.rend(); ++it) {
        stack.push_back({*it, visit.world * local_transform(*it)});
      }
    }
    return visits;
  }

  // ---- Planning: everything checked and sized before anything big is allocated ----------------------------------

  void plan(const std::vector<NodeVisit>& visits) {
    mesh_plans_.resize(model_.meshes.size());
    for (const NodeVisit& visit : visits) {
      const tinygltf::Node& node = model_.nodes[visit.node];
      const std::string path = at("nodes", visit.node);
      if (node.skin >= 0 && !warned_skins_) {
        warn(path + ".skin", "skins are not supported: skinned meshes render in their bind pose");
        warned_skins_ = true;
      }
      if (node.mesh < -1 || node.mesh >= static_cast<int>(model_.meshes.size())) {
        fail(path + ".mesh", "mesh " + std::to_string(node.mesh) + " does not exist (" +
                                 std::to_string(model_.meshes.size()) + " meshes)");
      }
      if (node.camera < -1 || node.camera >= static_cast<int>(model_.cameras.size())) {
        fail(path + ".camera", "camera " + std::to_string(node.camera) + " does not exist");
      }
      if (const tinygltf::Value* gpu = extension(node.extensions, "EXT_mesh_gpu_instancing")) {
        if (node.mesh < 0) {
          warn(path + ".extensions.EXT_mesh_gpu_instancing", "ignored on a node without a mesh");
        } else {
          plan_gpu_instancing(visit.node, *gpu);
        }
      }
      if (node.mesh < 0) continue;
      plan_mesh(node.mesh);
      const auto gpu = gpu_instance_count_.find(visit.node);
      const size_t copies = gpu == gpu_instance_count_.end() ? 1 : gpu->second;
      instance_count_ += copies * mesh_plans_[node.mesh].primitives.size();
    }
    estimate_.add("instances", instance_count_ * (sizeof(Instance) + 2 * kBvhBytesPerTriangle));

    // Materials of the planned primitives, and the images they need (probed for their decoded size).
    for (const MeshPlan& mesh : mesh_plans_) {
      for (const PrimitivePlan& primitive : mesh.primitives) plan_material(primitive.gltf_material);
    }
    for (const auto& [image, planned] : image_sizes_) {
      if (planned.width > 0) {
        const uint64_t texels = uint64_t(planned.width) * uint64_t(planned.height);
        estimate_.add(at("images", image) + " decoded", texels * (sizeof(Vec4) + 4 * uint64_t(planned.channels)));
      }
    }
  }

  void plan_gpu_instancing(int node, const tinygltf::Value& gpu) {
    const std::string path = at("nodes", node) + ".extensions.EXT_mesh_gpu_instancing.attributes";
    const tinygltf::Value* attributes = member(gpu, "attributes");
    if (!attributes || !attributes->IsObject()) fail(path, "missing or not an object");
    std::optional<size_t> count;
    std::array<const char*, 3> names = {"TRANSLATION", "ROTATION", "SCALE"};
    std::array<std::optional<AccessorView>, 3> views;
    for (size_t k = 0; k < names.size(); ++k) {
      const tinygltf::Value* index = member(*attributes, names[k]);
      if (!index) continue;
      if (!index->IsInt()) fail(path + "." + names[k], "is not an accessor index");
      const int type = k == 1 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
      views[k] = view_accessor(index->Get<int>(), {type}, path + "." + names[k]);
      if (count && *count != views[k]->count) {
        fail(path + "." + names[k], "count " + std::to_string(views[k]->count) + " differs from the other attributes' " +
                                        std::to_string(*count));
      }
      count = views[k]->count;
    }
    if (!count) {
      warn(path, "no TRANSLATION, ROTATION or SCALE: the extension is ignored");
      return;
    }
    gpu_views_[node] = views;
    gpu_instance_count_[node] = *count;
    estimate_.add(path, *count * sizeof(glm::dmat4));
  }

  void plan_mesh(int m) {
    MeshPlan& plan = mesh_plans_[m];
    if (plan.planned) return;
    plan.planned = true;
    const tinygltf::Mesh& mesh = model_.meshes[m];
    const std::string mesh_path = at("meshes", m);
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& primitive = mesh.primitives[p];
      PrimitivePlan prim;
      prim.path = at(mesh_path + ".primitives", p);
      prim.name = (mesh.name.empty() ? "mesh" + std::to_string(m) : mesh.name) +
                  (mesh.primitives.size() > 1 ? "/" + std::to_string(p) : "");
      prim.mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
      if (prim.mode > TINYGLTF_MODE_TRIANGLE_FAN) fail(prim.path + ".mode", std::to_string(prim.mode) + " is not a primitive mode");
      if (prim.mode < TINYGLTF_MODE_TRIANGLES) {
        if (!warned_lines_) warn(prim.path + ".mode", "points and lines are not rendered (skipped; further ones silently)");
        warned_lines_ = true;
        continue;
      }
      const auto attribute = [&](const char* name) -> std::optional<int> {
        const auto it = primitive.attributes.find(name);
        if (it == primitive.attributes.end()) return std::nullopt;
        return it->second;
      };
      const std::optional<int> position = attribute("POSITION");
      if (!position) {
        warn(prim.path + ".attributes", "no POSITION: the primitive is skipped");
        continue;
      }
      const std::string attributes = prim.path + ".attributes.";
      prim.position = view_accessor(*position, {TINYGLTF_TYPE_VEC3}, attributes + "POSITION");
      prim.vertex_count = prim.position.count;
      if (prim.vertex_count > UINT32_MAX) fail(attributes + "POSITION", "more than 2^32 − 1 vertices");
      const auto same_count = [&](const AccessorView& view, const std::string& name) {
        if (view.count != prim.vertex_count) {
          fail(attributes + name, "count " + std::to_string(view.count) + " differs from POSITION's " +
                                      std::to_string(prim.vertex_count));
        }
      };
      if (const std::optional<int> normal = attribute("NORMAL")) {
        prim.normal = view_accessor(*normal, {TINYGLTF_TYPE_VEC3}, attributes + "NORMAL");
        same_count(prim.normal, "NORMAL");
        prim.has_normal = true;
      }
      for (int set = 0; set < 2; ++set) {
        const std::string name = "TEXCOORD_" + std::to_string(set);
        if (const std::optional<int> uv = attribute(name.c_str())) {
          prim.uv[set] = view_accessor(*uv, {TINYGLTF_TYPE_VEC2}, attributes + name);
          same_count(prim.uv[set], name);
          prim.has_uv[set] = true;
        }
      }
      if (attribute("COLOR_0") && !warned_colors_) {
        warn(attributes + "COLOR_0", "vertex colours are not supported and are ignored");
        warned_colors_ = true;
      }
      if (!primitive.targets.empty() && !warned_targets_) {
        warn(prim.path + ".targets", "morph targets are not supported: meshes render unmorphed");
        warned_targets_ = true;
      }
      if (primitive.indices >= 0) {
        prim.indices = view_accessor(primitive.indices, {TINYGLTF_TYPE_SCALAR}, prim.path + ".indices");
        if (prim.indices.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT ||
            prim.indices.component_type == TINYGLTF_COMPONENT_TYPE_BYTE ||
            prim.indices.component_type == TINYGLTF_COMPONENT_TYPE_SHORT) {
          fail(prim.path + ".indices", "indices must be unsigned bytes, shorts or ints");
        }
        prim.indexed = true;
        prim.sequence_length = prim.indices.count;
      } else if (primitive.indices != -1) {
        fail(prim.path + ".indices", "accessor " + std::to_string(primitive.indices) + " does not exist");
      } else {
        prim.sequence_length = prim.vertex_count;
      }
      // Triangles per topology (glTF 2.0 spec §3.7.2.1): a list uses 3 per triangle, strips and fans n − 2.
      if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
        prim.triangle_count = prim.sequence_length / 3;
        if (prim.sequence_length % 3) {
          warn(prim.path, std::to_string(prim.sequence_length) + " vertices do not make whole triangles; the last " +
                              std::to_string(prim.sequence_length % 3) + " are ignored");
        }
      } else {
        prim.triangle_count = prim.sequence_length >= 3 ? prim.sequence_length - 2 : 0;
      }
      if (prim.triangle_count == 0) {
        warn(prim.path, "has no triangles: skipped");
        continue;
      }
      prim.gltf_material = primitive.material;
      if (primitive.material < -1 || primitive.material >= static_cast<int>(model_.materials.size())) {
        fail(prim.path + ".material", "material " + std::to_string(primitive.material) + " does not exist (" +
                                          std::to_string(model_.materials.size()) + " materials)");
      }
      const uint64_t vertex_bytes = sizeof(Vec3) * (prim.has_normal ? 2 : 1) +
                                    sizeof(Vec2) * ((prim.has_uv[0] ? 1 : 0) + (prim.has_uv[1] ? 1 : 0));
      estimate_.add(prim.path + " vertices", prim.vertex_count * vertex_bytes);
      estimate_.add(prim.path + " indices", prim.triangle_count * 3 * sizeof(uint32_t) +
                                                (prim.indexed ? prim.sequence_length * sizeof(uint32_t) : 0));
      estimate_.add(prim.path + " BVH", prim.triangle_count * kBvhBytesPerTriangle);
      plan.primitives.push_back(std::move(prim));
    }
  }

  // ---- Materials (DESIGN.md §6) ---------------------------------------------------------------------------------

  /// A finite number from an extension object, `fallback` when absent; an error when present but not a number.
  double number(const tinygltf::Value& object, const char* key, double fallback, const std::string& path) const {
    const tinygltf::Value* v = member(object, key);
    if (!v) return fallback;
    if (!v->IsNumber() || !std::isfinite(v->GetNumberAsDouble())) fail(path + "." + key, "is not a finite number");
    return v->GetNumberAsDouble();
  }

  /// A fixed-size array of finite numbers from an extension object, `fallback` when absent.
  template <size_t N>
  std::array<double, N> numbers(const tinygltf::Value& object, const char* key, std::array<double, N> fallback,
                                const std::string& path) const {
    const tinygltf::Value* v = member(object, key);
    if (!v) return fallback;
    if (!v->IsArray() || v->ArrayLen() != N) fail(path + "." + key, std::to_string(N) + " numbers expected");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) {
      const tinygltf::Value& x = v->Get(static_cast<int>(i));
      if (!x.IsNumber() || !std::isfinite(x.GetNumberAsDouble())) fail(path + "." + key, "is not an array of finite numbers");
      out[i] = x.GetNumberAsDouble();
    }
    return out;
  }

  void check_finite(const std::vector<double>& values, const std::string& path) const {
    for (double v : values) {
      if (!std::isfinite(v)) fail(path, "is not finite");
    }
  }

  /// Resolves a textureInfo: texture → image and sampler (wrap modes), texCoord, KHR_texture_transform.
  /// Returns nothing (with a warning) when the texture cannot be used; errors on malformed references.
  std::optional<TexturePlan> plan_texture(const tinygltf::TextureInfo& info, const std::string& path,
                                          const std::string& material_name) {
    if (info.index < 0) return std::nullopt;
    if (static_cast<size_t>(info.index) >= model_.textures.size()) {
      fail(path + ".index", "texture " + std::to_string(info.index) + " does not exist (" +
                                std::to_string(model_.textures.size()) + " textures)");
    }
    const tinygltf::Texture& texture = model_.textures[info.index];
    const std::string texture_path = at("textures", info.index);
    if (texture.source < 0) {
      warn(texture_path, "no image phongrt can read (only PNG/JPEG/... sources); " + material_name + " renders without it");
      return std::nullopt;
    }
    if (static_cast<size_t>(texture.source) >= model_.images.size()) {
      fail(texture_path + ".source", "image " + std::to_string(texture.source) + " does not exist");
    }
    TexturePlan plan;
    plan.image = texture.source;
    if (texture.sampler >= 0) {
      if (static_cast<size_t>(texture.sampler) >= model_.samplers.size()) {
        fail(texture_path + ".sampler", "sampler " + std::to_string(texture.sampler) + " does not exist");
      }
      const tinygltf::Sampler& sampler = model_.samplers[texture.sampler];
      const std::string sampler_path = at("samplers", texture.sampler);
      plan.ref.wrap_s = wrap_mode(sampler.wrapS, sampler_path + ".wrapS");
      plan.ref.wrap_t = wrap_mode(sampler.wrapT, sampler_path + ".wrapT");
      // A ray samples a point, with no footprint to tell magnification from minification: magFilter decides
      // (NEAREST: pixel art and lookup tables stay crisp).
      if (sampler.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST) plan.ref.filter = TextureFilter::nearest;
    } else if (texture.sampler != -1) {
      fail(texture_path + ".sampler", "sampler " + std::to_string(texture.sampler) + " does not exist");
    }
    int texcoord = info.texCoord;
    if (const tinygltf::Value* transform = extension(info.extensions, "KHR_texture_transform")) {
      const std::string tt = path + ".extensions.KHR_texture_transform";
      const auto offset = numbers<2>(*transform, "offset", {0.0, 0.0}, tt);
      const double rotation = number(*transform, "rotation", 0.0, tt);
      const auto scale = numbers<2>(*transform, "scale", {1.0, 1.0}, tt);
      if (const tinygltf::Value* set = member(*transform, "texCoord")) {
        if (!set->IsInt()) fail(tt + ".texCoord", "is not an integer");
        texcoord = set->Get<int>();
      }
      // uv' = T·R·S·(u, v, 1) (KHR_texture_transform). The rotation turns uv counter-clockwise as seen in uv
      // space, whose v axis points down: u' = cos·u + sin·v, v' = −sin·u + cos·v. This is what the Khronos
      // sample viewer, three.js and Babylon.js compute and the TextureTransformTest sample model checks; the
      // README's GLSL listing has the opposite sign (glTF issue #1563, still open).
      const float c = static_cast<float>(std::cos(rotation)), s = static_cast<float>(std::sin(rotation));
      const Mat3 translation(1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, static_cast<float>(offset[0]), static_cast<float>(offset[1]), 1.0f);
      const Mat3 rotate(c, -s, 0.0f, s, c, 0.0f, 0.0f, 0.0f, 1.0f);  // columns, as GLSL's mat3()
      const Mat3 scaling(static_cast<float>(scale[0]), 0.0f, 0.0f, 0.0f, static_cast<float>(scale[1]), 0.0f, 0.0f, 0.0f, 1.0f);
      plan.ref.uv_transform = translation * rotate * scaling;
    }
    if (texcoord < 0 || texcoord > 1) {
      warn(path + ".texCoord", "TEXCOORD_" + std::to_string(texcoord) + " is not supported (only 0 and 1); " +
                                   material_name + " renders without the texture");
      return std::nullopt;
    }
    plan.ref.texcoord = texcoord;
    if (!probe_image(plan.image, material_name)) return std::nullopt;
    return plan;
  }

  WrapMode wrap_mode(int gl_wrap, const std::string& path) {
    switch (gl_wrap) {
      case TINYGLTF_TEXTURE_WRAP_REPEAT: return WrapMode::repeat;
      case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return WrapMode::clamp_to_edge;
      case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return WrapMode::mirrored_repeat;
      default:
        warn(path, std::to_string(gl_wrap) + " is not a wrap mode; using REPEAT");
        return WrapMode::repeat;
    }
  }

  /// True when image `i` has bytes OpenImageIO can read; its size goes to the estimate. Warns once per image.
  bool probe_image(int i, const std::string& material_name) {
    auto it = image_sizes_.find(i);
    if (it == image_sizes_.end()) {
      TextureSize size;
      const tinygltf::Image& image = model_.images[i];
      const std::string label = at("images", i);
      std::string problem = static_cast<size_t>(i) < image_problems_.size() ? image_problems_[i] : "";
      if (problem.empty() && image.image.empty()) problem = "no image data";
      if (problem.empty()) {
        try {
          size = probe_texture(std::span<const uint8_t>(image.image.data(), image.image.size()), label);
        } catch (const Error& e) {
          problem = "cannot be decoded (" + e.message() + ")";
        }
      }
      if (!problem.empty()) {
        warn(label, problem + "; " + material_name + " and any other material using it render without it");
      }
      it = image_sizes_.emplace(i, size).first;
    }
    return it->second.width > 0;
  }

  /// The phongrt material for glTF material `m` (−1: the spec's default material), converted once.
  uint32_t plan_material(int m) {
    if (const auto it = material_index_.find(m); it != material_index_.end()) return it->second;
    static const tinygltf::Material kDefault;  // glTF's defaults: base colour 1, metallic 1, roughness 1
    const tinygltf::Material& source = m >= 0 ? model_.materials[m] : kDefault;
    const std::string path = m >= 0 ? at("materials", m) : "default material";
    Material material;
    material.name = m < 0 ? "default" : (source.name.empty() ? "material" + std::to_string(m) : source.name);
    const std::string label = path + (source.name.empty() ? "" : " ('" + source.name + "')");

    const tinygltf::PbrMetallicRoughness& pbr = source.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() != 4) fail(path + ".pbrMetallicRoughness.baseColorFactor", "4 numbers expected");
    check_finite(pbr.baseColorFactor, path + ".pbrMetallicRoughness.baseColorFactor");
    if (!std::isfinite(pbr.metallicFactor)) fail(path + ".pbrMetallicRoughness.metallicFactor", "is not finite");
    if (!std::isfinite(pbr.roughnessFactor)) fail(path + ".pbrMetallicRoughness.roughnessFactor", "is not finite");
    const auto unit = [](double v) { return static_cast<float>(std::clamp(v, 0.0, 1.0)); };
    const Color base(unit(pbr.baseColorFactor[0]), unit(pbr.baseColorFactor[1]), unit(pbr.baseColorFactor[2]));
    const float metallic = unit(pbr.metallicFactor), roughness = unit(pbr.roughnessFactor);

    // KHR_materials_specular scales the dielectric F0: 0.04 → specularFactor · min(0.04 · specularColorFactor, 1)
    // (its fresnel_mix at normal incidence, with KHR_materials_ior's default IOR 1.5); metals are unaffected.
    Color dielectric_f0(0.04f);
    if (const tinygltf::Value* specular = extension(source.extensions, "KHR_materials_specular")) {
      const std::string sp = path + ".extensions.KHR_materials_specular";
      const double factor = std::max(0.0, number(*specular, "specularFactor", 1.0, sp));
      const auto color = numbers<3>(*specular, "specularColorFactor", {1.0, 1.0, 1.0}, sp);
      for (int c = 0; c < 3; ++c) {
        dielectric_f0[c] = static_cast<float>(factor * std::min(0.04 * std::max(color[c], 0.0), 1.0));
      }
      if (member(*specular, "specularTexture") || member(*specular, "specularColorTexture")) {
        warn(sp, "specular textures are not supported; the factors are used");
      }
    }
    // Metallic-roughness → Phong (DESIGN.md §6): kd = base·(1 − m), ks = mix(F0, base, m).
    material.base_color = base;
    material.diffuse = base * (1.0f - metallic);
    material.specular = dielectric_f0 * (1.0f - metallic);
    material.specular_tint = base * metallic;
    // Blinn-Phong exponent from roughness (blinn_exponent_from_roughness: α = roughness², n = 2/α² − 2).
    material.shininess = blinn_exponent_from_roughness(roughness);
    material.shininess_model = ReflectionModel::blinn_phong;
    // A metallic-roughness texture makes the same mapping per texel (evaluate_material).
    material.metallic_roughness.metallic = metallic;
    material.metallic_roughness.roughness = roughness;
    material.metallic_roughness.dielectric_f0 = dielectric_f0;

    // Emission: emissiveFactor × KHR_materials_emissive_strength (× the emissive texture).
    std::vector<double> emissive = source.emissiveFactor.empty() ? std::vector<double>{0, 0, 0} : source.emissiveFactor;
    if (emissive.size() != 3) fail(path + ".emissiveFactor", "3 numbers expected");
    check_finite(emissive, path + ".emissiveFactor");
    double strength = 1.0;
    if (const tinygltf::Value* ext = extension(source.extensions, "KHR_materials_emissive_strength")) {
      strength = number(*ext, "emissiveStrength", 1.0, path + ".extensions.KHR_materials_emissive_strength");
      if (strength < 0.0) fail(path + ".extensions.KHR_materials_emissive_strength.emissiveStrength", "is negative");
    }
    material.emission = Color(static_cast<float>(std::max(emissive[0], 0.0) * strength),
                              static_cast<float>(std::max(emissive[1], 0.0) * strength),
                              static_cast<float>(std::max(emissive[2], 0.0) * strength));

    material.alpha = unit(pbr.baseColorFactor[3]);
    if (source.alphaMode == "MASK") {
      material.alpha_mode = AlphaMode::mask;
      if (!std::isfinite(source.alphaCutoff) || source.alphaCutoff < 0.0) fail(path + ".alphaCutoff", "is not a number ≥ 0");
      material.alpha_cutoff = static_cast<float>(source.alphaCutoff);
    } else if (source.alphaMode == "BLEND") {
      material.alpha_mode = AlphaMode::blend;
      warn(label, "alphaMode BLEND is rendered opaque (phongrt has no transparency)");
    } else if (source.alphaMode != "OPAQUE") {
      warn(path + ".alphaMode", "'" + source.alphaMode + "' is not an alpha mode; rendered OPAQUE");
    }
    material.double_sided = source.doubleSided;
    // Not read (phongrt shades with the interpolated vertex normals and has no baked occlusion): say so once each.
    if (source.normalTexture.index >= 0) {
      warn(path + ".normalTexture", "normal maps are not supported: shading uses the interpolated vertex normals");
    }
    if (source.occlusionTexture.index >= 0) warn(path + ".occlusionTexture", "occlusion maps are not supported and are ignored");

    const uint32_t index = static_cast<uint32_t>(materials_.size());
    // Slots in Material::texture_refs() order: base colour and emissive (sRGB), metallic-roughness (linear).
    std::array<std::optional<TexturePlan>, 3> textures = {
        plan_texture(pbr.baseColorTexture, path + ".pbrMetallicRoughness.baseColorTexture", label),
        plan_texture(source.emissiveTexture, path + ".emissiveTexture", label),
        plan_texture(pbr.metallicRoughnessTexture, path + ".pbrMetallicRoughness.metallicRoughnessTexture", label)};
    materials_.push_back(std::move(material));
    material_textures_.push_back(textures);
    material_index_.emplace(m, index);
    return index;
  }

  // ---- Building ------------------------------------------------------------------------------------------------

  void build(const std::vector<NodeVisit>& visits) {
    build_textures_and_materials();
    for (const NodeVisit& visit : visits) {
      const tinygltf::Node& node = model_.nodes[visit.node];
      if (node.mesh >= 0) add_mesh_instances(visit, node);
      if (node.camera >= 0) add_camera(visit, node);
      if (const tinygltf::Value* light = extension(node.extensions, "KHR_lights_punctual")) add_light(visit, *light);
    }
  }

  void build_textures_and_materials() {
    // Each image is decoded once per way it is used: colour slots sRGB-decoded, metallic-roughness linear.
    std::map<std::pair<int, bool>, int> texture_of_image;  // (image, srgb) → texture, or −1: undecodable
    const auto texture_for = [&](int image, bool srgb) {
      const auto [it, inserted] = texture_of_image.try_emplace({image, srgb}, -1);
      if (!inserted) return it->second;
      const auto size = image_sizes_.find(image);
      if (size == image_sizes_.end() || size->second.width <= 0) return -1;
      const tinygltf::Image& source = model_.images[image];
      const std::string label = at("images", image);
      try {
        Texture texture = decode_texture(std::span<const uint8_t>(source.image.data(), source.image.size()), label, srgb);
        texture.name = !source.name.empty() ? source.name : (!source.uri.empty() && source.uri.rfind("data:", 0) != 0 ? source.uri : label);
        it->second = static_cast<int>(scene_.textures.size());
        scene_.textures.push_back(std::move(texture));
      } catch (const Error& e) {
        warn(label, "cannot be decoded (" + e.message() + "); materials using it render without it");
      }
      return it->second;
    };
    for (size_t m = 0; m < materials_.size(); ++m) {
      const std::array<TextureRef*, 3> refs = materials_[m].texture_refs();
      for (size_t slot = 0; slot < refs.size(); ++slot) {
        const std::optional<TexturePlan>& plan = material_textures_[m][slot];
        if (!plan) continue;
        const int texture = texture_for(plan->image, /*srgb=*/slot != 2);
        if (texture < 0) continue;
        *refs[slot] = plan->ref;
        refs[slot]->texture = texture;
      }
    }
    model_.images.clear();  // the encoded bytes are no longer needed
    scene_.materials = std::move(materials_);
  }

  /// Reads and triangulates one planned primitive (indices are checked against the vertex count here).
  Mesh build_mesh(const PrimitivePlan& plan) const {
    Mesh mesh;
    mesh.name = plan.name;
    mesh.material = material_index_.at(plan.gltf_material);
    mesh.positions.resize(plan.vertex_count);
    read_accessor(plan.position, [&](size_t i, int c, double v) { mesh.positions[i][c] = static_cast<float>(v); });
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      if (!is_finite(mesh.positions[i])) {
        fail(plan.path + ".attributes.POSITION", "vertex " + std::to_string(i) + " of " +
                                                     at("accessors", plan.position.index) + " is not finite");
      }
    }
    if (plan.has_normal) {
      mesh.normals.resize(plan.vertex_count);
      read_accessor(plan.normal, [&](size_t i, int c, double v) { mesh.normals[i][c] = static_cast<float>(v); });
    }
    for (int set = 0; set < 2; ++set) {
      if (!plan.has_uv[set]) continue;
      mesh.uvs[set].resize(plan.vertex_count);
      read_accessor(plan.uv[set], [&](size_t i, int c, double v) { mesh.uvs[set][i][c] = static_cast<float>(v); });
    }
    std::vector<uint32_t> sequence;
    if (plan.indexed) {
      sequence.resize(plan.sequence_length);
      read_accessor(plan.indices, [&](size_t i, int, double v) {
        if (v >= static_cast<double>(plan.vertex_count)) {
          fail(plan.path + ".indices", "index " + std::to_string(static_cast<uint64_t>(v)) + " at position " +
                                           std::to_string(i) + " is out of range (" + std::to_string(plan.vertex_count) +
                                           " vertices)");
        }
        sequence[i] = static_cast<uint32_t>(v);
      });
    }
    const auto vertex = [&](size_t k) { return plan.indexed ? sequence[k] : static_cast<uint32_t>(k); };
    mesh.indices.reserve(3 * plan.triangle_count);
    for (size_t t = 0; t < plan.triangle_count; ++t) {
      // glTF 2.0 spec §3.7.2.1: list p_t = {v_3t, v_3t+1, v_3t+2}; strip p_t = {v_t, v_t+(1+t%2), v_t+(2−t%2)}
      // (every other triangle swaps two vertices so all keep one orientation); fan p_t = {v_t+1, v_t+2, v_0}.
      if (plan.mode == TINYGLTF_MODE_TRIANGLES) {
        mesh.indices.insert(mesh.indices.end(), {vertex(3 * t), vertex(3 * t + 1), vertex(3 * t + 2)});
      } else if (plan.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        mesh.indices.insert(mesh.indices.end(), {vertex(t), vertex(t + 1 + t % 2), vertex(t + 2 - t % 2)});
      } else {
        mesh.indices.insert(mesh.indices.end(), {vertex(t + 1), vertex(t + 2), vertex(0)});
      }
    }
    return mesh;
  }

  /// The instance transforms of EXT_mesh_gpu_instancing: T·R·S per instance, applied in the node's space.
  std::vector<glm::dmat4> gpu_transforms(int node) const {
    const auto& views = gpu_views_.at(node);
    const size_t count = gpu_instance_count_.at(node);
    std::vector<glm::dvec3> translation(count, glm::dvec3(0.0)), scale(count, glm::dvec3(1.0));
    std::vector<glm::dvec4> rotation(count, glm::dvec4(0.0, 0.0, 0.0, 1.0));
    if (views[0]) read_accessor(*views[0], [&](size_t i, int c, double v) { translation[i][c] = v; });
    if (views[1]) read_accessor(*views[1], [&](size_t i, int c, double v) { rotation[i][c] = v; });
    if (views[2]) read_accessor(*views[2], [&](size_t i, int c, double v) { scale[i][c] = v; });
    std::vector<glm::dmat4> transforms(count);
    for (size_t i = 0; i < count; ++i) {
      const glm::dvec4 q = rotation[i];
      const double length = glm::length(q);
      if (!(length > 0.0) || !std::isfinite(length) || !std::isfinite(glm::dot(translation[i], scale[i]))) {
        fail(at("nodes", node) + ".extensions.EXT_mesh_gpu_instancing", "instance " + std::to_string(i) +
                                                                            " has a degenerate or non-finite transform");
      }
      glm::dmat4 m = glm::mat4_cast(glm::dquat(q.w, q.x, q.y, q.z) / length);
      m = glm::translate(glm::dmat4(1.0), translation[i]) * m * glm::scale(glm::dmat4(1.0), scale[i]);
      transforms[i] = m;
    }
    return transforms;
  }

  void add_mesh_instances(const NodeVisit& visit, const tinygltf::Node& node) {
    MeshPlan& plan = mesh_plans_[node.mesh];
    if (plan.primitives.empty()) return;
    if (plan.scene_meshes.empty()) {
      for (const PrimitivePlan& primitive : plan.primitives) {
        plan.scene_meshes.push_back(static_cast<uint32_t>(scene_.meshes.size()));
        scene_.meshes.push_back(build_mesh(primitive));
      }
    }
    const std::string& mesh_name = model_.meshes[node.mesh].name;
    const uint32_t object = static_cast<uint32_t>(scene_.objects.size());
    scene_.objects.push_back(!node.name.empty() ? node.name : !mesh_name.empty() ? mesh_name : "node" + std::to_string(visit.node));
    std::vector<glm::dmat4> transforms{visit.world};
    if (gpu_views_.count(visit.node)) {
      transforms = gpu_transforms(visit.node);
      for (glm::dmat4& t : transforms) t = visit.world * t;
    }
    bool warned_singular = false;
    for (const glm::dmat4& world : transforms) {
      const Mat4 world_from_object(world);
      // A zero (or, in float, subnormal) determinant has no inverse for the normal matrix.
      const float det = glm::determinant(Mat3(world_from_object));
      if (!std::isnormal(det) || !is_finite(Vec3(world_from_object[3]))) {
        if (!warned_singular) warn(at("nodes", visit.node), "a transform with zero scale hides its mesh");
        warned_singular = true;
        continue;
      }
      for (const uint32_t mesh : plan.scene_meshes) scene_.instances.push_back(make_instance(mesh, object, world_from_object));
    }
  }

  void add_camera(const NodeVisit& visit, const tinygltf::Node& node) {
    const tinygltf::Camera& source = model_.cameras[node.camera];
    const std::string path = at("cameras", node.camera);
    Camera camera;
    camera.name = !source.name.empty() ? source.name : !node.name.empty() ? node.name : "camera" + std::to_string(node.camera);
    camera.world_from_camera = rigid_camera_transform(Mat4(visit.world));
    const auto finite = [&](double v, const std::string& key) {
      if (!std::isfinite(v)) fail(path + key, "is not finite");
      return v;
    };
    if (source.type == "orthographic") {
      const tinygltf::OrthographicCamera& o = source.orthographic;
      const double xmag = finite(o.xmag, ".orthographic.xmag"), ymag = finite(o.ymag, ".orthographic.ymag");
      if (xmag == 0.0 || ymag == 0.0) fail(path + ".orthographic", "xmag and ymag must not be zero");
      camera.projection = Projection::orthographic;
      camera.xmag = static_cast<float>(std::abs(xmag));
      camera.ymag = static_cast<float>(std::abs(ymag));
      camera.znear = static_cast<float>(finite(o.znear, ".orthographic.znear"));
      camera.zfar = static_cast<float>(finite(o.zfar, ".orthographic.zfar"));
      if (camera.znear < 0.0f || !(camera.zfar > camera.znear)) fail(path + ".orthographic", "needs 0 ≤ znear < zfar");
    } else {
      const tinygltf::PerspectiveCamera& p = source.perspective;
      const double yfov = finite(p.yfov, ".perspective.yfov");
      if (!(yfov > 0.0 && yfov < kPi)) fail(path + ".perspective.yfov", "must lie in (0, π)");
      camera.yfov_radians = static_cast<float>(yfov);
      const double aspect = finite(p.aspectRatio, ".perspective.aspectRatio");
      if (aspect < 0.0) fail(path + ".perspective.aspectRatio", "is negative");
      if (aspect > 0.0) camera.aspect = static_cast<float>(aspect);
      camera.znear = static_cast<float>(finite(p.znear, ".perspective.znear"));
      if (!(camera.znear > 0.0f)) fail(path + ".perspective.znear", "must be positive");
      const double zfar = finite(p.zfar, ".perspective.zfar");  // 0: absent, an infinite projection
      if (zfar != 0.0 && !(zfar > p.znear)) fail(path + ".perspective.zfar", "must exceed znear");
      camera.zfar = zfar == 0.0 ? kInfinity : static_cast<float>(zfar);
    }
    scene_.cameras.push_back(std::move(camera));
  }

  void add_light(const NodeVisit& visit, const tinygltf::Value& reference) {
    const std::string ref_path = at("nodes", visit.node) + ".extensions.KHR_lights_punctual.light";
    const tinygltf::Value* index = member(reference, "light");
    if (!index || !index->IsInt()) fail(ref_path, "missing or not an integer");
    const int i = index->Get<int>();
    if (i < 0 || static_cast<size_t>(i) >= model_.lights.size()) {
      fail(ref_path, "light " + std::to_string(i) + " does not exist (" + std::to_string(model_.lights.size()) + " lights)");
    }
    const tinygltf::Light& source = model_.lights[i];
    const std::string path = at("extensions.KHR_lights_punctual.lights", i);
    Light light;
    light.name = source.name.empty() ? "light" + std::to_string(i) : source.name;
    if (!source.color.empty()) {
      if (source.color.size() != 3) fail(path + ".color", "3 numbers expected");
      check_finite(source.color, path + ".color");
      light.color = Color(static_cast<float>(std::max(source.color[0], 0.0)), static_cast<float>(std::max(source.color[1], 0.0)),
                          static_cast<float>(std::max(source.color[2], 0.0)));
    }
    if (!std::isfinite(source.intensity) || source.intensity < 0.0) fail(path + ".intensity", "is not a number ≥ 0");
    light.intensity = static_cast<float>(source.intensity);
    if (!std::isfinite(source.range) || source.range < 0.0) fail(path + ".range", "is not a positive number");
    light.range = static_cast<float>(source.range);  // 0: absent, no range window
    light.attenuation = Attenuation::gltf;
    // The light sits at the node's origin and shines along its −Z (KHR_lights_punctual).
    const Mat4 world(visit.world);
    const Vec3 position = transform_point(world, Vec3(0.0f));
    const Vec3 direction = safe_normalize(transform_vector(world, Vec3(0.0f, 0.0f, -1.0f)), Vec3(0.0f, 0.0f, -1.0f));
    if (source.type == "point") {
      light.shape = PointLight{position, 0.0f};
    } else if (source.type == "directional") {
      light.shape = DirectionalLight{direction, 0.0f};
    } else if (source.type == "spot") {
      const double inner = source.spot.innerConeAngle, outer = source.spot.outerConeAngle;
      if (!std::isfinite(inner) || !std::isfinite(outer) || inner < 0.0 || inner > outer || outer > kPi / 2 + 1e-6) {
        fail(path + ".spot", "needs 0 ≤ innerConeAngle ≤ outerConeAngle ≤ π/2");
      }
      SpotLight spot;
      spot.position = position;
      spot.direction = direction;
      spot.inner_cone_radians = static_cast<float>(inner);
      spot.outer_cone_radians = static_cast<float>(outer);
      spot.falloff = SpotFalloff::gltf;
      light.shape = spot;
    } else {
      warn(path + ".type", "'" + source.type + "' is not a light type; the light is skipped");
      return;
    }
    scene_.lights.push_back(std::move(light));
  }

  const std::string& path_;
  const LoadOptions& options_;
  AllocationEstimate estimate_;
  FileAccess access_;
  std::vector<uint64_t> buffer_lengths_, view_lengths_;
  std::vector<std::string> image_problems_;
  tinygltf::Model model_;
  std::vector<MeshPlan> mesh_plans_;
  std::map<int, std::array<std::optional<AccessorView>, 3>> gpu_views_;
  std::map<int, size_t> gpu_instance_count_;
  uint64_t instance_count_ = 0;
  std::map<int, uint32_t> material_index_;
  std::vector<Material> materials_;
  std::vector<std::array<std::optional<TexturePlan>, 3>> material_textures_;
  std::map<int, TextureSize> image_sizes_;
  bool warned_lines_ = false, warned_colors_ = false, warned_skins_ = false, warned_targets_ = false;
  Scene scene_;
};

}  // namespace

Scene load_gltf(const std::string& path, const LoadOptions& options) { return GltfLoader(path, options).load(); }

}  // namespace phongrt
