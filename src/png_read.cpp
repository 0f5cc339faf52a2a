// png_read.cpp — PNG decoding by libpng, its messages kept from stderr (png_read.h).
#include "png_read.h"

#include "phongrt/error.h"

#include <OpenImageIO/imageio.h>
#include <png.h>

#include <bit>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>

namespace phongrt::png_read {
namespace {

// What libpng's callbacks read and write. Plain data only: libpng leaves a stage by longjmp (below), which must not
// cross anything with a destructor.
struct Source {
  const uint8_t* data = nullptr;  // bytes in memory, or
  size_t size = 0, at = 0;
  std::FILE* file = nullptr;  // a file, read as libpng asks
  char message[256] = {};
};

// libpng's error handler: keeps the message (instead of printing it) and leaves the stage.
void on_error(png_structp png, png_const_charp message) {
  auto* source = static_cast<Source*>(png_get_error_ptr(png));
  std::snprintf(source->message, sizeof source->message, "%s", message ? message : "unknown error");
  png_longjmp(png, 1);
}

// Warnings (an ICC profile libpng dislikes, a chunk it skips) leave the image decodable: not reported.
void on_warning(png_structp, png_const_charp) {}

// The next `count` bytes of the source into `out`; false when it has fewer.
bool take(Source& source, png_bytep out, size_t count) {
  if (source.file) return std::fread(out, 1, count, source.file) == count;
  if (count > source.size - source.at) return false;
  std::memcpy(out, source.data + source.at, count);
  source.at += count;
  return true;
}

void on_read(png_structp png, png_bytep out, size_t count) {
  if (!take(*static_cast<Source*>(png_get_io_ptr(png)), out, count)) png_error(png, "the data ends early");
}

// The two stages that call into libpng, each with its own setjmp and only plain locals: false when libpng reported
// an error (the message is in the source).
bool read_info(png_structp png, png_infop info, Header* header) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  const int colour = png_get_color_type(png, info), depth = png_get_bit_depth(png, info);
  // OpenImageIO's reader's transforms: every image becomes grey, grey+alpha, RGB or RGBA of 8 or 16 bits.
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  header->width = static_cast<int>(png_get_image_width(png, info));
  header->height = static_cast<int>(png_get_image_height(png, info));
  header->channels = png_get_channels(png, info);
  header->sixteen_bit = png_get_bit_depth(png, info) == 16;
  return true;
}

bool read_rows(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  return true;
}

// libpng's read and info structures and the file read, closed with their owner.
struct Handles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  std::FILE* file = nullptr;

  Handles() = default;
  ~Handles() {
    png_destroy_read_struct(&png, &info, nullptr);
    if (file) std::fclose(file);
  }
  Handles(const Handles&) = delete;
  Handles& operator=(const Handles&) = delete;
};

// A libpng read of one image, its header read.
struct Reader {
  Source source;
  Handles handles;  // a member: destroyed when the constructor throws
  Header header;

  explicit Reader(const Input& input) : label_(input.label) {
    if (input.bytes.empty()) {
      handles.file = std::fopen(input.path.c_str(), "rb");
      if (!handles.file) throw Error(label_, "", std::string("cannot read image: ") + std::strerror(errno));
      source.file = handles.file;
    } else {
      source.data = input.bytes.data();
      source.size = input.bytes.size();
    }
    uint8_t signature[8];
    if (!take(source, signature, sizeof signature) || !is_png(signature)) fail("not a PNG signature");
    handles.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &source, on_error, on_warning);
    if (handles.png) handles.info = png_create_info_struct(handles.png);
    if (!handles.png || !handles.info) fail("out of memory");
    png_set_read_fn(handles.png, &source, on_read);
    png_set_sig_bytes(handles.png, sizeof signature);
    if (!read_info(handles.png, handles.info, &header)) fail(source.message);
    if (header.width <= 0 || header.height <= 0 || header.channels < 1 || header.channels > 4) {
      fail("unsupported layout");
    }
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw Error(label_, "", "cannot decode PNG: " + message);
  }

 private:
  std::string label_;
};

}  // namespace

bool is_png(std::span<const uint8_t> bytes) { return bytes.size() >= 8 && png_sig_cmp(bytes.data(), 0, 8) == 0; }

bool is_png_file(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return false;
  uint8_t magic[4] = {};
  const bool png = std::fread(magic, 1, sizeof magic, file) == sizeof magic && magic[0] == 0x89 && magic[1] == 'P' &&
                   magic[2] == 'N' && magic[3] == 'G';
  std::fclose(file);
  return png;
}

Header read_header(const Input& input) { return Reader(input).header; }

Samples read_samples(const Input& input) {
  Reader reader(input);
  const Header& h = reader.header;
  const size_t row_bytes = png_get_rowbytes(reader.handles.png, reader.handles.info);
  if (row_bytes != static_cast<size_t>(h.width) * h.channels * (h.sixteen_bit ? 2 : 1)) {
    reader.fail("unexpected row size");
  }
  Samples samples;
  samples.width = h.width, samples.height = h.height, samples.channels = h.channels;
  samples.sixteen_bit = h.sixteen_bit;
  samples.bytes.resize(row_bytes * h.height);
  std::vector<png_bytep> rows(h.height);
  for (int y = 0; y < h.height; ++y) rows[y] = samples.bytes.data() + y * row_bytes;
  if (!read_rows(reader.handles.png, rows.data())) reader.fail(reader.source.message);
  return samples;
}

void convert_to_float(const Samples& samples, float* out) {
  const size_t count = static_cast<size_t>(samples.width) * samples.height * samples.channels;
  OIIO::convert_pixel_values(samples.sixteen_bit ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8,
                             samples.bytes.data(), OIIO::TypeDesc::FLOAT, out, static_cast<int>(count));
}

}  // namespace phongrt::png_read
