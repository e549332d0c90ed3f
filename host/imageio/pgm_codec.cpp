// PGM (netpbm greymap), binary P5 and ASCII P2: maxval up to 255 gives 8-bit pixels, above it
// 16-bit (stored big-endian in P5). Values are kept as stored, not rescaled to the maxval.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include "imageio/codecs.h"

namespace goniocal::imageio::detail {
namespace {

class Header {
 public:
  Header(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  // The next whitespace-separated decimal number; '#' starts a comment up to the line's end.
  long long number(const char* what) {
    skip_space();
    long long value = 0;
    std::size_t digits = 0;
    for (; pos_ < bytes_.size() && bytes_[pos_] >= '0' && bytes_[pos_] <= '9'; ++pos_, ++digits)
      if (value <= (1LL << 32)) value = value * 10 + (bytes_[pos_] - '0');
    if (digits == 0) refuse(name_, std::string("PGM: no ") + what + " at byte " + std::to_string(pos_));
    return value;
  }
  // P5's data start after exactly one whitespace byte following the maxval.
  std::size_t data_start() {
    if (pos_ >= bytes_.size() || !is_space(bytes_[pos_])) refuse(name_, "PGM: no whitespace after the maxval");
    return pos_ + 1;
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
  void skip_space() {
    while (pos_ < bytes_.size()) {
      if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else if (is_space(bytes_[pos_])) {
        ++pos_;
      } else {
        return;
      }
    }
  }
  std::string_view bytes_;
  const std::string& name_;
  std::size_t pos_ = 2;  // after the magic
};

template <typename T>
void store(cv::Mat& image, std::size_t index, long long value) {
  image.ptr<T>(int(index / std::size_t(image.cols)))[index % std::size_t(image.cols)] = T(value);
}

}  // namespace

bool is_pgm(std::string_view bytes) { return bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '5' || bytes[1] == '2'); }

cv::Mat decode_pgm(std::string_view bytes, const std::string& name) {
  Header header(bytes, name);
  const long long width = header.number("width"), height = header.number("height"), maxval = header.number("maxval");
  if (maxval < 1 || maxval > 65535) refuse(name, "PGM: maxval " + std::to_string(maxval) + " (1 to 65535 expected)");
  const bool wide = maxval > 255;
  check_dimensions(name, width, height, 1, wide ? 2 : 1);
  const std::size_t count = std::size_t(width) * std::size_t(height);
  if (bytes[1] == '5') {
    const std::size_t start = header.data_start(), need = count * (wide ? 2 : 1);
    if (bytes.size() - std::min(start, bytes.size()) < need)
      refuse(name, "PGM: " + std::to_string(need) + " bytes of pixels expected, the file has " +
                       std::to_string(bytes.size() - std::min(start, bytes.size())));
  } else if (bytes.size() < count) {  // every ASCII value takes a byte at least
    refuse(name, "PGM: " + std::to_string(count) + " pixel values expected in " + std::to_string(bytes.size()) + " bytes");
  }
  cv::Mat image(int(height), int(width), wide ? CV_16UC1 : CV_8UC1);
  if (bytes[1] == '5') {
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data() + header.data_start());
    for (int y = 0; y < image.rows; ++y) {
      if (!wide) {
        std::memcpy(image.ptr(y), p + std::size_t(y) * std::size_t(width), std::size_t(width));
        continue;
      }
      auto* row = image.ptr<std::uint16_t>(y);
      const std::uint8_t* in = p + std::size_t(y) * std::size_t(width) * 2;
      for (int x = 0; x < image.cols; ++x) row[x] = std::uint16_t(in[2 * x] << 8 | in[2 * x + 1]);
    }
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      const long long value = header.number("pixel value");
      if (value > maxval) refuse(name, "PGM: pixel " + std::to_string(i) + " is " + std::to_string(value) + ", above the maxval");
      if (wide) store<std::uint16_t>(image, i, value);
      else store<std::uint8_t>(image, i, value);
    }
  }
  return image;
}

std::string encode_pgm_bytes(const cv::Mat& image) {
  const bool wide = image.depth() == CV_16U;
  std::string out = "P5\n" + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n" + (wide ? "65535" : "255") + "\n";
  const std::size_t header = out.size(), row_bytes = std::size_t(image.cols) * (wide ? 2 : 1);
  out.resize(header + row_bytes * std::size_t(image.rows));
  auto* p = reinterpret_cast<std::uint8_t*>(out.data() + header);
  for (int y = 0; y < image.rows; ++y, p += row_bytes) {
    if (!wide) {
      std::memcpy(p, image.ptr(y), row_bytes);
      continue;
    }
    const auto* row = image.ptr<std::uint16_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      p[2 * x] = std::uint8_t(row[x] >> 8);
      p[2 * x + 1] = std::uint8_t(row[x] & 0xff);
    }
  }
  return out;
}

}  // namespace goniocal::imageio::detail
