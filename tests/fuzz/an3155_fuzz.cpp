// libFuzzer target: the AN3155 (STM32 ROM bootloader) client (host/flash/an3155.cpp) and the
// flashing sequence on top of it (host/flash/flasher.cpp), answered by random replies.
//
// The client talks to a transport::Transport; here that is an in-memory line whose far end
// answers every write with the next reply of the input: a 16-bit little-endian length, then
// that many bytes (what is left when the input is shorter). Reads take what has arrived and
// return 0 (a timeout) when nothing has; nothing waits. Byte 0 of the input chooses:
//   even: flash_image of a small valid image (GO after it when bit 1 is set); replies from byte 1
//   odd:  every Bootloader command in turn (synchronise, identify, read and write memory at an
//         address from bytes 1-2, sector erase, mass erase, readout unprotect, GO; replies from
//         byte 3), each one whatever became of the one before, as a caller that retries would.
// What must hold besides no crash, leak, hang or UB: every refusal is Error(communication) (or,
// from flash_image, Error(incompatible), or Error(rig_fault) for a read-protected chip) with a
// message, and a flash_image that fails after it began erasing says what state the flash is in
// (partly written, written but not started, or nothing written);
// every frame the client sends carries its check (a command its complement, an address or block
// its XOR); a read returns exactly the bytes asked for; a flash_image that succeeds erased
// exactly the image's sectors, verified every byte, and sent GO only when asked to.
// FUZZ_TRACE=1 an3155_fuzz FILE prints how each step ended.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "flash/an3155.h"
#include "flash/flasher.h"
#include "fuzz_support.h"
#include "reply_line.h"

using namespace goniocal;
using fuzz::ReplyLine;
using fuzz::tiny_image;

namespace {

void flash_once(ReplyLine& line, flash::Bootloader& bootloader, bool go) {
  flash::FlashOptions options;
  options.start_after = go;
  flash::FlashReport report;
  std::string why;
  bool ok = false;
  try {
    report = flash::flash_image(bootloader, tiny_image(), options);
    ok = true;
  } catch (const Error& e) {
    const bool read_protected = e.kind() == ErrorKind::rig_fault && std::string(e.what()).find("read-protected") != std::string::npos;
    if (e.kind() != ErrorKind::communication && e.kind() != ErrorKind::incompatible && !read_protected)
      fuzz::fail(std::string("flash_image: unexpected error kind: ") + e.what());
    why = e.what();
    if (why.empty()) fuzz::fail("an error without a message");
  } catch (const std::exception& e) {
    fuzz::fail(std::string("escaped exception (not goniocal::Error): ") + e.what());
  }
  if (std::getenv("FUZZ_TRACE")) std::fprintf(stderr, "flash_image: %s\n", ok ? "flashed" : why.c_str());
  if (!ok) {
    if (line.erase_sent && why.find("bootloader can always be entered again") == std::string::npos &&
        why.find("written and verified, only not started") == std::string::npos &&
        why.find("nothing was written") == std::string::npos)
      fuzz::fail("a failure after erasing began that does not say what state the flash is in: " + why);
    return;
  }
  const auto& image = tiny_image();
  if (report.sectors_erased != options.target.sectors_covering(image.base, image.bytes.size()))
    fuzz::fail("flashed with other sectors erased than the image covers");
  if (report.bytes_verified != image.bytes.size()) fuzz::fail("flashed without verifying every byte");
  if (report.bytes_written == 0 || report.bytes_written > image.bytes.size()) fuzz::fail("an impossible count of bytes written");
  if (line.go_sent != go) fuzz::fail(go ? "flashed but never started" : "started although asked not to");
}

template <typename F>
void command(const char* name, F&& f) {
  std::string why;
  const bool ok = fuzz::accepts(f, ErrorKind::communication, &why);
  if (std::getenv("FUZZ_TRACE")) std::fprintf(stderr, "%s: %s\n", name, ok ? "ok" : why.c_str());
}

void every_command(flash::Bootloader& bootloader, uint32_t address) {
  command("synchronise", [&] { bootloader.synchronise(2); });
  command("identify", [&] { (void)bootloader.identify(); });
  const size_t length = 1 + address % flash::Bootloader::max_block;
  command("read_memory", [&] {
    if (bootloader.read_memory(address, length).size() != length) fuzz::fail("read_memory returned another length");
  });
  std::vector<uint8_t> block(1 + (address >> 8) % flash::Bootloader::max_block, 0x5A);
  command("write_memory", [&] { bootloader.write_memory(address, block); });
  const uint16_t sectors[] = {0, static_cast<uint16_t>(address & 0xFF), 11};
  command("erase_sectors", [&] { bootloader.erase_sectors(sectors); });
  command("mass_erase", [&] { bootloader.mass_erase(); });
  command("readout_unprotect", [&] { bootloader.readout_unprotect(); });
  command("go", [&] { bootloader.go(address); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  if (data[0] % 2 == 0) {
    ReplyLine line(data + 1, size - 1);
    flash::Bootloader bootloader(line);
    flash_once(line, bootloader, data[0] & 2);
  } else if (size >= 3) {
    ReplyLine line(data + 3, size - 3);
    flash::Bootloader bootloader(line);
    every_command(bootloader, 0x08000000u + (uint32_t(data[1]) << 8 | data[2]));
  }
  return 0;
}
