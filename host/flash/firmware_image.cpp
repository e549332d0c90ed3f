#include "flash/firmware_image.h"

#include <cstring>
#include <fstream>
#include <map>

#include "io/error.h"

extern "C" {
#include "goniocal/protocol/wire.h"
}

namespace goniocal::flash {
namespace {

[[noreturn]] void bad(const std::filesystem::path& path, const std::string& what) {
  throw Error(ErrorKind::bad_input, "firmware image '" + path.string() + "': " + what);
}

std::vector<uint8_t> read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, "cannot be opened");
  std::vector<uint8_t> bytes;
  char block[65536];
  while (in.read(block, sizeof block) || in.gcount() > 0) bytes.insert(bytes.end(), block, block + in.gcount());
  if (in.bad()) bad(path, "cannot be read");
  return bytes;
}

// Segments by address, merged into one image with 0xFF between them.
FirmwareImage assemble(const std::filesystem::path& path, const std::map<uint32_t, std::vector<uint8_t>>& segments) {
  if (segments.empty()) bad(path, "holds no loadable data");
  FirmwareImage image;
  image.source = path;
  image.base = segments.begin()->first;
  uint64_t end = image.base;
  for (const auto& [address, data] : segments) {
    if (address < end) bad(path, "segments overlap at address " + hex32(address));
    end = static_cast<uint64_t>(address) + data.size();
    // An Intel HEX record at 0xFFFFFFF0 or an ELF segment near the top can run past 4 GiB.
    if (end > (uint64_t(1) << 32)) bad(path, "data at " + hex32(address) + " runs past the end of the 32-bit address space");
  }
  // The largest STM32 flash is 4 MiB (goniocal's F405 has 1 MiB): an image spanning more is two
  // memories in one file (flash and option bytes, or SRAM), never a flash image. The bound also
  // keeps a small file from filling gigabytes with 0xFF.
  if (end - image.base > kMaxImageSpan) {
    bad(path, "spans " + std::to_string(end - image.base) + " bytes from " + hex32(image.base) + ", more than " +
                  std::to_string(kMaxImageSpan / (1024 * 1024)) + " MiB: its segments are far apart (flash and another memory?)");
  }
  image.bytes.assign(static_cast<size_t>(end - image.base), 0xFF);
  for (const auto& [address, data] : segments) {
    std::memcpy(image.bytes.data() + (address - image.base), data.data(), data.size());
  }
  return image;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

FirmwareImage load_hex(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) bad(path, "cannot be opened");
  std::map<uint32_t, std::vector<uint8_t>> segments;
  uint32_t upper = 0;  // from extended linear (04) or segment (02) address records
  bool ended = false;
  std::string line;
  std::vector<uint8_t> rec;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    // Made only for an error: a 1 MiB image has 32,768 lines.
    auto where = [number] { return "line " + std::to_string(number); };
    if (ended) bad(path, where() + ": data after the end-of-file record");
    if (line[0] != ':' || line.size() < 11 || line.size() % 2 == 0) bad(path, where() + ": not an Intel HEX record");
    rec.clear();
    for (size_t i = 1; i < line.size(); i += 2) {
      int hi = hex_digit(line[i]), lo = hex_digit(line[i + 1]);
      if (hi < 0 || lo < 0) bad(path, where() + ": a character that is not a hex digit");
      rec.push_back(static_cast<uint8_t>(hi * 16 + lo));
    }
    const size_t count = rec[0];
    if (rec.size() != count + 5) bad(path, where() + ": its byte count does not match its length");
    uint8_t sum = 0;
    for (uint8_t b : rec) sum = static_cast<uint8_t>(sum + b);
    if (sum != 0) bad(path, where() + ": checksum mismatch");
    const uint32_t offset = static_cast<uint32_t>(rec[1] << 8 | rec[2]);
    const uint8_t type = rec[3];
    const uint8_t* data = rec.data() + 4;
    switch (type) {
      case 0x00: {
        uint32_t address = upper + offset;
        // Consecutive records extend the segment they continue; keeps the map small.
        if (!segments.empty()) {
          auto& [last_address, last] = *segments.rbegin();
          if (last_address + last.size() == address) {
            last.insert(last.end(), data, data + count);
            break;
          }
        }
        if (segments.count(address)) bad(path, where() + ": data for an address given twice");
        segments[address].assign(data, data + count);
        break;
      }
      case 0x01: ended = true; break;
      case 0x02:
        if (count != 2) bad(path, where() + ": extended segment address record of wrong length");
        upper = static_cast<uint32_t>((data[0] << 8 | data[1]) << 4);
        break;
      case 0x04:
        if (count != 2) bad(path, where() + ": extended linear address record of wrong length");
        upper = static_cast<uint32_t>(data[0] << 8 | data[1]) << 16;
        break;
      case 0x03:
      case 0x05: break;  // start addresses: the vector table says where to start
      default: bad(path, where() + ": unknown record type " + std::to_string(type));
    }
  }
  if (!ended) bad(path, "has no end-of-file record: truncated?");
  return assemble(path, segments);
}

