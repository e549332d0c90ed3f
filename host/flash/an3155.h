// The host side of the STM32 system-memory bootloader protocol over a UART (ST AN3155).
//
// Every command is a byte and its complement, answered by ACK (0x79) or NACK (0x1F); addresses
// go MSB first followed by their XOR; data blocks carry N-1 and an XOR checksum. A NACK or a
// silent device throws Error(communication) naming the command and the address.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "transport/transport.h"

namespace goniocal::flash {

struct BootloaderInfo {
  uint8_t version = 0;  // e.g. 0x31 for bootloader v3.1
  std::vector<uint8_t> commands;
  uint16_t product_id = 0;

  bool supports(uint8_t command) const;
};

struct Timeouts {
  std::chrono::milliseconds reply{500};
  std::chrono::milliseconds sector_erase{12000};  // a 128 KiB F4 sector takes up to ~2 s; mass erase ~16 s
  std::chrono::milliseconds mass_erase{40000};
};

class Bootloader {
 public:
  static constexpr uint8_t ack = 0x79, nack = 0x1F;
  static constexpr size_t max_block = 256;

  // The line runs 8E1 on a real UART (AN3155); a pty carries no parity, so the emulator runs 8N1.
  explicit Bootloader(transport::Transport& line, Timeouts timeouts = {});

  // Sends 0x7F until the device answers (ACK, or NACK from one already synchronised).
  void synchronise(int attempts = 5);
  BootloaderInfo identify();  // GET + GET_ID
  std::vector<uint8_t> read_memory(uint32_t address, size_t length);  // length 1..256
  void write_memory(uint32_t address, std::span<const uint8_t> data);  // length 1..256
  void erase_sectors(std::span<const uint16_t> sectors);               // EXTENDED_ERASE
  void mass_erase();
  void readout_unprotect();  // mass-erases; the chip resets
  // Readout protection (RDP level 1) refuses READ_MEMORY: asks for one byte at `address`
  // (a flash address) and says whether it was refused. Throws on anything but ACK or NACK.
  bool read_protected(uint32_t address);
  void go(uint32_t address);

 private:
  void send_command(uint8_t command, const char* name);
  void send_address(uint32_t address, const char* name);
  void expect_ack(const std::string& what, std::chrono::milliseconds timeout);
  uint8_t read_byte(const std::string& what, std::chrono::milliseconds timeout);
  std::vector<uint8_t> read_exactly(size_t n, const std::string& what);

  void discard_input();

  transport::Transport& line_;
  Timeouts timeouts_;
};

}  // namespace goniocal::flash
