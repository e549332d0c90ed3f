// Reads the single-channel 8- or 16-bit images the spot tools and the replay camera accept.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace goniocal::vision {

// PNG, TIFF or PGM (imageio::read_image) at 8 or 16 bits, one channel. Throws Error(bad_input)
// naming the path when the file is missing, unreadable, of another format or not monochrome.
cv::Mat read_mono_image(const std::filesystem::path& path);

}  // namespace goniocal::vision
