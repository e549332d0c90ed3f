// The format codecs behind image_codec.h. Each decoder throws Error(bad_input) whose message
// starts with `name`; each encoder returns the file's bytes.
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace goniocal::imageio::detail {

// Decoded pixels are capped at 2^30 bytes: a few header bytes must not make us allocate more.
constexpr std::size_t kMaxPixelBytes = std::size_t(1) << 30;

// Throws unless width x height x channels x bytes_per_sample is positive and within the cap.
void check_dimensions(const std::string& name, long long width, long long height, int channels, int bytes_per_sample);

// name + ": not a readable image (" + detail + ")", as Error(bad_input).
[[noreturn]] void refuse(const std::string& name, const std::string& detail);

bool is_png(std::string_view bytes);
bool is_tiff(std::string_view bytes);
bool is_pgm(std::string_view bytes);
bool is_jpeg(std::string_view bytes);

cv::Mat decode_png(std::string_view bytes, const std::string& name);
cv::Mat decode_tiff(std::string_view bytes, const std::string& name);
cv::Mat decode_pgm(std::string_view bytes, const std::string& name);
cv::Mat decode_jpeg(std::string_view bytes, const std::string& name);  // 8-bit grey or BGR

// `image` is CV_8U or CV_16U with 1-4 channels (checked by the caller).
std::string encode_png_bytes(const cv::Mat& image);
std::string encode_tiff_bytes(const cv::Mat& image);
std::string encode_pgm_bytes(const cv::Mat& image);  // one channel

}  // namespace goniocal::imageio::detail
