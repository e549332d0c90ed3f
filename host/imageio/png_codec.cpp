// PNG through libpng. libpng reports errors by longjmp, so the functions that call it keep only
// trivially destructible locals between setjmp and the calls; the message is copied out.
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <new>
#include <vector>

#include "imageio/codecs.h"
#include "io/error.h"

namespace goniocal::imageio::detail {
namespace {

struct PngIo {
  const char* data = nullptr;
  std::size_t size = 0, offset = 0;
  std::string* out = nullptr;
  char message[200] = "";
};

void on_error(png_structp png, png_const_charp message) {
  auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
  std::snprintf(io->message, sizeof io->message, "PNG: %s", message);
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}  // damaged ancillary chunks are skipped quietly

void read_bytes(png_structp png, png_bytep into, png_size_t length) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (length > io->size - io->offset) png_error(png, "the file ends early");
  std::memcpy(into, io->data + io->offset, length);
  io->offset += length;
}

void write_bytes(png_structp png, png_bytep data, png_size_t length) {
  static_cast<PngIo*>(png_get_io_ptr(png))->out->append(reinterpret_cast<const char*>(data), length);
}

void flush_bytes(png_structp) {}

struct Header {
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0;
};

// Reads the header and sets the transforms: palette and sub-byte grey to 8 bits, 16-bit samples
// to host order, RGB to BGR.
bool read_header(png_structp png, png_infop info, Header& header) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  const int color_type = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (depth == 16) png_set_swap(png);
  if (color_type & PNG_COLOR_MASK_COLOR) png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  header.width = png_get_image_width(png, info);
  header.height = png_get_image_height(png, info);
  header.channels = png_get_channels(png, info);
  header.bit_depth = png_get_bit_depth(png, info);
  return true;
}

bool read_rows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

bool write_png(png_structp png, png_infop info, const Header& header, int color_type, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, header.width, header.height, header.bit_depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // cv::imencode(".png")'s defaults: sub filter, fastest zlib level, run-length strategy.
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, Z_RLE);
  png_write_info(png, info);
  if (header.bit_depth == 16) png_set_swap(png);
  if (color_type & PNG_COLOR_MASK_COLOR) png_set_bgr(png);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

std::vector<png_bytep> row_pointers(const cv::Mat& image) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.rows));
  for (int y = 0; y < image.rows; ++y) rows[std::size_t(y)] = const_cast<png_bytep>(image.ptr<uchar>(y));
  return rows;
}

}  // namespace

bool is_png(std::string_view bytes) { return bytes.size() >= 8 && png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) == 0; }

cv::Mat decode_png(std::string_view bytes, const std::string& name) {
  PngIo io;
  io.data = bytes.data();
  io.size = bytes.size();
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    refuse(name, "PNG: out of memory");
  }
  png_set_read_fn(png, &io, read_bytes);
  Header header;
  cv::Mat image;
  std::vector<png_bytep> rows;
  bool ok = read_header(png, info, header);
  if (ok) {
    try {
      check_dimensions(name, header.width, header.height, header.channels, header.bit_depth / 8);
    } catch (...) {
      png_destroy_read_struct(&png, &info, nullptr);
      throw;
    }
    image.create(int(header.height), int(header.width), CV_MAKETYPE(header.bit_depth == 16 ? CV_16U : CV_8U, header.channels));
    rows = row_pointers(image);
    ok = read_rows(png, info, rows.data());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) refuse(name, io.message);
  return image;
}

std::string encode_png_bytes(const cv::Mat& image) {
  static const int color_types[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGBA};
  std::string out;
  PngIo io;
  io.out = &out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::bad_alloc();
  }
  png_set_write_fn(png, &io, write_bytes, flush_bytes);
  const Header header{png_uint_32(image.cols), png_uint_32(image.rows), image.channels(), image.depth() == CV_16U ? 16 : 8};
  std::vector<png_bytep> rows = row_pointers(image);
  const bool ok = write_png(png, info, header, color_types[image.channels() - 1], rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(ErrorKind::internal, std::string("PNG encoding failed: ") + io.message);
  return out;
}

}  // namespace goniocal::imageio::detail
