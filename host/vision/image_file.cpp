#include "vision/image_file.h"

#include <opencv2/imgcodecs.hpp>
#include <system_error>

#include "io/captured_stderr.h"
#include "io/error.h"

namespace goniocal::vision {

cv::Mat read_mono_image(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(ErrorKind::bad_input, path.string() + ": no such image file");
  cv::Mat image;
  const std::string said = io::capture_stderr([&] { image = cv::imread(path.string(), cv::IMREAD_UNCHANGED); });
  if (image.empty())
    throw Error(ErrorKind::bad_input, path.string() + ": not a readable image (PNG, TIFF or PGM expected)" +
                                          (said.empty() ? "" : ": " + said));
  if (image.channels() != 1)
    throw Error(ErrorKind::bad_input, path.string() + ": image has " + std::to_string(image.channels()) +
                                          " channels; a single-channel (monochrome) image is expected");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw Error(ErrorKind::bad_input, path.string() + ": pixels are neither 8- nor 16-bit unsigned");
  return image;
}

}  // namespace goniocal::vision
