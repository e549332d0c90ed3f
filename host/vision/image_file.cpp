#include "vision/image_file.h"

#include "imageio/image_codec.h"
#include "io/error.h"

namespace goniocal::vision {

cv::Mat read_mono_image(const std::filesystem::path& path) {
  cv::Mat image = imageio::read_image(path);
  if (image.channels() != 1)
    throw Error(ErrorKind::bad_input, path.string() + ": image has " + std::to_string(image.channels()) +
                                          " channels; a single-channel (monochrome) image is expected");
  return image;
}

}  // namespace goniocal::vision
