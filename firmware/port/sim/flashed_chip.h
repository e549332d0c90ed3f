// The emulated MCU's flash and its ROM bootloader (ST AN3155, modelled by firmware/stm32rom):
// what ENTER_BOOTLOADER jumps to, what a flasher writes into, and what GO boots. The flash
// lives in a file (1 MiB + option bytes) so that what was flashed survives the emulator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

struct stm32rom;

namespace goniocal::sim {

class FlashedChip {
 public:
  using Transmit = std::function<void(const uint8_t* bytes, size_t length)>;
  // Loads `path` (an absent file is a chip whose flash holds the built-in emulator firmware).
  // Throws std::runtime_error naming the file when it cannot be read.
  FlashedChip(const std::string& path, Transmit transmit);
  ~FlashedChip();

  struct Firmware {
    std::string version, build_id, board;  // board: the record's board name ("" when never flashed)
  };
  // What the flash boots: its goniocal version record, checked as the firmware checks itself
  // (magic, layout, record CRC, image CRC, MCU). nullopt, with problem() saying why, when the
  // chip would not run it; for a chip never flashed, the built-in firmware's identity.
  std::optional<Firmware> firmware() const;
  const std::string& problem() const { return problem_; }
  // A goniocal image (its record's magic is there) that failed a check: its own startup code
  // finds that and jumps back to the ROM bootloader (firmware/port/stm32f4/main.c). Anything
  // else that does not boot leaves the MCU hung.
  bool falls_back_to_bootloader() const { return fallback_; }
  // A reset that runs the flash: firmware(), and when that is a goniocal image failing its
  // check, the chip waits in the ROM bootloader (in_bootloader() is then true).
  std::optional<Firmware> boot();
  // The board name IDENTIFY reports after boot(): the image's record's, or nullptr (the
  // built-in firmware's own).
  const char* booted_board() const { return booted_board_.empty() ? nullptr : booted_board_.c_str(); }

  void enter_bootloader();  // a reset with BOOT0 high
  bool in_bootloader() const { return in_bootloader_; }
  // Feeds bytes to the bootloader; true when GO left it for the flash (the caller boots).
  bool receive(const uint8_t* bytes, size_t length);

 private:
  std::string path_;
  bool flashed_ = false;  // the file existed or something was written
  bool in_bootloader_ = false;
  std::unique_ptr<stm32rom> rom_;
  Transmit transmit_;
  mutable std::string problem_;
  mutable bool fallback_ = false;
  std::string booted_board_;
};

}  // namespace goniocal::sim
