#include "flash/an3155.h"

#include <algorithm>
#include <cstdio>

#include "flash/firmware_image.h"
#include "io/error.h"

namespace goniocal::flash {
namespace {

constexpr uint8_t cmd_get = 0x00, cmd_get_id = 0x02, cmd_read = 0x11, cmd_go = 0x21, cmd_write = 0x31,
                  cmd_extended_erase = 0x44, cmd_readout_unprotect = 0x92;

uint8_t xor_of(std::span<const uint8_t> bytes) {
  uint8_t x = 0;
  for (uint8_t b : bytes) x ^= b;
  return x;
}

[[noreturn]] void fail(const std::string& what) { throw Error(ErrorKind::communication, "bootloader: " + what); }

}  // namespace

bool BootloaderInfo::supports(uint8_t command) const {
  return std::find(commands.begin(), commands.end(), command) != commands.end();
}

Bootloader::Bootloader(transport::Transport& line, Timeouts timeouts) : line_(line), timeouts_(timeouts) {}

uint8_t Bootloader::read_byte(const std::string& what, std::chrono::milliseconds timeout) {
  uint8_t byte = 0;
  if (line_.read({&byte, 1}, timeout) != 1) fail("no answer to " + what + " within " + std::to_string(timeout.count()) + " ms");
  return byte;
}

std::vector<uint8_t> Bootloader::read_exactly(size_t n, const std::string& what) {
  std::vector<uint8_t> bytes(n);
  size_t got = 0;
  while (got < n) {
    size_t r = line_.read(std::span<uint8_t>(bytes).subspan(got), timeouts_.reply);
    if (r == 0) fail(what + ": only " + std::to_string(got) + " of " + std::to_string(n) + " bytes arrived");
    got += r;
  }
  return bytes;
}

void Bootloader::expect_ack(const std::string& what, std::chrono::milliseconds timeout) {
  const uint8_t reply = read_byte(what, timeout);
  if (reply == ack) return;
  if (reply == nack) fail(what + " was refused (NACK)");
  char s[8];
  std::snprintf(s, sizeof s, "0x%02x", reply);
  fail(what + ": expected ACK, got " + s + " (is this an STM32 bootloader at the right speed?)");
}

void Bootloader::send_command(uint8_t command, const char* name) {
  const uint8_t frame[2] = {command, static_cast<uint8_t>(command ^ 0xFF)};
  line_.write(frame);
  expect_ack(name, timeouts_.reply);
}

void Bootloader::send_address(uint32_t address, const char* name) {
  uint8_t frame[5] = {static_cast<uint8_t>(address >> 24), static_cast<uint8_t>(address >> 16),
                      static_cast<uint8_t>(address >> 8), static_cast<uint8_t>(address), 0};
  frame[4] = xor_of(std::span<const uint8_t>(frame, 4));
  line_.write(frame);
  expect_ack(std::string(name) + " address " + hex32(address), timeouts_.reply);
}

// Stale bytes (a late reply to a command we gave up on) would be read as the next answer.
void Bootloader::discard_input() {
  uint8_t scratch[256];
  while (line_.read(scratch, std::chrono::milliseconds(20)) > 0) {
  }
}

void Bootloader::synchronise(int attempts) {
  const uint8_t sync = 0x7F;
  for (int i = 0; i < attempts; ++i) {
    discard_input();
    line_.write({&sync, 1});
    uint8_t reply = 0;
    if (line_.read({&reply, 1}, timeouts_.reply) == 1 && (reply == ack || reply == nack)) {
      discard_input();
      return;
    }
  }
  fail("no answer to the 0x7F synchronisation byte after " + std::to_string(attempts) +
       " tries: is the MCU in its bootloader (BOOT0 high, then reset) and the cable connected?");
}

BootloaderInfo Bootloader::identify() {
  BootloaderInfo info;
  send_command(cmd_get, "GET");
  const uint8_t n = read_byte("GET", timeouts_.reply);
  std::vector<uint8_t> body = read_exactly(static_cast<size_t>(n) + 1, "GET");
  expect_ack("GET (end)", timeouts_.reply);
  info.version = body[0];
  info.commands.assign(body.begin() + 1, body.end());
  send_command(cmd_get_id, "GET_ID");
  const uint8_t id_length = read_byte("GET_ID", timeouts_.reply);
  std::vector<uint8_t> id = read_exactly(static_cast<size_t>(id_length) + 1, "GET_ID");
  expect_ack("GET_ID (end)", timeouts_.reply);
  info.product_id = static_cast<uint16_t>(id[0] << 8 | (id.size() > 1 ? id[1] : 0));
  return info;
}

std::vector<uint8_t> Bootloader::read_memory(uint32_t address, size_t length) {
  if (length == 0 || length > max_block) throw Error(ErrorKind::internal, "read_memory: length out of range");
  send_command(cmd_read, "READ_MEMORY (is the chip read-protected?)");
  send_address(address, "READ_MEMORY");
  const uint8_t count[2] = {static_cast<uint8_t>(length - 1), static_cast<uint8_t>((length - 1) ^ 0xFF)};
  line_.write(count);
  expect_ack("READ_MEMORY length at " + hex32(address), timeouts_.reply);
  return read_exactly(length, "READ_MEMORY at " + hex32(address));
}

bool Bootloader::read_protected(uint32_t address) {
  const uint8_t frame[2] = {cmd_read, static_cast<uint8_t>(cmd_read ^ 0xFF)};
  line_.write(frame);
  const uint8_t reply = read_byte("READ_MEMORY", timeouts_.reply);
  if (reply == nack) return true;
  if (reply != ack) {
    char s[8];
    std::snprintf(s, sizeof s, "0x%02x", reply);
    fail(std::string("READ_MEMORY: expected ACK or NACK, got ") + s);
  }
  send_address(address, "READ_MEMORY");
  const uint8_t count[2] = {0x00, 0xFF};
  line_.write(count);
  expect_ack("READ_MEMORY length at " + hex32(address), timeouts_.reply);
  read_exactly(1, "READ_MEMORY at " + hex32(address));
  return false;
}

void Bootloader::write_memory(uint32_t address, std::span<const uint8_t> data) {
  if (data.empty() || data.size() > max_block) throw Error(ErrorKind::internal, "write_memory: length out of range");
  send_command(cmd_write, "WRITE_MEMORY");
  send_address(address, "WRITE_MEMORY");
  std::vector<uint8_t> frame;
  frame.reserve(data.size() + 2);
  frame.push_back(static_cast<uint8_t>(data.size() - 1));
  frame.insert(frame.end(), data.begin(), data.end());
  frame.push_back(xor_of(frame));
  line_.write(frame);
  expect_ack("WRITE_MEMORY of " + std::to_string(data.size()) + " bytes at " + hex32(address) +
                 " (not erased, write-protected, or corrupted on the way)",
             timeouts_.reply);
}

void Bootloader::erase_sectors(std::span<const uint16_t> sectors) {
  if (sectors.empty()) return;
  send_command(cmd_extended_erase, "EXTENDED_ERASE");
  std::vector<uint8_t> frame;
  const uint16_t n = static_cast<uint16_t>(sectors.size() - 1);
  frame.push_back(static_cast<uint8_t>(n >> 8));
  frame.push_back(static_cast<uint8_t>(n));
  for (uint16_t s : sectors) {
    frame.push_back(static_cast<uint8_t>(s >> 8));
    frame.push_back(static_cast<uint8_t>(s));
  }
  frame.push_back(xor_of(frame));
  line_.write(frame);
  expect_ack("EXTENDED_ERASE of " + std::to_string(sectors.size()) + " sector(s)",
             timeouts_.sector_erase * static_cast<int>(sectors.size()));
}

void Bootloader::mass_erase() {
  send_command(cmd_extended_erase, "EXTENDED_ERASE");
  const uint8_t frame[3] = {0xFF, 0xFF, 0x00};
  line_.write(frame);
  expect_ack("mass erase", timeouts_.mass_erase);
}

void Bootloader::readout_unprotect() {
  send_command(cmd_readout_unprotect, "READOUT_UNPROTECT");
  expect_ack("READOUT_UNPROTECT (mass erase)", timeouts_.mass_erase);
}

void Bootloader::go(uint32_t address) {
  send_command(cmd_go, "GO");
  send_address(address, "GO");
}

}  // namespace goniocal::flash