template <typename T>
T little_endian(const std::vector<uint8_t>& bytes, size_t offset) {
  T value = 0;
  for (size_t i = 0; i < sizeof(T); ++i) value = static_cast<T>(value | static_cast<T>(bytes[offset + i]) << (8 * i));
  return value;
}

FirmwareImage load_elf(const std::filesystem::path& path) {
  const std::vector<uint8_t> file = read_all(path);
  if (file.size() < 52 || std::memcmp(file.data(), "\x7f" "ELF", 4) != 0) bad(path, "is not an ELF file");
  if (file[4] != 1) bad(path, "is not a 32-bit ELF file");
  if (file[5] != 1) bad(path, "is not a little-endian ELF file");
  if (little_endian<uint16_t>(file, 18) != 40) bad(path, "is not an ARM ELF file (e_machine != EM_ARM)");
  const uint32_t phoff = little_endian<uint32_t>(file, 28);
  const uint16_t phentsize = little_endian<uint16_t>(file, 42);
  const uint16_t phnum = little_endian<uint16_t>(file, 44);
  if (phentsize < 32 || static_cast<uint64_t>(phoff) + static_cast<uint64_t>(phnum) * phentsize > file.size()) {
    bad(path, "program header table lies outside the file");
  }
  std::map<uint32_t, std::vector<uint8_t>> segments;
  for (uint16_t i = 0; i < phnum; ++i) {
    const size_t ph = phoff + static_cast<size_t>(i) * phentsize;
    const uint32_t type = little_endian<uint32_t>(file, ph);
    const uint32_t offset = little_endian<uint32_t>(file, ph + 4);
    const uint32_t physical = little_endian<uint32_t>(file, ph + 12);  // load address: .data's copy lives in flash
    const uint32_t file_size = little_endian<uint32_t>(file, ph + 16);
    if (type != 1 || file_size == 0) continue;  // PT_LOAD with bytes in the file only
    if (static_cast<uint64_t>(offset) + file_size > file.size()) {
      bad(path, "program header " + std::to_string(i) + " points past the end of the file");
    }
    if (segments.count(physical)) bad(path, "two segments load at the same address");
    segments[physical].assign(file.begin() + offset, file.begin() + offset + file_size);
  }
  return assemble(path, segments);
}

}  // namespace

std::string hex32(uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", value);
  return text;
}

FirmwareImage load_firmware_image(const std::filesystem::path& path, uint32_t bin_base) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".hex" || ext == ".ihex") return load_hex(path);
  if (ext == ".elf" || ext == ".axf") return load_elf(path);
  if (ext != ".bin") bad(path, "unknown format: the name must end in .bin, .hex or .elf");
  FirmwareImage image;
  image.source = path;
  image.base = bin_base;
  image.bytes = read_all(path);
  if (image.bytes.empty()) bad(path, "is empty");
  return image;
}

std::vector<uint16_t> TargetMemory::sectors_covering(uint32_t address, size_t size) const {
  std::vector<uint16_t> sectors;
  uint64_t start = flash_base;
  const uint64_t first = address, last = static_cast<uint64_t>(address) + size;
  for (size_t s = 0; s < sector_sizes.size(); ++s) {
    const uint64_t end = start + sector_sizes[s];
    if (start < last && first < end) sectors.push_back(static_cast<uint16_t>(s));
    start = end;
  }
  return sectors;
}

