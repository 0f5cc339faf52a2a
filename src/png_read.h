// png_read.h — PNG decoding by libpng with its errors and warnings kept from stderr (private to the library).
// OpenImageIO's PNG reader lets libpng's default error handler print "libpng error: …" before its own error; PNG
// textures (texture_io) and the images read_image reads (image_io) are decoded here instead, so that a corrupt one
// gives exactly one line: phongrt's.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace phongrt::png_read {

/// True when `bytes` start with PNG's signature.
bool is_png(std::span<const uint8_t> bytes);

/// True when the file at `path` starts with PNG's magic number, "\x89PNG" (false when it cannot be read). A file
/// whose signature is broken past those four bytes is a PNG that read_header rejects.
bool is_png_file(const std::string& path);

/// A PNG's samples as OpenImageIO's reader gives them: palette expanded to RGB, transparency (tRNS) to an alpha
/// channel, 1-, 2- and 4-bit grey to 8 bits, interlacing undone; 8 or 16 bits a sample (native byte order), rows top
/// to bottom, channels interleaved (grey, grey+alpha, RGB or RGBA). No gamma or colour transform.
struct Samples {
  int width = 0, height = 0, channels = 0;
  bool sixteen_bit = false;
  std::vector<uint8_t> bytes;  // width · height · channels samples of 1 or 2 bytes
};

/// The size and channel count of an image, from its header.
struct Header {
  int width = 0, height = 0, channels = 0;
  bool sixteen_bit = false;
};

/// Where a PNG is read from: `bytes` in memory, or (`bytes` empty) the file at `path`, streamed. `label` names it in
/// errors.
struct Input {
  std::span<const uint8_t> bytes;
  std::string path;
  std::string label;
};

/// Throws Error(label, "", "cannot decode PNG: <libpng's message>") for a PNG that libpng rejects, and
/// Error(label, "", "cannot read image: <reason>") for a file that cannot be opened.
Header read_header(const Input& input);

/// The samples; throws like read_header. (Callers that limit an image's size read its header first.)
Samples read_samples(const Input& input);

/// The samples as floats, width · height · channels of them written to `out`, by OpenImageIO's own conversion
/// (integers scaled to [0, 1]): the values its PNG reader gives.
void convert_to_float(const Samples& samples, float* out);

}  // namespace phongrt::png_read
