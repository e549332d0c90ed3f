#include "imageio/image_codec.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include "imageio/codecs.h"
#include "io/atomic_file.h"
#include "io/error.h"

namespace goniocal::imageio {
namespace detail {

void check_dimensions(const std::string& name, long long width, long long height, int channels, int bytes_per_sample) {
  if (width <= 0 || height <= 0) refuse(name, "image of " + std::to_string(width) + "x" + std::to_string(height) + " pixels");
  if (width > (1LL << 24) || height > (1LL << 24) ||
      static_cast<unsigned long long>(width) * static_cast<unsigned long long>(height) * unsigned(channels) * unsigned(bytes_per_sample) > kMaxPixelBytes)
    refuse(name, "image of " + std::to_string(width) + "x" + std::to_string(height) + " pixels is over the 1 GiB limit");
}

void refuse(const std::string& name, const std::string& detail) {
  throw Error(ErrorKind::bad_input, name + ": not a readable image (" + detail + ")");
}

}  // namespace detail

namespace {

void check_encodable(const cv::Mat& image, const std::string& what) {
  if (image.empty() || (image.depth() != CV_8U && image.depth() != CV_16U) || image.channels() > 4)
    throw Error(ErrorKind::internal, what + ": only non-empty 8- or 16-bit images of 1 to 4 channels can be written");
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace

cv::Mat decode_image(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(ErrorKind::bad_input, name + ": empty file, not an image");
  if (detail::is_png(bytes)) return detail::decode_png(bytes, name);
  if (detail::is_tiff(bytes)) return detail::decode_tiff(bytes, name);
  if (detail::is_pgm(bytes)) return detail::decode_pgm(bytes, name);
  if (detail::is_jpeg(bytes)) return detail::decode_jpeg(bytes, name);
  detail::refuse(name, "PNG, TIFF, PGM or JPEG expected");
}

cv::Mat read_image(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(ErrorKind::bad_input, name + ": no such image file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, name + ": cannot open: " + std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(ErrorKind::bad_input, name + ": cannot read: " + std::strerror(errno));
  return decode_image(bytes, name);
}

std::string encode_png(const cv::Mat& image) {
  check_encodable(image, "PNG");
  return detail::encode_png_bytes(image);
}

void write_image(const std::filesystem::path& path, const cv::Mat& image) {
  const std::string ext = lower_extension(path);
  check_encodable(image, path.string());
  std::string bytes;
  if (ext == ".png") {
    bytes = detail::encode_png_bytes(image);
  } else if (ext == ".tif" || ext == ".tiff") {
    bytes = detail::encode_tiff_bytes(image);
  } else if (ext == ".pgm" && image.channels() == 1) {
    bytes = detail::encode_pgm_bytes(image);
  } else {
    throw Error(ErrorKind::io, path.string() + ": cannot write a " + std::to_string(image.channels()) +
                                   "-channel image as '" + ext + "' (.png, .tif, .tiff or single-channel .pgm)");
  }
  io::write_file_atomically(path, bytes);
}

}  // namespace goniocal::imageio
