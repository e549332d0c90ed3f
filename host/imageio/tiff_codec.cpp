// TIFF through libtiff, in memory. Grey, grey + alpha, RGB and RGBA of 8 or 16 bits per sample
// (stripped or tiled, any compression libtiff decodes) are read sample for sample; other
// photometric interpretations (palette, YCbCr, CMYK...) of 8 bits go through libtiff's RGBA
// reader. libtiff's messages go into the error, never to stderr.
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "imageio/codecs.h"
#include "io/error.h"

namespace goniocal::imageio::detail {
namespace {

// A seekable file in memory: reads from `in`, writes into `out`.
struct MemoryFile {
  std::string_view in;
  std::string* out = nullptr;
  std::size_t offset = 0;
  std::string message;
};

tmsize_t read_proc(thandle_t handle, void* into, tmsize_t size) {
  auto* f = static_cast<MemoryFile*>(handle);
  const std::size_t n = std::min<std::size_t>(std::size_t(size), f->in.size() - std::min(f->offset, f->in.size()));
  std::memcpy(into, f->in.data() + f->offset, n);
  f->offset += n;
  return tmsize_t(n);
}

tmsize_t write_proc(thandle_t handle, void* from, tmsize_t size) {
  auto* f = static_cast<MemoryFile*>(handle);
  if (!f->out) return 0;
  if (f->out->size() < f->offset + std::size_t(size)) f->out->resize(f->offset + std::size_t(size));
  std::memcpy(f->out->data() + f->offset, from, std::size_t(size));
  f->offset += std::size_t(size);
  return size;
}

toff_t size_of(const MemoryFile& f) { return f.out ? f.out->size() : f.in.size(); }

toff_t seek_proc(thandle_t handle, toff_t offset, int whence) {
  auto* f = static_cast<MemoryFile*>(handle);
  const toff_t base = whence == SEEK_CUR ? f->offset : whence == SEEK_END ? size_of(*f) : 0;
  f->offset = std::size_t(base + offset);
  return f->offset;
}

int close_proc(thandle_t) { return 0; }
toff_t size_proc(thandle_t handle) { return size_of(*static_cast<MemoryFile*>(handle)); }
int map_proc(thandle_t, void**, toff_t*) { return 0; }
void unmap_proc(thandle_t, void*, toff_t) {}

int on_error(TIFF*, void* user, const char* module, const char* format, va_list args) {
  auto* f = static_cast<MemoryFile*>(user);
  if (f->message.empty()) {  // the first error says what went wrong; later ones follow from it
    char text[256];
    std::vsnprintf(text, sizeof text, format, args);
    f->message = std::string("TIFF: ") + (module ? std::string(module) + ": " : "") + text;
  }
  return 1;
}

int on_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }  // unknown tags and the like

struct TiffCloser {
  void operator()(TIFF* t) const { TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffCloser>;

TiffPtr open(MemoryFile& file, const char* mode) {
  TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(options, on_error, &file);
  TIFFOpenOptionsSetWarningHandlerExtR(options, on_warning, &file);
  TIFFOpenOptionsSetMaxSingleMemAlloc(options, tmsize_t(kMaxPixelBytes));
  TiffPtr tiff(TIFFClientOpenExt("memory", mode, &file, read_proc, write_proc, seek_proc, close_proc, size_proc,
                                 map_proc, unmap_proc, options));
  TIFFOpenOptionsFree(options);
  return tiff;
}

std::string failure(const MemoryFile& file, const char* fallback) { return file.message.empty() ? fallback : file.message; }

// RGB(A) as stored -> OpenCV's BGR(A), in place.
void swap_red_blue(cv::Mat& image) {
  const int channels = image.channels();
  for (int y = 0; y < image.rows; ++y) {
    if (image.depth() == CV_16U) {
      auto* p = image.ptr<std::uint16_t>(y);
      for (int x = 0; x < image.cols; ++x, p += channels) std::swap(p[0], p[2]);
    } else {
      auto* p = image.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.cols; ++x, p += channels) std::swap(p[0], p[2]);
    }
  }
}

// Samples as stored, strip by strip (scanlines) or tile by tile.
bool read_samples(TIFF* tiff, cv::Mat& image) {
  if (!TIFFIsTiled(tiff)) {
    for (int y = 0; y < image.rows; ++y)
      if (TIFFReadScanline(tiff, image.ptr(y), std::uint32_t(y), 0) < 0) return false;
    return true;
  }
  std::uint32_t tile_w = 0, tile_h = 0;
  TIFFGetField(tiff, TIFFTAG_TILEWIDTH, &tile_w);
  TIFFGetField(tiff, TIFFTAG_TILELENGTH, &tile_h);
  const tmsize_t tile_bytes = TIFFTileSize(tiff);
  if (tile_w == 0 || tile_h == 0 || tile_bytes <= 0) return false;
  const std::size_t pixel = image.elemSize();
  if (std::size_t(tile_bytes) < std::size_t(tile_w) * tile_h * pixel) return false;
  std::vector<std::uint8_t> tile(static_cast<std::size_t>(tile_bytes));
  for (std::uint32_t ty = 0; ty < std::uint32_t(image.rows); ty += tile_h)
    for (std::uint32_t tx = 0; tx < std::uint32_t(image.cols); tx += tile_w) {
      if (TIFFReadTile(tiff, tile.data(), tx, ty, 0, 0) < 0) return false;
      const std::uint32_t w = std::min(tile_w, std::uint32_t(image.cols) - tx), h = std::min(tile_h, std::uint32_t(image.rows) - ty);
      for (std::uint32_t y = 0; y < h; ++y)
        std::memcpy(image.ptr(int(ty + y)) + tx * pixel, tile.data() + std::size_t(y) * tile_w * pixel, w * pixel);
    }
  return true;
}

}  // namespace

bool is_tiff(std::string_view bytes) {
  return bytes.size() >= 4 && (bytes.substr(0, 4) == std::string_view("II*\0", 4) || bytes.substr(0, 4) == std::string_view("MM\0*", 4));
}

cv::Mat decode_tiff(std::string_view bytes, const std::string& name) {
  MemoryFile file;
  file.in = bytes;
  TiffPtr tiff = open(file, "rm");  // m: no memory mapping (there is no file)
  if (!tiff) refuse(name, failure(file, "TIFF: cannot open"));
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 1, samples = 1, photometric = PHOTOMETRIC_MINISBLACK, planar = PLANARCONFIG_CONTIG, format = SAMPLEFORMAT_UINT;
  TIFFGetField(tiff.get(), TIFFTAG_IMAGEWIDTH, &width);
  TIFFGetField(tiff.get(), TIFFTAG_IMAGELENGTH, &height);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLESPERPIXEL, &samples);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(tiff.get(), TIFFTAG_SAMPLEFORMAT, &format);
  if (!TIFFGetField(tiff.get(), TIFFTAG_PHOTOMETRIC, &photometric)) photometric = PHOTOMETRIC_MINISBLACK;

