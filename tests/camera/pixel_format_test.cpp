// Pixel unpacking, V4L2 buffer decoding and ring ownership, frame-id unwrapping, on recorded
// buffers (this machine has no V4L2 device).
#include <gtest/gtest.h>

#include <vector>

#include "camera/frame_id.h"
#include "camera/pixel_format.h"
#include "camera/v4l2_camera.h"
#include "io/error.h"

using namespace goniocal;
using namespace goniocal::camera;

namespace {

std::vector<std::uint16_t> row16(const cv::Mat& m) {
  std::vector<std::uint16_t> out;
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) out.push_back(m.at<std::uint16_t>(y, x));
  return out;
}

TEST(PixelFormat, GigEVisionMono12PackedPutsHighBitsFirst) {
  // Pixels 0xABC and 0x123: [AB] [3 C] [12]
  const std::vector<std::uint8_t> bytes{0xAB, 0x3C, 0x12, 0xFF, 0xF0, 0x00};
  const cv::Mat m = unpack_pixels(PixelFormat::mono12_packed, bytes, 4, 1);
  EXPECT_EQ(row16(m), (std::vector<std::uint16_t>{0xABC, 0x123, 0xFF0, 0x00F}));
}

TEST(PixelFormat, GigEVisionMono10Packed) {
  // Pixels 0x2AB (10 1010 1011) and 0x155 (01 0101 0101): [p0>>2] [p1&3 <<4 | p0&3] [p1>>2]
  const std::vector<std::uint8_t> bytes{0x2AB >> 2, (0x155 & 3) << 4 | (0x2AB & 3), 0x155 >> 2};
  EXPECT_EQ(row16(unpack_pixels(PixelFormat::mono10_packed, bytes, 2, 1)), (std::vector<std::uint16_t>{0x2AB, 0x155}));
}

TEST(PixelFormat, PfncMono12pAndMono10pAreLsbFirstBitStreams) {
  const std::vector<std::uint8_t> twelve{0xBC, 0x3A, 0x12};  // 0xABC, 0x123
  EXPECT_EQ(row16(unpack_pixels(PixelFormat::mono12p, twelve, 2, 1)), (std::vector<std::uint16_t>{0xABC, 0x123}));
  // Four 10-bit pixels 1, 2, 3, 1023 in 5 bytes: bit stream 1 | 2<<10 | 3<<20 | 1023<<30
  const std::uint64_t stream = 1ull | 2ull << 10 | 3ull << 20 | 1023ull << 30;
  std::vector<std::uint8_t> ten;
  for (int i = 0; i < 5; ++i) ten.push_back(std::uint8_t(stream >> (8 * i)));
  EXPECT_EQ(row16(unpack_pixels(PixelFormat::mono10p, ten, 2, 2)), (std::vector<std::uint16_t>{1, 2, 3, 1023}));
}

TEST(PixelFormat, UnpackedSixteenBitIsLittleEndianAndStrideIsHonoured) {
  // 2x2 Mono16 with 2 bytes of padding per row.
  const std::vector<std::uint8_t> bytes{0x34, 0x12, 0xFF, 0xFF, 0, 0, 0x01, 0x00, 0x00, 0x80, 0, 0};
  EXPECT_EQ(row16(unpack_pixels(PixelFormat::mono16, bytes, 2, 2, 6)), (std::vector<std::uint16_t>{0x1234, 0xFFFF, 1, 0x8000}));
}

