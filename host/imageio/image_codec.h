// Image files without OpenCV's imgcodecs (whose Debian build links GDAL and ~114 more shared
// libraries into every program that uses it): PNG and TIFF through libpng and libtiff, binary and
// ASCII PGM by hand, JPEG (reading only: camera photos) through libjpeg-turbo. Pixels are 8- or 16-bit; colour comes back in OpenCV's BGR(A) order.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace goniocal::imageio {

// Decodes a PNG, TIFF, PGM or JPEG file (recognised by its first bytes, not its name) as stored: 1
// (grey), 2 (grey + alpha), 3 (BGR) or 4 (BGRA) channels of CV_8U or CV_16U; palettes and
// sub-byte depths are expanded to 8 bits. Throws Error(bad_input) naming the file when it is
// missing, empty, of another format, damaged or too large (over 2^30 bytes of pixels).
cv::Mat read_image(const std::filesystem::path& path);

// The same from bytes in memory; `name` goes into the error messages.
cv::Mat decode_image(const std::string& bytes, const std::string& name);

// PNG of a CV_8U or CV_16U image of 1, 2, 3 (BGR) or 4 (BGRA) channels, at zlib's fastest level
// (what cv::imencode(".png") did). Throws Error(internal) for another type.
std::string encode_png(const cv::Mat& image);

// Writes the image atomically as PNG, TIFF (LZW) or binary PGM, chosen by the extension (.png,
// .tif/.tiff, .pgm; PGM takes one channel only). Throws Error(io) when it cannot be written.
void write_image(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace goniocal::imageio
