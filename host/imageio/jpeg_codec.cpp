// JPEG files (decoding only: camera photos of a chessboard, e.g. OpenCV's own sample photos)
// through libjpeg(-turbo). Grey JPEGs come back as one channel, colour ones as BGR.
#include <csetjmp>
#include <cstdio>
#include <jpeglib.h>
#include <jerror.h>

#include "imageio/codecs.h"

namespace goniocal::imageio::detail {
namespace {

struct ErrorManager {
  jpeg_error_mgr base;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

[[noreturn]] void on_error(j_common_ptr info) {
  auto* errors = reinterpret_cast<ErrorManager*>(info->err);
  (*info->err->format_message)(info, errors->message);
  std::longjmp(errors->jump, 1);
}

// Nothing is printed. A file that ends before its image does (libjpeg would fill the rest with
// grey and carry on) is refused: a torn photo must not be measured.
void on_message(j_common_ptr info, int level) {
  if (level < 0 && info->err->msg_code == JWRN_JPEG_EOF) on_error(info);
}

}  // namespace

bool is_jpeg(std::string_view bytes) {
  return bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
         static_cast<unsigned char>(bytes[1]) == 0xD8 && static_cast<unsigned char>(bytes[2]) == 0xFF;
}

cv::Mat decode_jpeg(std::string_view bytes, const std::string& name) {
  jpeg_decompress_struct info{};
  ErrorManager errors{};
  info.err = jpeg_std_error(&errors.base);
  errors.base.error_exit = on_error;
  errors.base.emit_message = on_message;
  // Everything that must survive a longjmp lives outside this frame's automatic variables that
  // change after setjmp: the image is allocated before it and only written into afterwards.
  cv::Mat image;
  if (setjmp(errors.jump) != 0) {
    const std::string reason = errors.message;
    jpeg_destroy_decompress(&info);
    refuse(name, "JPEG: " + reason);
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&info, TRUE);
  const bool grey = info.jpeg_color_space == JCS_GRAYSCALE;
  info.out_color_space = grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(&info);
  const int channels = static_cast<int>(info.output_components);
  if (channels != (grey ? 1 : 3)) longjmp(errors.jump, 1);
  try {
    check_dimensions(name, info.output_width, info.output_height, channels, 1);
  } catch (...) {
    jpeg_destroy_decompress(&info);
    throw;
  }
  image.create(static_cast<int>(info.output_height), static_cast<int>(info.output_width), CV_8UC(channels));
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = image.ptr<unsigned char>(static_cast<int>(info.output_scanline));
    jpeg_read_scanlines(&info, &row, 1);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return image;
}

}  // namespace goniocal::imageio::detail
