// Entering the ROM bootloader without a jumper, through the USB-serial adapter's DTR/RTS lines
// wired to BOOT0 and NRST, described as stm32flash's -i does:
//   "[-]line[&[-]line...][,...][:exit sequence]"  e.g. "-rts&dtr,rts:rts"
// Each comma-separated step sets the named lines ("-" drives a line low, otherwise high), then
// waits 100 ms; the part after ':' is played to leave the bootloader (run the firmware).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "transport/transport.h"

namespace goniocal::flash {

struct LineLevels {
  int dtr = -1;  // -1: leave as it is; 0 low; 1 high
  int rts = -1;
};

struct EntrySequence {
  std::vector<LineLevels> enter;
  std::vector<LineLevels> exit;
};

// Throws Error(usage) naming the step it cannot read.
EntrySequence parse_entry_sequence(const std::string& text);

// Sets each step's lines, then waits `hold` (stm32flash waits 100 ms) so the MCU sees the levels.
// Throws Error(device) for a port without modem-control lines.
void play_sequence(transport::Transport& line, const std::vector<LineLevels>& steps,
                   std::chrono::milliseconds hold = std::chrono::milliseconds(100));

}  // namespace goniocal::flash
