#include "flash/firmware_image.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "io/error.h"
#include "stamped_image.h"

namespace goniocal::flash {
namespace {

const std::filesystem::path tiny = TINY_FIRMWARE_DIR;


class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("goniocal-flash-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path write(const std::string& name, const std::string& contents) {
    auto p = dir_ / name;
    std::ofstream(p, std::ios::binary) << contents;
    return p;
  }
  std::filesystem::path dir_;
};

template <typename F>
std::string error_of(F&& f, ErrorKind expected_kind) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(expected_kind)) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return {};
}

TEST(FirmwareImage, TheThreeFormatsOfOneBuildGiveTheSameBytes) {
  const FirmwareImage bin = load_firmware_image(tiny / "tiny.bin");
  const FirmwareImage hex = load_firmware_image(tiny / "tiny.hex");
  const FirmwareImage elf = load_firmware_image(tiny / "tiny.elf");
  EXPECT_EQ(bin.base, 0x08000000u);
  EXPECT_EQ(hex.base, 0x08000000u);
  EXPECT_EQ(elf.base, 0x08000000u);
  ASSERT_GT(bin.bytes.size(), 8u);
  EXPECT_EQ(hex.bytes, bin.bytes);
  EXPECT_EQ(elf.bytes, bin.bytes);
  // .data's initial value travels in flash, right after the code: the ELF's load address was used.
  const uint8_t pattern[] = {0x78, 0x56, 0x34, 0x12};
  EXPECT_NE(std::search(bin.bytes.begin(), bin.bytes.end(), pattern, pattern + 4), bin.bytes.end());
}

TEST(FirmwareImage, TheVersionRecordIsReadAndChecked) {
  const FirmwareImage good = with_record(load_firmware_image(tiny / "tiny.bin"));
  const FirmwareRecord record = check_image_fits_target(good, TargetMemory{});
  EXPECT_EQ(record.firmware_version, "9.8.7");
  EXPECT_EQ(record.build_id, "test-build");
  EXPECT_EQ(record.board_name, "goniocal-f405");

  FirmwareImage flipped = good;
  flipped.bytes.back() ^= 0x01;
  EXPECT_THROW(
      {
        try {
          check_image_fits_target(flipped, TargetMemory{});
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("CRC-32 does not match"), std::string::npos) << e.what();
          throw;
        }
      },
      Error);

  FirmwareImage cut = good;
  cut.bytes.resize(cut.bytes.size() - 16);
  EXPECT_THROW(check_image_fits_target(cut, TargetMemory{}), Error);

  const FirmwareImage other_mcu = with_record(load_firmware_image(tiny / "tiny.bin"), 0x419);
  try {
    check_image_fits_target(other_mcu, TargetMemory{});
    ADD_FAILURE() << "an F42x image was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::incompatible);
    EXPECT_NE(std::string(e.what()).find("built for MCU 0x419"), std::string::npos) << e.what();
  }

  try {
    check_image_fits_target(load_firmware_image(tiny / "tiny.bin"), TargetMemory{});
    ADD_FAILURE() << "an image without a record was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("version record"), std::string::npos) << e.what();
  }
}

