#include "camera/pixel_format.h"

#include <array>
#include <cstring>

#include "io/error.h"

namespace goniocal::camera {
namespace {

constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
  return std::uint32_t(std::uint8_t(a)) | std::uint32_t(std::uint8_t(b)) << 8 |
         std::uint32_t(std::uint8_t(c)) << 16 | std::uint32_t(std::uint8_t(d)) << 24;
}

struct FormatInfo {
  PixelFormat format;
  const char* genicam;
  std::uint32_t fourcc;
  int bits;
};

constexpr std::array<FormatInfo, 9> formats{{
    {PixelFormat::mono8, "Mono8", fourcc('G', 'R', 'E', 'Y'), 8},
    {PixelFormat::mono10, "Mono10", fourcc('Y', '1', '0', ' '), 10},
    {PixelFormat::mono12, "Mono12", fourcc('Y', '1', '2', ' '), 12},
    {PixelFormat::mono16, "Mono16", fourcc('Y', '1', '6', ' '), 16},
    {PixelFormat::mono10_packed, "Mono10Packed", 0, 10},
    {PixelFormat::mono12_packed, "Mono12Packed", 0, 12},
    {PixelFormat::mono10p, "Mono10p", 0, 10},
    {PixelFormat::mono12p, "Mono12p", 0, 12},
    {PixelFormat::yuyv, "YUV422_YUYV_Packed", fourcc('Y', 'U', 'Y', 'V'), 8},
}};

const FormatInfo& info_of(PixelFormat format) {
  for (const auto& f : formats)
    if (f.format == format) return f;
  throw Error(ErrorKind::internal, "pixel format without a table entry");
}

// Decodes `count` consecutive pixels starting at `in` into `out`.
void decode_run(PixelFormat format, const std::uint8_t* in, std::size_t count, std::uint16_t* out) {
  switch (format) {
    case PixelFormat::mono10:
    case PixelFormat::mono12:
    case PixelFormat::mono16:
      for (std::size_t i = 0; i < count; ++i) out[i] = std::uint16_t(in[2 * i] | in[2 * i + 1] << 8);
      return;
    case PixelFormat::mono12_packed:  // GigE Vision: [p0 11:4] [p1 3:0 | p0 3:0] [p1 11:4]
    case PixelFormat::mono10_packed:  // GigE Vision: [p0 9:2] [p1 1:0 @4 | p0 1:0 @0] [p1 9:2]
      for (std::size_t i = 0; i < count; ++i) {
        const std::uint8_t* group = in + 3 * (i / 2);
        const bool second = i % 2;
        const std::uint8_t high = group[second ? 2 : 0];
        const std::uint8_t low = std::uint8_t(second ? group[1] >> 4 : group[1] & 0x0f);
        out[i] = format == PixelFormat::mono12_packed ? std::uint16_t(high << 4 | low)
                                                      : std::uint16_t(high << 2 | (low & 0x3));
      }
      return;
    case PixelFormat::mono10p:  // PFNC: a little-endian bit stream, pixel i at bit 10 i
    case PixelFormat::mono12p: {
      const int bits = format == PixelFormat::mono10p ? 10 : 12;
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t bit = i * bits;
        const std::size_t byte = bit / 8;
        const unsigned shift = bit % 8;
        const unsigned word = in[byte] | (shift + bits > 8 ? in[byte + 1] << 8 : 0) |
                              (shift + bits > 16 ? in[byte + 2] << 16 : 0);
        out[i] = std::uint16_t((word >> shift) & ((1u << bits) - 1));
      }
      return;
    }
    case PixelFormat::mono8:
    case PixelFormat::yuyv:
      break;
  }
  throw Error(ErrorKind::internal, "decode_run called for an 8-bit format");
}

std::size_t run_bytes(PixelFormat format, std::size_t pixels) {
  switch (format) {
    case PixelFormat::mono8: return pixels;
    case PixelFormat::yuyv: return 2 * pixels;
    case PixelFormat::mono10:
    case PixelFormat::mono12:
    case PixelFormat::mono16: return 2 * pixels;
    case PixelFormat::mono10_packed:
    case PixelFormat::mono12_packed: return 3 * ((pixels + 1) / 2);
    case PixelFormat::mono10p: return (pixels * 10 + 7) / 8;
    case PixelFormat::mono12p: return (pixels * 12 + 7) / 8;
  }
  return 0;
}

}  // namespace

std::string to_string(PixelFormat format) { return info_of(format).genicam; }

std::optional<PixelFormat> pixel_format_from_genicam(const std::string& name) {
  for (const auto& f : formats)
    if (name == f.genicam) return f.format;
  return std::nullopt;
}

std::optional<PixelFormat> pixel_format_from_fourcc(std::uint32_t code) {
  for (const auto& f : formats)
    if (f.fourcc && f.fourcc == code) return f.format;
  return std::nullopt;
}

std::uint32_t fourcc_of(PixelFormat format) { return info_of(format).fourcc; }
int significant_bits(PixelFormat format) { return info_of(format).bits; }
std::size_t packed_row_bytes(PixelFormat format, int width) { return run_bytes(format, std::size_t(width)); }

cv::Mat unpack_pixels(PixelFormat format, std::span<const std::uint8_t> data, int width, int height,
                      std::size_t row_stride) {
  if (width <= 0 || height <= 0)
    throw Error(ErrorKind::bad_input, "frame of " + std::to_string(width) + "x" + std::to_string(height) + " pixels");
  // Without an explicit stride the frame is one continuous run (how GenICam packs bit formats).
  const bool continuous = row_stride == 0;
  const std::size_t pixels = std::size_t(width) * std::size_t(height);
  const std::size_t needed = continuous ? run_bytes(format, pixels)
                                        : row_stride * std::size_t(height - 1) + run_bytes(format, std::size_t(width));
  if (!continuous && row_stride < run_bytes(format, std::size_t(width)))
    throw Error(ErrorKind::bad_input, "row stride " + std::to_string(row_stride) + " is shorter than one " +
                                          to_string(format) + " row of " + std::to_string(width) + " pixels");
  if (data.size() < needed)
    throw Error(ErrorKind::bad_input, to_string(format) + " frame of " + std::to_string(width) + "x" +
                                          std::to_string(height) + " needs " + std::to_string(needed) +
                                          " bytes; the buffer holds " + std::to_string(data.size()));
  const bool eight_bit = format == PixelFormat::mono8 || format == PixelFormat::yuyv;
  cv::Mat image(height, width, eight_bit ? CV_8U : CV_16U);
  const int rows = continuous ? 1 : height;
  const std::size_t run = continuous ? pixels : std::size_t(width);
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* in = data.data() + std::size_t(r) * row_stride;
    if (format == PixelFormat::mono8) {
      std::memcpy(image.data + std::size_t(r) * run, in, run);
    } else if (format == PixelFormat::yuyv) {
      std::uint8_t* out = image.data + std::size_t(r) * run;
      for (std::size_t i = 0; i < run; ++i) out[i] = in[2 * i];  // Y0 U Y1 V: luma at even bytes
    } else {
      decode_run(format, in, run, reinterpret_cast<std::uint16_t*>(image.data) + std::size_t(r) * run);
    }
  }
  return image;
}

}  // namespace goniocal::camera
