// libFuzzer target: the image loaders behind `goniocal spot`, the replay camera
// (vision::read_mono_image) and `goniocal chessboard` (chessboard::load_grey_image), on any file
// bytes; what loads goes through the centroider. Bad files must be refused with
// Error(bad_input) naming the file.
#include <cstdint>
#include <string>

#include "chessboard/detect.h"
#include "fuzz_support.h"
#include "vision/image_file.h"
#include "vision/spot.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_scratch("image", data, size);
  auto names_file = [&](auto&& load) {
    try {
      load();
    } catch (const Error& e) {
      if (std::string(e.what()).find(path.string()) == std::string::npos) fuzz::fail("error does not name the file");
      throw;
    }
  };
  cv::Mat mono, grey;
  if (fuzz::accepts([&] { names_file([&] { mono = vision::read_mono_image(path); }); })) {
    if (mono.empty() || mono.channels() != 1 || (mono.depth() != CV_8U && mono.depth() != CV_16U))
      fuzz::fail("read_mono_image returned an image of another format");
    if (mono.total() <= 256 * 256) fuzz::accepts([&] { vision::find_spot(mono); });
  }
  if (fuzz::accepts([&] { names_file([&] { grey = chessboard::load_grey_image(path); }); })) {
    if (grey.empty() || grey.channels() != 1) fuzz::fail("load_grey_image returned a colour or empty image");
  }
  return 0;
}
