// Flashing the emulated rig controller as a person flashes the real one: the running firmware is
// asked into its ROM bootloader over the goniocal protocol, the image is written and verified,
// and the rig then answers IDENTIFY with the version just written.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "child_process.h"
#include "flash/firmware_image.h"

namespace goniocal::flash {
namespace {

using goniocal::testing::ChildProcess;
using goniocal::testing::run_command;
using goniocal::testing::TempDir;
using namespace std::chrono_literals;

struct EmulatorWithFlash {
  explicit EmulatorWithFlash(const TempDir& dir) {
    process = std::make_unique<ChildProcess>(std::vector<std::string>{
        GONIOCAL_EMULATOR, "--flash", (dir / "chip.img").string(), "--control", (dir / "control").string()});
    pty = process->wait_for_line("pty ", 30s).value_or("");
    EXPECT_TRUE(process->wait_for_line("ready", 30s));
  }
  nlohmann::json info() const {
    auto r = run_command({GONIOCAL_CLI, "rig", "info", "--port", pty, "--json"}, 60s);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out)["identity"] : nlohmann::json();
  }
  std::unique_ptr<ChildProcess> process;
  std::string pty;
};

TEST(FlashEmulator, ThroughTheProtocolIntoTheBootloaderAndBackWithTheNewVersion) {
  TempDir dir;
  EmulatorWithFlash rig(dir);
  EXPECT_EQ(rig.info()["build_id"], "sim") << "the emulator's built-in firmware runs first";

  const FirmwareImage image = load_firmware_image(GONIOCAL_FIRMWARE_ELF);
  const FirmwareRecord record = check_image_fits_target(image, TargetMemory{});
  auto r = run_command({GONIOCAL_CLI, "flash", GONIOCAL_FIRMWARE_ELF, "--port", rig.pty, "--json"}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto out = nlohmann::json::parse(r.out);
  EXPECT_EQ(out["before"]["build_id"], "sim");
  EXPECT_EQ(out["after"]["firmware_version"], record.firmware_version);
  const std::string reported = rig.info()["build_id"];
  EXPECT_FALSE(reported.empty());
  EXPECT_EQ(record.build_id.compare(0, reported.size(), reported), 0) << reported << " vs " << record.build_id;
  EXPECT_EQ(rig.info()["board"], record.board_name) << "IDENTIFY names the flashed image's board";
}

// The real firmware's main.c checks its image at startup and jumps back to the ROM bootloader
// when the CRC does not match: GO into a corrupt image leaves the emulated chip there too, and
// `goniocal flash` as typed (no --entry) finds it waiting and recovers it.
TEST(FlashEmulator, GoIntoACorruptImageLandsBackInTheRomBootloader) {
  TempDir dir;
  EmulatorWithFlash rig(dir);
  if (std::string(STM32FLASH).empty()) GTEST_SKIP() << "stm32flash not installed";
  FirmwareImage image = load_firmware_image(GONIOCAL_FIRMWARE_ELF);
  image.bytes.at(0x1000) ^= 0x01;  // past the record: only the image CRC can tell
  {
    std::ofstream out(dir / "corrupt.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(image.bytes.data()), static_cast<std::streamsize>(image.bytes.size()));
  }
  ASSERT_EQ(run_command({GONIOCAL_CLI, "flash", GONIOCAL_FIRMWARE_ELF, "--port", rig.pty, "--no-start"}, 120s).exit_code, 0);
  auto r = run_command({STM32FLASH, "-m", "8n1", "-w", (dir / "corrupt.bin").string(), "-g", "0x08000000", rig.pty}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = run_command({GONIOCAL_CLI, "flash", GONIOCAL_FIRMWARE_ELF, "--port", rig.pty}, 120s);
  ASSERT_EQ(r.exit_code, 0) << "no 'reset bootloader' needed: " << r.err;
  EXPECT_NE(r.err.find("the ROM bootloader did"), std::string::npos) << r.err;
  EXPECT_FALSE(rig.info().empty());
}

TEST(FlashEmulator, AChipLeftWithoutBootableFirmwareIsRecoveredThroughTheRomBootloader) {
  TempDir dir;
  EmulatorWithFlash rig(dir);
  // A client we did not write puts garbage into the flash and starts it: the MCU hangs.
  if (std::string(STM32FLASH).empty()) GTEST_SKIP() << "stm32flash not installed";
  ASSERT_EQ(run_command({GONIOCAL_CLI, "flash", GONIOCAL_FIRMWARE_ELF, "--port", rig.pty, "--no-start"}, 120s).exit_code, 0);
  std::ofstream(dir / "garbage.bin", std::ios::binary) << std::string(4096, '\x5a');
  auto r = run_command({STM32FLASH, "-m", "8n1", "-w", (dir / "garbage.bin").string(), "-g", "0x08000000", rig.pty}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = run_command({GONIOCAL_CLI, "rig", "info", "--port", rig.pty}, 60s);
  EXPECT_EQ(r.exit_code, 5) << "a hung MCU does not answer: " << r.out << r.err;

  // The person resets the board into the ROM bootloader and flashes again.
  r = run_command({"sh", "-c", "echo 'reset bootloader' | socat - UNIX-CONNECT:" + (dir / "control").string()}, 10s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_command({GONIOCAL_CLI, "flash", GONIOCAL_FIRMWARE_ELF, "--port", rig.pty, "--entry", "none"}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(rig.info().empty());
}

}  // namespace
}  // namespace goniocal::flash
