// `goniocal flash` end to end over a real pty against the ROM bootloader model, and against
// Debian's stm32flash, a client we did not write.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "child_process.h"
#include "flash/an3155.h"
#include "stamped_image.h"
#include "transport/transport.h"

namespace goniocal::flash {
namespace {

using goniocal::testing::ChildProcess;
using goniocal::testing::run_command;
using goniocal::testing::TempDir;
using namespace std::chrono_literals;

const std::filesystem::path tiny = TINY_FIRMWARE_DIR;

std::vector<uint8_t> read_file(const std::filesystem::path& p, size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::vector<uint8_t> bytes(n);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(n));
  bytes.resize(static_cast<size_t>(in.gcount()));
  return bytes;
}

class FlashCli : public ::testing::Test {
 protected:
  // Starts the ROM model on a fresh pty over the chip image `chip_` (kept across restarts).
  void start_rom(std::vector<std::string> extra = {}) {
    rom_.reset();
    std::vector<std::string> argv = {GONIOCAL_STM32ROM, "--flash", chip_.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    rom_ = std::make_unique<ChildProcess>(argv);
    auto pty = rom_->wait_for_line("pty ", 10s);
    ASSERT_TRUE(pty) << "the ROM model did not announce its pty";
    pty_ = *pty;
  }

  std::filesystem::path image(const std::string& name, const FirmwareImage& img) {
    auto p = dir_ / name;
    save_bin(img, p);
    return p;
  }

  goniocal::testing::CommandResult flash(const std::filesystem::path& file, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {GONIOCAL_CLI, "flash", file.string(), "--port", pty_, "--entry", "none",
                                     "--no-confirm"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run_command(argv, 120s);
  }

  // `goniocal flash FILE --port P` as a person types it, with nothing about how to enter the
  // bootloader; `answer` is what they type at a prompt.
  goniocal::testing::CommandResult flash_as_typed(const std::filesystem::path& file, std::vector<std::string> extra = {},
                                                  const std::string& answer = "") {
    std::vector<std::string> argv = {"sh", "-c", "printf '%s' \"$ANSWER\" | exec \"$0\" \"$@\"", GONIOCAL_CLI, "flash",
                                     file.string(), "--port", pty_, "--no-confirm"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.insert(argv.begin(), {"env", "ANSWER=" + answer});
    return run_command(argv, 120s);
  }

  uint8_t rdp_byte() {  // the chip file holds 1 MiB of flash, then the option bytes (RDP second)
    std::ifstream in(chip_, std::ios::binary);
    in.seekg(1024 * 1024 + 1);
    return static_cast<uint8_t>(in.get());
  }

  TempDir dir_;
  std::filesystem::path chip_ = dir_ / "chip.img";
  std::unique_ptr<ChildProcess> rom_;
  std::string pty_;
  FirmwareImage tiny_ = load_firmware_image(tiny / "tiny.bin");
};

TEST_F(FlashCli, WritesVerifiesAndStartsAnImageSpanningSeveralSectors) {
  start_rom();
  const FirmwareImage img = with_record(with_payload(tiny_, 70 * 1024, 1));  // sectors 0..4
  auto r = flash(image("fw.bin", img), {"--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto out = nlohmann::json::parse(r.out);
  EXPECT_EQ(out["sectors_erased"], nlohmann::json({0, 1, 2, 3, 4}));
  EXPECT_EQ(out["bytes_verified"], img.bytes.size());
  EXPECT_EQ(out["product_id"], "0x413");
  EXPECT_TRUE(rom_->wait_for_line("go 0x08000000", 10s)) << "GO to the image's start";
  EXPECT_EQ(read_file(chip_, img.bytes.size()), img.bytes) << "the chip holds the image byte for byte";
}

TEST_F(FlashCli, BadImagesAreRefusedBeforeAnythingIsErased) {
  start_rom();
  const FirmwareImage old = with_record(tiny_);
  ASSERT_EQ(flash(image("old.bin", old)).exit_code, 0);
  ASSERT_TRUE(rom_->wait_for_line("go ", 10s));

  FirmwareImage corrupted = with_record(with_payload(tiny_, 4096, 2));
  corrupted.bytes[3000] ^= 0x40;
  auto r = flash(image("corrupt.bin", corrupted));
  EXPECT_EQ(r.exit_code, 6) << r.err;
  EXPECT_NE(r.err.find("corrupted"), std::string::npos) << r.err;

  r = flash(image("f42x.bin", with_record(tiny_, 0x419)));
  EXPECT_EQ(r.exit_code, 6) << r.err;
  EXPECT_NE(r.err.find("built for MCU 0x419"), std::string::npos) << r.err;

  r = flash(image("huge.bin", with_record(with_payload(tiny_, 1024 * 1024 + 256, 3))));
  EXPECT_EQ(r.exit_code, 6) << r.err;
  EXPECT_NE(r.err.find("the flash holds"), std::string::npos) << r.err;

  r = flash(dir_ / "missing.bin");
  EXPECT_EQ(r.exit_code, 2) << r.err;

  EXPECT_EQ(read_file(chip_, old.bytes.size()), old.bytes) << "a refused image must not touch the flash";
}

TEST_F(FlashCli, ALinkThatDropsBytesMidWriteFailsClearlyAndFollowingTheHintRecovers) {
  const FirmwareImage img = with_record(with_payload(tiny_, 40 * 1024, 4));
  start_rom({"--drop-rx-after", "9000"});
  auto r = flash_as_typed(image("fw.bin", img));
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_NE(r.err.find("WRITE_MEMORY"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bootloader can always be entered again"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("run the same `goniocal flash` command once more"), std::string::npos) << r.err;
  EXPECT_NE(read_file(chip_, img.bytes.size()), img.bytes);

  // The hint, literally: the person resets the board into its bootloader and runs the same
  // command again; no firmware answers, the bootloader does, and the flash goes through it.
  start_rom();
  r = flash_as_typed(image("fw.bin", img));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the ROM bootloader did"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(chip_, img.bytes.size()), img.bytes);
}

TEST_F(FlashCli, Stm32flashAndOurFlasherAgreeOnTheChip) {
  if (std::string(STM32FLASH).empty()) GTEST_SKIP() << "stm32flash not installed (tools/setup installs it)";
  start_rom();
  const FirmwareImage theirs = with_record(with_payload(tiny_, 20 * 1024, 5));
  auto r = run_command({STM32FLASH, "-m", "8n1", "-w", image("theirs.bin", theirs).string(), "-v", pty_}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(read_file(chip_, theirs.bytes.size()), theirs.bytes);
  {  // our bootloader client reads back what stm32flash wrote
    auto line = transport::open_transport(pty_);
    Bootloader bootloader(*line);
    bootloader.synchronise();
    std::vector<uint8_t> back;
    for (size_t at = 0; at < theirs.bytes.size(); at += Bootloader::max_block) {
      const auto block = bootloader.read_memory(0x08000000u + static_cast<uint32_t>(at),
                                                std::min(Bootloader::max_block, theirs.bytes.size() - at));
      back.insert(back.end(), block.begin(), block.end());
    }
    EXPECT_EQ(back, theirs.bytes);
  }

  // ...and what ours writes, stm32flash reads back the same.
  const FirmwareImage ours = with_record(with_payload(tiny_, 24 * 1024, 6));
  r = flash(image("ours.bin", ours), {"--no-start"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto back = dir_ / "back.bin";
  r = run_command({STM32FLASH, "-m", "8n1", "-r", back.string(), "-S",
                   "0x08000000:" + std::to_string(ours.bytes.size()), pty_},
                  120s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(read_file(back, ours.bytes.size() + 1), ours.bytes);
}

#ifdef GONIOCAL_FIRMWARE_ELF
TEST_F(FlashCli, TheRealRigFirmwareInEachFormatLandsByteForByte) {
  const std::filesystem::path elf = GONIOCAL_FIRMWARE_ELF;
  const FirmwareImage reference = load_firmware_image(elf);
  const FirmwareRecord record = check_image_fits_target(reference, TargetMemory{});
  EXPECT_FALSE(record.firmware_version.empty());
  for (const char* ext : {".elf", ".bin", ".hex"}) {
    std::filesystem::path file = elf;
    file.replace_extension(ext);
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    std::filesystem::remove(chip_);
    start_rom();
    auto r = flash(file, {"--json"});
    ASSERT_EQ(r.exit_code, 0) << ext << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["image_firmware_version"], record.firmware_version);
    EXPECT_EQ(read_file(chip_, reference.bytes.size()), reference.bytes) << ext;
  }
}
#endif

TEST_F(FlashCli, BootloaderEntryByDtrRtsNeedsRealModemLines) {
  start_rom();
  auto r = flash(image("fw.bin", with_record(tiny_)), {"--lines", "-rts&dtr,rts:rts"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("has no modem-control lines"), std::string::npos) << r.err;
  r = flash(image("fw.bin", with_record(tiny_)), {"--lines", "rts&gpio3"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

// The libserialport path real adapters take, through the test shim that lets it open our pty and
// logs the DTR/RTS levels it is asked for: the sequence is played before and after flashing.
TEST_F(FlashCli, DtrRtsSequenceIsPlayedThroughLibserialport) {
  start_rom();
  const auto log = dir_ / "lines.log";
  const FirmwareImage img = with_record(tiny_);
  // The shim (built without sanitizers) is preloaded ahead of an ASan build's runtime: tell ASan
  // that is intended, keeping the options the test preset set.
  const char* asan_options = std::getenv("ASAN_OPTIONS");
  const std::string asan = std::string("ASAN_OPTIONS=") + (asan_options ? std::string(asan_options) + ":" : "") +
                           "verify_asan_link_order=0";
  auto r = run_command({"env", "LD_PRELOAD=" + std::string(GONIOCAL_SERIALPORT_SHIM), asan, "GONIOCAL_SHIM_PORT=/dev/ttyGONIOCALF0",
                        "GONIOCAL_SHIM_TARGET=" + pty_, "GONIOCAL_SHIM_LINES_LOG=" + log.string(), GONIOCAL_CLI, "flash",
                        image("fw.bin", img).string(), "--port", "serial:/dev/ttyGONIOCALF0", "--lines",
                        "-rts&dtr,rts:-dtr", "--bootloader-parity", "none", "--no-confirm"},
                       120s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(log);
  std::vector<std::string> levels;
  for (std::string line; std::getline(in, line);) levels.push_back(line);
  // Each step as a state, in order: BOOT0 (DTR) high with NRST (RTS) low, release reset, then
  // after verifying BOOT0 low again.
  const std::vector<std::string> expected = {"dtr=1 rts=0", "dtr=1 rts=1", "dtr=0 rts=1"};
  auto at = levels.begin();
  for (const auto& want : expected) {
    at = std::find(at, levels.end(), want);
    ASSERT_NE(at, levels.end()) << "missing '" << want << "' in the line log";
  }
  EXPECT_EQ(read_file(chip_, img.bytes.size()), img.bytes);
}

TEST_F(FlashCli, AReadProtectedChipIsDetectedFirstAndUnprotectedOnlyWhenConfirmed) {
  const FirmwareImage old = with_record(with_payload(tiny_, 40 * 1024, 7));  // sectors 0..2
  start_rom();
  ASSERT_EQ(flash(image("old.bin", old)).exit_code, 0);
  start_rom({"--read-protected"});
  ASSERT_NE(rdp_byte(), 0xAA);
  const FirmwareImage img = with_record(with_payload(tiny_, 8192, 8));  // sector 0 only
  auto r = flash_as_typed(image("fw.bin", img));
  EXPECT_EQ(r.exit_code, 7) << r.err;
  EXPECT_NE(r.err.find("read-protected"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing was written"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("goniocal flash --unprotect"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("partly written"), std::string::npos) << "nothing was written: " << r.err;
  EXPECT_EQ(read_file(chip_, old.bytes.size()), old.bytes) << "a protected chip must be left as it was";

  r = flash_as_typed(image("fw.bin", img), {"--unprotect"}, "no\n");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("Type 'erase'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not confirmed"), std::string::npos) << r.err;
  EXPECT_NE(rdp_byte(), 0xAA) << "not confirmed: still protected";
  EXPECT_EQ(read_file(chip_, old.bytes.size()), old.bytes);

  r = flash_as_typed(image("fw.bin", img), {"--unprotect", "--json"}, "erase\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["unprotected"], true);
  EXPECT_EQ(rdp_byte(), 0xAA) << "RDP level 0 after READOUT_UNPROTECT";
  EXPECT_EQ(read_file(chip_, img.bytes.size()), img.bytes);
  // The mass erase took the old image's tail too (sectors 1 and 2, which the new image does not use).
  auto after = read_file(chip_, 48 * 1024);
  EXPECT_TRUE(std::all_of(after.begin() + static_cast<long>(img.bytes.size()), after.end(),
                          [](uint8_t b) { return b == 0xFF; }));
}

TEST_F(FlashCli, NoBootloaderOnThePortIsAClearError) {
  auto r = flash(image("fw.bin", with_record(tiny_)), {});
  EXPECT_EQ(r.exit_code, 2) << "empty --port is a usage error" << r.err;
  pty_ = "/dev/does-not-exist";
  r = flash(image("fw.bin", with_record(tiny_)));
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace goniocal::flash
