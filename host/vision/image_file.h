// Reads the single-channel 8- or 16-bit images the spot tools and the replay camera accept.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace goniocal::vision {

// PNG, TIFF, PGM (anything OpenCV decodes) at 8 or 16 bits, one channel. Throws
// Error(bad_input) naming the path when the file is missing, unreadable or of another format.
cv::Mat read_mono_image(const std::filesystem::path& path);

}  // namespace goniocal::vision