FirmwareRecord read_firmware_record(const FirmwareImage& image) {
  const std::string name = "firmware image '" + image.source.string() + "'";
  auto refuse = [&](const std::string& why) -> FirmwareRecord {
    throw Error(ErrorKind::incompatible, name + " " + why);
  };
  const std::vector<uint8_t>& b = image.bytes;
  const size_t at = FirmwareRecord::offset;
  if (b.size() < at + FirmwareRecord::size) return refuse("is too short to hold a goniocal version record");
  if (little_endian<uint32_t>(b, at) != FirmwareRecord::magic) {
    return refuse("has no goniocal version record at offset 0x200: not a goniocal rig firmware");
  }
  FirmwareRecord r;
  r.record_version = little_endian<uint16_t>(b, at + 0x04);
  if (r.record_version != 1 || little_endian<uint16_t>(b, at + 0x06) != FirmwareRecord::size) {
    return refuse("has a version record of an unknown layout (version " + std::to_string(r.record_version) + ")");
  }
  const uint32_t record_crc = little_endian<uint32_t>(b, at + 0x7C);
  if (gp_crc32(b.data() + at, 0x7C) != record_crc) return refuse("has a corrupted version record (CRC mismatch)");
  r.load_address = little_endian<uint32_t>(b, at + 0x08);
  r.image_size = little_endian<uint32_t>(b, at + 0x0C);
  r.image_crc32 = little_endian<uint32_t>(b, at + 0x10);
  r.mcu_dev_id = little_endian<uint16_t>(b, at + 0x14);
  r.board_id = little_endian<uint16_t>(b, at + 0x16);
  auto text = [&](size_t offset, size_t length) {
    const char* p = reinterpret_cast<const char*>(b.data() + at + offset);
    return std::string(p, strnlen(p, length));
  };
  r.firmware_version = text(0x1C, 32);
  r.build_id = text(0x3C, 48);
  r.board_name = text(0x6C, 16);
  if (r.image_size != b.size()) {
    return refuse("is " + std::to_string(b.size()) + " bytes but its record says " + std::to_string(r.image_size) +
                  ": truncated or padded");
  }
  // The image CRC reads both CRC fields as zero, so the record can hold it.
  std::vector<uint8_t> patched = b;
  std::fill_n(patched.begin() + static_cast<std::ptrdiff_t>(at + 0x10), 4, 0);
  std::fill_n(patched.begin() + static_cast<std::ptrdiff_t>(at + 0x7C), 4, 0);
  if (gp_crc32(patched.data(), patched.size()) != r.image_crc32) {
    return refuse("is corrupted: its CRC-32 does not match the one stamped in its version record");
  }
  return r;
}

FirmwareRecord check_image_fits_target(const FirmwareImage& image, const TargetMemory& target) {
  const std::string name = "firmware image '" + image.source.string() + "'";
  auto refuse = [&](const std::string& why) { throw Error(ErrorKind::incompatible, name + " " + why); };
  if (image.base != target.flash_base) {
    refuse("starts at " + hex32(image.base) + ", not at the flash base " + hex32(target.flash_base));
  }
  if (image.bytes.size() > target.flash_size) {
    refuse("is " + std::to_string(image.bytes.size()) + " bytes; the flash holds " + std::to_string(target.flash_size));
  }
  if (image.bytes.size() < 8) refuse("is too short to hold a vector table");
  const uint32_t stack = little_endian<uint32_t>(image.bytes, 0);
  const uint32_t reset = little_endian<uint32_t>(image.bytes, 4);
  auto inside = [](uint32_t a, uint32_t base, uint32_t size) { return a > base && a - base <= size; };
  if (!(inside(stack, target.sram_base, target.sram_size) || inside(stack, target.ccm_base, target.ccm_size)) ||
      stack % 4 != 0) {
    refuse("has no vector table for this MCU: initial stack pointer " + hex32(stack) +
           " is not an aligned address in SRAM or CCM");
  }
  if ((reset & 1u) == 0 || (reset & ~1u) < image.base || (reset & ~1u) >= image.end()) {
    refuse("has no vector table for this MCU: reset handler " + hex32(reset) +
           " is not a Thumb address inside the image");
  }
  FirmwareRecord record = read_firmware_record(image);
  if (record.load_address != target.flash_base) refuse("says it loads at " + hex32(record.load_address));
  if (record.mcu_dev_id != target.product_id) {
    char s[96];
    std::snprintf(s, sizeof s, "is built for MCU 0x%03x, not this rig's 0x%03x", record.mcu_dev_id, target.product_id);
    refuse(s);
  }
  return record;
}

}  // namespace goniocal::flash