TEST_F(TempDir, HexWithABadChecksumNamesTheLine) {
  std::ifstream in(tiny / "tiny.hex");
  std::string first, rest, line;
  std::getline(in, first);
  while (std::getline(in, line)) rest += line + "\n";
  std::string corrupted = first;  // ":LLAAAATTDD..": flip a digit of the address field
  corrupted[4] = corrupted[4] == '0' ? '1' : '0';
  auto path = write("bad.hex", corrupted + "\n" + rest);
  std::string msg = error_of([&] { load_firmware_image(path); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("line 1: checksum mismatch"), std::string::npos) << msg;
}

TEST_F(TempDir, TruncatedHexIsRefused) {
  std::ifstream in(tiny / "tiny.hex");
  std::string line;
  std::getline(in, line);
  auto path = write("cut.hex", line + "\n");
  std::string msg = error_of([&] { load_firmware_image(path); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("no end-of-file record"), std::string::npos) << msg;
}

TEST_F(TempDir, GarbageHexNamesTheLine) {
  auto path = write("garbage.hex", ":00000001FF\n");  // an EOF record first is fine...
  EXPECT_THROW(load_firmware_image(path), Error);      // ...but then nothing is loadable
  auto path2 = write("garbage2.hex", ":10000000ZZ\n");
  std::string msg = error_of([&] { load_firmware_image(path2); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("line 1"), std::string::npos) << msg;
}

// Intel HEX of one byte at each address (an extended linear address record before each).
std::string hex_bytes_at(std::initializer_list<uint32_t> addresses) {
  auto record = [](uint8_t type, uint16_t offset, std::vector<uint8_t> data) {
    std::vector<uint8_t> r = {static_cast<uint8_t>(data.size()), static_cast<uint8_t>(offset >> 8),
                              static_cast<uint8_t>(offset), type};
    r.insert(r.end(), data.begin(), data.end());
    uint8_t sum = 0;
    for (uint8_t b : r) sum = static_cast<uint8_t>(sum + b);
    r.push_back(static_cast<uint8_t>(-sum));
    std::string line = ":";
    char digits[3];
    for (uint8_t b : r) {
      std::snprintf(digits, sizeof digits, "%02X", b);
      line += digits;
    }
    return line + "\n";
  };
  std::string out;
  for (uint32_t a : addresses) {
    out += record(0x04, 0, {static_cast<uint8_t>(a >> 24), static_cast<uint8_t>(a >> 16)});
    out += record(0x00, static_cast<uint16_t>(a), {0x5A});
  }
  return out + record(0x01, 0, {});
}

TEST_F(TempDir, SegmentsFartherApartThanAnyFlashAreRefused) {
  const uint32_t base = 0x08000000u;
  const auto last_inside = static_cast<uint32_t>(base + kMaxImageSpan - 1);
  const FirmwareImage fits = load_firmware_image(write("fits.hex", hex_bytes_at({base, last_inside})));
  EXPECT_EQ(fits.base, base);
  EXPECT_EQ(fits.bytes.size(), kMaxImageSpan);
  EXPECT_EQ(fits.bytes.back(), 0x5A);
  EXPECT_EQ(fits.bytes[1], 0xFF);  // the gap is erased flash
  // Flash and the option bytes (0x1FFFC000) in one file: refused, naming the span, not filled.
  const auto path = write("two-memories.hex", hex_bytes_at({base, 0x1FFFC000u}));
  const std::string msg = error_of([&] { load_firmware_image(path); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("two-memories.hex"), std::string::npos) << msg;
  EXPECT_NE(msg.find("more than 8 MiB"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0x08000000"), std::string::npos) << msg;
  EXPECT_THROW(load_firmware_image(write("just-over.hex", hex_bytes_at({base, last_inside + 1}))), Error);
}

TEST_F(TempDir, ElfForAnotherMachineIsRefused) {
  std::string msg = error_of([&] { load_firmware_image("/bin/true", 0); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("unknown format"), std::string::npos) << msg;
  std::filesystem::copy_file("/bin/true", dir_ / "host.elf");
  msg = error_of([&] { load_firmware_image(dir_ / "host.elf"); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("not a 32-bit ELF"), std::string::npos) << msg;
  auto path = write("short.elf", "\x7f" "ELF");
  msg = error_of([&] { load_firmware_image(path); }, ErrorKind::bad_input);
  EXPECT_NE(msg.find("not an ELF"), std::string::npos) << msg;
}

TEST_F(TempDir, ImagesThatCannotRunOnTheTargetAreRefusedBeforeAnyErase) {
  FirmwareImage good = with_record(load_firmware_image(tiny / "tiny.bin"));
  TargetMemory f405;

  FirmwareImage moved = good;
  moved.base = 0x08004000u;
  EXPECT_NE(error_of([&] { check_image_fits_target(moved, f405); }, ErrorKind::incompatible).find("flash base"),
            std::string::npos);

  FirmwareImage huge = good;
  huge.bytes.resize(f405.flash_size + 4, 0xFF);
  EXPECT_NE(error_of([&] { check_image_fits_target(huge, f405); }, ErrorKind::incompatible).find("the flash holds"),
            std::string::npos);

  FirmwareImage no_vectors = good;
  std::fill(no_vectors.bytes.begin(), no_vectors.bytes.begin() + 8, 0xFF);
  EXPECT_NE(error_of([&] { check_image_fits_target(no_vectors, f405); }, ErrorKind::incompatible)
                .find("initial stack pointer"),
            std::string::npos);

  FirmwareImage arm_mode_reset = good;
  arm_mode_reset.bytes[4] &= 0xFE;  // an even reset vector would fault on a Cortex-M
  EXPECT_NE(error_of([&] { check_image_fits_target(arm_mode_reset, f405); }, ErrorKind::incompatible)
                .find("reset handler"),
            std::string::npos);

  auto empty = write("empty.bin", "");
  EXPECT_NE(error_of([&] { load_firmware_image(empty); }, ErrorKind::bad_input).find("is empty"), std::string::npos);
}

}  // namespace
}  // namespace goniocal::flash
