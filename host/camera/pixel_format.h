// Pixel formats of monochrome cameras and their conversion into CV_8U / CV_16U images.
// Names follow GenICam's PFNC (Mono12p = LSB-first bit packing) and GigE Vision 1.x
// (Mono12Packed = two pixels in three bytes, high bits first) and V4L2 fourccs for capture devices.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>

namespace goniocal::camera {

enum class PixelFormat {
  mono8,           // GenICam Mono8, V4L2 GREY
  mono10,          // 16-bit little-endian container, V4L2 Y10
  mono12,          // 16-bit little-endian container, V4L2 Y12
  mono16,          // V4L2 Y16
  mono10_packed,   // GigE Vision Mono10Packed: 2 pixels in 3 bytes
  mono12_packed,   // GigE Vision Mono12Packed: 2 pixels in 3 bytes
  mono10p,         // PFNC Mono10p: 4 pixels in 5 bytes, LSB first
  mono12p,         // PFNC Mono12p: 2 pixels in 3 bytes, LSB first
  yuyv,            // V4L2 YUYV 4:2:2: the luma bytes are the monochrome image
};

std::string to_string(PixelFormat format);  // the GenICam name ("Mono12Packed"; "YUV422_YUYV_Packed")
std::optional<PixelFormat> pixel_format_from_genicam(const std::string& name);
std::optional<PixelFormat> pixel_format_from_fourcc(std::uint32_t fourcc);
std::uint32_t fourcc_of(PixelFormat format);  // 0 for formats V4L2 does not name

int significant_bits(PixelFormat format);     // 8, 10, 12 or 16
// Bytes one row of `width` pixels occupies without padding.
std::size_t packed_row_bytes(PixelFormat format, int width);

// Converts one frame's bytes into an owned CV_8U (8-bit formats) or CV_16U image.
// `row_stride` is the bytes between rows (0 = packed_row_bytes). Throws Error(bad_input) when the
// buffer is smaller than the frame needs, naming sizes.
cv::Mat unpack_pixels(PixelFormat format, std::span<const std::uint8_t> data, int width, int height,
                      std::size_t row_stride = 0);

}  // namespace goniocal::camera
