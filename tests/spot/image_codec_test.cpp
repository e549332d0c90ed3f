// imageio (the PNG, TIFF and PGM codec behind `goniocal spot`, `goniocal chessboard`, the replay
// camera, kept frames and report plots) against OpenCV's imgcodecs, which it replaced: files
// either one writes, the other reads to the same pixels; damaged files are refused naming the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <tiffio.h>
#include <unistd.h>

#include "imageio/image_codec.h"
#include "io/error.h"

using namespace goniocal;
namespace fs = std::filesystem;

namespace {

class ImageCodec : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("goniocal-image-codec-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  void write_bytes(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
  }

  static std::string bytes_of(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }

  // Full-range random pixels (every bit of a 16-bit sample matters); odd sizes catch row strides.
  static cv::Mat random_image(int depth, int channels, unsigned seed) {
    cv::Mat image(37, 53, CV_MAKETYPE(depth, channels));
    cv::RNG rng(seed);
    rng.fill(image, cv::RNG::UNIFORM, 0, depth == CV_8U ? 256 : 65536);
    return image;
  }

  // Error(bad_input) whose message names the file and contains `expected`.
  static void expect_refused(const std::string& file, const std::string& expected) {
    try {
      imageio::read_image(file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }

  fs::path dir_;
};

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST_F(ImageCodec, WhatOpenCvWritesReadsToTheSamePixels) {
  unsigned seed = 1;
  for (int depth : {CV_8U, CV_16U}) {
    for (int channels : {1, 3, 4}) {
      const cv::Mat image = random_image(depth, channels, seed++);
      for (const char* ext : {".png", ".tif"}) {
        const std::string file = path("opencv" + std::to_string(seed) + ext);
        ASSERT_TRUE(cv::imwrite(file, image));
        EXPECT_TRUE(same_pixels(imageio::read_image(file), image)) << file;
      }
    }
    const cv::Mat grey = random_image(depth, 1, seed++);
    const std::string pgm = path("opencv" + std::to_string(seed) + ".pgm");
    ASSERT_TRUE(cv::imwrite(pgm, grey));
    EXPECT_TRUE(same_pixels(imageio::read_image(pgm), grey)) << pgm;
  }
}

TEST_F(ImageCodec, WhatItWritesOpenCvAndItselfReadToTheSamePixels) {
  unsigned seed = 100;
  for (int depth : {CV_8U, CV_16U}) {
    for (int channels : {1, 2, 3, 4}) {
      const cv::Mat image = random_image(depth, channels, seed++);
      for (const char* ext : {".png", ".tif", ".pgm"}) {
        if (std::string(ext) == ".pgm" && channels != 1) continue;
        const std::string file = path("ours" + std::to_string(seed) + ext);
        imageio::write_image(file, image);
        EXPECT_TRUE(same_pixels(imageio::read_image(file), image)) << file;
        if (channels == 2) continue;  // OpenCV reads grey + alpha as BGRA
        // OpenCV decodes 8-bit 4-channel TIFF through libtiff's RGBA reader, which premultiplies
        // unassociated alpha into the colours.
        if (channels == 4 && depth == CV_8U && std::string(ext) == ".tif") continue;
        EXPECT_TRUE(same_pixels(cv::imread(file, cv::IMREAD_UNCHANGED), image)) << file;
      }
    }
  }
  const cv::Mat frame = random_image(CV_16U, 1, 7);
  std::vector<uchar> opencv_png;
  ASSERT_TRUE(cv::imencode(".png", frame, opencv_png));
  EXPECT_TRUE(same_pixels(imageio::decode_image(imageio::encode_png(frame), "memory"), frame));
  EXPECT_TRUE(same_pixels(cv::imdecode(opencv_png, cv::IMREAD_UNCHANGED), frame));
}

TEST_F(ImageCodec, AsciiPgmWithCommentsAndATiledTiffAreRead) {
  write_bytes("ascii.pgm", "P2\n# a comment\n3 2\n# another\n1000\n0 1 2\n999 1000 7\n");
  const cv::Mat ascii = imageio::read_image(path("ascii.pgm"));
  ASSERT_EQ(ascii.type(), CV_16UC1);
  EXPECT_EQ(ascii.at<std::uint16_t>(1, 1), 1000);
  EXPECT_EQ(ascii.at<std::uint16_t>(1, 2), 7);

  // 16-bit grey in 16x16 tiles (OpenCV writes strips only), the image not a multiple of the tile.
  const cv::Mat image = random_image(CV_16U, 1, 3);
  TIFF* tiff = TIFFOpen(path("tiled.tif").c_str(), "w");
  ASSERT_NE(tiff, nullptr);
  TIFFSetField(tiff, TIFFTAG_IMAGEWIDTH, std::uint32_t(image.cols));
  TIFFSetField(tiff, TIFFTAG_IMAGELENGTH, std::uint32_t(image.rows));
  TIFFSetField(tiff, TIFFTAG_BITSPERSAMPLE, 16);
  TIFFSetField(tiff, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tiff, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tiff, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tiff, TIFFTAG_COMPRESSION, COMPRESSION_DEFLATE);
  TIFFSetField(tiff, TIFFTAG_TILEWIDTH, 16);
  TIFFSetField(tiff, TIFFTAG_TILELENGTH, 16);
  std::vector<std::uint16_t> tile(16 * 16);
  for (int ty = 0; ty < image.rows; ty += 16)
    for (int tx = 0; tx < image.cols; tx += 16) {
      for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
          tile[std::size_t(y * 16 + x)] = ty + y < image.rows && tx + x < image.cols ? image.at<std::uint16_t>(ty + y, tx + x) : 0;
      ASSERT_GE(TIFFWriteTile(tiff, tile.data(), std::uint32_t(tx), std::uint32_t(ty), 0, 0), 0);
    }
  TIFFClose(tiff);
  EXPECT_TRUE(same_pixels(imageio::read_image(path("tiled.tif")), image));
}

TEST_F(ImageCodec, JpegPhotosReadAsOpenCvReadsThem) {
  unsigned seed = 40;
  for (int channels : {1, 3}) {
    cv::Mat image = random_image(CV_8U, channels, seed++);
    cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);  // photo-like, not white noise
    const std::string file = path("photo" + std::to_string(channels) + ".jpg");
    ASSERT_TRUE(cv::imwrite(file, image));
    const cv::Mat ours = imageio::read_image(file);
    const cv::Mat opencv = cv::imread(file, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ours.type(), CV_8UC(channels)) << file;
    EXPECT_LE(cv::norm(ours, opencv, cv::NORM_INF), 1.0) << file;  // the same libjpeg-turbo decodes both
    EXPECT_LE(cv::norm(ours, image, cv::NORM_L1) / double(image.total() * image.channels()), 4.0) << file;
  }
  const std::string bytes = bytes_of(path("photo1.jpg"));
  write_bytes("torn.jpg", bytes.substr(0, bytes.size() / 2));
  expect_refused(path("torn.jpg"), "JPEG: ");
  write_bytes("header.jpg", bytes.substr(0, 40));
  expect_refused(path("header.jpg"), "JPEG: ");
}

TEST_F(ImageCodec, DamagedFilesAreBadInputNamingTheFile) {
  const cv::Mat image = random_image(CV_16U, 1, 5);
  for (const char* ext : {".png", ".tif", ".pgm"}) {
    const std::string good = path(std::string("good") + ext);
    imageio::write_image(good, image);
    const std::string bytes = bytes_of(good);
    write_bytes(std::string("half") + ext, bytes.substr(0, bytes.size() / 2));
    expect_refused(path(std::string("half") + ext), "not a readable image");
  }
  std::string png = bytes_of(path("good.png"));
  png[png.size() / 2] = char(png[png.size() / 2] ^ 0x55);  // inside the image data: its CRC fails
  write_bytes("crc.png", png);
  expect_refused(path("crc.png"), "PNG: ");

  write_bytes("text.png", "this is not an image");
  expect_refused(path("text.png"), "not a readable image (PNG, TIFF, PGM or JPEG expected)");
  write_bytes("empty.png", "");
  expect_refused(path("empty.png"), "empty file");
  expect_refused(path("missing.png"), "no such image file");
  write_bytes("huge.pgm", "P5\n100000 100000\n255\n" + std::string(64, '\0'));
  expect_refused(path("huge.pgm"), "over the 1 GiB limit");
  write_bytes("maxval.pgm", "P5\n2 2\n0\n1234");
  expect_refused(path("maxval.pgm"), "maxval 0");
  write_bytes("above.pgm", "P2\n2 1\n10\n3 11\n");
  expect_refused(path("above.pgm"), "above the maxval");
}

TEST_F(ImageCodec, WritingRefusesWhatTheFormatCannotHold) {
  EXPECT_THROW(imageio::write_image(path("colour.pgm"), random_image(CV_8U, 3, 1)), Error);
  EXPECT_THROW(imageio::write_image(path("frame.jpg"), random_image(CV_8U, 1, 1)), Error);
  EXPECT_THROW(imageio::write_image(path("float.png"), cv::Mat(4, 4, CV_32F, cv::Scalar(0))), Error);
  EXPECT_FALSE(fs::exists(path("colour.pgm")));
}

}  // namespace