  if (format != SAMPLEFORMAT_UINT) refuse(name, "TIFF of signed or floating-point samples (unsigned expected)");
  const bool grey = (photometric == PHOTOMETRIC_MINISBLACK && (samples == 1 || samples == 2)) ||
                    (photometric == PHOTOMETRIC_MINISWHITE && samples == 1);
  const bool rgb = photometric == PHOTOMETRIC_RGB && (samples == 3 || samples == 4);
  if ((grey || rgb) && (bits == 8 || bits == 16) && planar == PLANARCONFIG_CONTIG) {
    check_dimensions(name, width, height, samples, bits / 8);
    cv::Mat image(int(height), int(width), CV_MAKETYPE(bits == 16 ? CV_16U : CV_8U, samples));
    if (!read_samples(tiff.get(), image)) refuse(name, failure(file, "TIFF: cannot read the pixels"));
    if (photometric == PHOTOMETRIC_MINISWHITE) cv::bitwise_not(image, image);
    if (rgb) swap_red_blue(image);
    return image;
  }
  if (bits != 8 && !(bits < 8 && (grey || photometric == PHOTOMETRIC_PALETTE)))
    refuse(name, "TIFF of " + std::to_string(bits) + "-bit samples (8 or 16 expected)");
  // Anything else libtiff can turn into 8-bit RGBA.
  check_dimensions(name, width, height, 4, 1);
  cv::Mat rgba(int(height), int(width), CV_8UC4);
  if (!TIFFReadRGBAImageOriented(tiff.get(), width, height, rgba.ptr<std::uint32_t>(), ORIENTATION_TOPLEFT, 0))
    refuse(name, failure(file, "TIFF: cannot read the pixels"));
  // Each pixel is A<<24 | B<<16 | G<<8 | R, i.e. bytes R G B A in little-endian memory.
  cv::Mat bgr(rgba.size(), CV_8UC3);
  const int from_to[] = {0, 2, 1, 1, 2, 0};
  cv::mixChannels(&rgba, 1, &bgr, 1, from_to, 3);
  return bgr;
}

std::string encode_tiff_bytes(const cv::Mat& image) {
  std::string out;
  MemoryFile file;
  file.out = &out;
  TiffPtr tiff = open(file, "w");
  const int channels = image.channels();
  if (!tiff) throw Error(ErrorKind::internal, failure(file, "TIFF: cannot create"));
  TIFFSetField(tiff.get(), TIFFTAG_IMAGEWIDTH, std::uint32_t(image.cols));
  TIFFSetField(tiff.get(), TIFFTAG_IMAGELENGTH, std::uint32_t(image.rows));
  TIFFSetField(tiff.get(), TIFFTAG_BITSPERSAMPLE, std::uint16_t(image.depth() == CV_16U ? 16 : 8));
  TIFFSetField(tiff.get(), TIFFTAG_SAMPLESPERPIXEL, std::uint16_t(channels));
  TIFFSetField(tiff.get(), TIFFTAG_PHOTOMETRIC, channels >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tiff.get(), TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tiff.get(), TIFFTAG_COMPRESSION, COMPRESSION_LZW);
  TIFFSetField(tiff.get(), TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tiff.get(), 0));
  if (channels == 2 || channels == 4) {
    const std::uint16_t extra[] = {EXTRASAMPLE_UNASSALPHA};
    TIFFSetField(tiff.get(), TIFFTAG_EXTRASAMPLES, 1, extra);
  }
  cv::Mat rows = image;
  if (channels >= 3) {
    rows = image.clone();
    swap_red_blue(rows);
  }
  for (int y = 0; y < rows.rows; ++y)
    if (TIFFWriteScanline(tiff.get(), const_cast<uchar*>(rows.ptr(y)), std::uint32_t(y), 0) < 0)
      throw Error(ErrorKind::internal, failure(file, "TIFF: cannot write"));
  tiff.reset();  // TIFFClose writes the directory
  if (!file.message.empty()) throw Error(ErrorKind::internal, file.message);
  return out;
}

}  // namespace goniocal::imageio::detail