TEST(PixelFormat, ShortBuffersAndBadStridesAreRejectedWithSizes) {
  const std::vector<std::uint8_t> bytes(10);
  try {
    unpack_pixels(PixelFormat::mono8, bytes, 4, 4);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("needs 16 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(unpack_pixels(PixelFormat::mono16, bytes, 4, 1, 4), Error);  // stride < row
  EXPECT_THROW(unpack_pixels(PixelFormat::mono8, bytes, 0, 1), Error);
}

TEST(PixelFormat, NamesRoundTrip) {
  for (auto f : {PixelFormat::mono8, PixelFormat::mono10, PixelFormat::mono12, PixelFormat::mono16,
                 PixelFormat::mono10_packed, PixelFormat::mono12_packed, PixelFormat::mono10p, PixelFormat::mono12p,
                 PixelFormat::yuyv}) {
    EXPECT_EQ(pixel_format_from_genicam(to_string(f)), f);
    if (fourcc_of(f)) {
      EXPECT_EQ(pixel_format_from_fourcc(fourcc_of(f)), f);
    }
  }
  EXPECT_FALSE(pixel_format_from_genicam("BayerRG8"));
}

TEST(V4l2Buffers, RecordedGreyY12Y16AndYuyvBuffersDecode) {
  constexpr std::uint32_t grey = 'G' | 'R' << 8 | 'E' << 16 | 'Y' << 24;
  constexpr std::uint32_t y12 = 'Y' | '1' << 8 | '2' << 16 | ' ' << 24;
  constexpr std::uint32_t yuyv = 'Y' | 'U' << 8 | 'Y' << 16 | 'V' << 24;
  const std::vector<std::uint8_t> grey_buffer{1, 2, 3, 0, 4, 5, 6, 0};  // 3x2, bytesperline 4
  Frame g = decode_v4l2_buffer(grey, 3, 2, 4, grey_buffer);
  EXPECT_EQ(g.bits, 8);
  EXPECT_EQ(g.image.at<std::uint8_t>(1, 2), 6);
  const std::vector<std::uint8_t> y12_buffer{0xFF, 0x0F, 0x00, 0x08};  // 4095, 2048
  Frame t = decode_v4l2_buffer(y12, 2, 1, 4, y12_buffer);
  EXPECT_EQ(t.bits, 12);
  EXPECT_EQ(t.full_scale(), 4095);
  EXPECT_EQ(row16(t.image), (std::vector<std::uint16_t>{4095, 2048}));
  const std::vector<std::uint8_t> yuyv_buffer{10, 128, 20, 128, 30, 64, 40, 192};  // Y0 U Y1 V ...
  Frame y = decode_v4l2_buffer(yuyv, 4, 1, 8, yuyv_buffer);
  EXPECT_EQ(y.image.at<std::uint8_t>(0, 3), 40);
  EXPECT_EQ(y.image.at<std::uint8_t>(0, 1), 20);
  constexpr std::uint32_t mjpeg = 'M' | 'J' << 8 | 'P' << 16 | 'G' << 24;
  try {
    decode_v4l2_buffer(mjpeg, 2, 1, 0, y12_buffer);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("MJPG"), std::string::npos);
  }
}

TEST(V4l2Buffers, RingRefusesDoubleQueueAndForeignDequeue) {
  V4l2BufferRing ring(3);
  ring.mark_queued(0);
  ring.mark_queued(1);
  EXPECT_EQ(ring.queued_count(), 2u);
  EXPECT_THROW(ring.mark_queued(1), Error);
  EXPECT_THROW(ring.mark_dequeued(2), Error);
  EXPECT_THROW(ring.mark_queued(3), Error);
  ring.mark_dequeued(0);
  ring.mark_queued(0);
  EXPECT_EQ(ring.queued_count(), 2u);
}

TEST(V4l2Buffers, MissingDeviceIsAClearDeviceError) {
  try {
    open_camera("v4l2:/dev/video-goniocal-none");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::device);
    EXPECT_NE(std::string(e.what()).find("/dev/video-goniocal-none does not exist"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_camera("v4l2:/dev/null"), Error);  // exists, not a capture device
}

TEST(FrameId, SixteenBitGigEVisionIdsWrapPastTheReservedZero) {
  FrameIdUnwrapper ids(16, true);
  EXPECT_EQ(ids.unwrap(65534), 65534u);
  EXPECT_EQ(ids.unwrap(65535), 65535u);
  EXPECT_EQ(ids.unwrap(1), 65536u);  // 0 is skipped
  EXPECT_EQ(ids.unwrap(2), 65537u);
  EXPECT_EQ(ids.lost(), 0u);
  EXPECT_EQ(ids.unwrap(5), 65540u);  // 3 and 4 lost
  EXPECT_EQ(ids.lost(), 2u);
}

TEST(FrameId, ThirtyTwoBitSequencesCountGapsAcrossTheWrap) {
  FrameIdUnwrapper ids(32, false);
  ids.unwrap(0xFFFFFFFEu);
  EXPECT_EQ(ids.unwrap(1), 0xFFFFFFFEull + 3);  // 0xFFFFFFFF and 0 lost
  EXPECT_EQ(ids.lost(), 2u);
}

}  // namespace
