// libFuzzer target: the run journal's reader and its torn-line repair
// (host/acquisition/journal.cpp), on truncated and corrupted journals.
//
// Input: byte 0 selects what is done to the rest before it is written as the journal:
//   bit 0  append a correct " *<crc>" to every line, so corrupted *records* get past the CRC
//          and reach the JSON reader (random bytes almost never match a CRC)
//   bit 1  cut the file short by byte 1 bytes (a write torn by a crash)
// The reader must refuse corruption with Error(bad_input), accept a torn last line, account for
// every byte, and a JournalWriter opened on it must cut the torn line and append cleanly.
//
// A custom mutator (LLVMFuzzerCustomMutator below) knows the line format: most of the time it
// mutates one line's JSON text and writes the line's right CRC after it, or duplicates, drops or
// swaps whole lines, or tears the last one, so a journal from the corpus stays one the reader
// takes line by line instead of one it stops at on the first checksum.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>
#include <filesystem>
#include <set>
#include <string>

#include "acquisition/journal.h"
#include "fuzz_support.h"
#include "goniocal/protocol/wire.h"

using namespace goniocal;

namespace {

std::string with_checksums(const std::string& text) {
  std::string out;
  size_t start = 0;
  while (start < text.size()) {
    size_t newline = text.find('\n', start);
    const bool complete = newline != std::string::npos;
    const std::string line = text.substr(start, complete ? newline - start : std::string::npos);
    char crc[16];
    std::snprintf(crc, sizeof crc, " *%08x", gp_crc32(reinterpret_cast<const uint8_t*>(line.data()), line.size()));
    out += line + crc;
    if (complete) out += '\n';
    start = complete ? newline + 1 : text.size();
  }
  return out;
}

// Splits journal text into its lines (each without its newline; `last_complete` says whether the
// text ends in one).
std::vector<std::string> lines_of(const std::string& text, bool& last_complete) {
  std::vector<std::string> lines;
  size_t start = 0;
  last_complete = true;
  while (start < text.size()) {
    const size_t newline = text.find('\n', start);
    if (newline == std::string::npos) {
      lines.push_back(text.substr(start));
      last_complete = false;
      break;
    }
    lines.push_back(text.substr(start, newline - start));
    start = newline + 1;
  }
  return lines;
}

// The JSON text of a line, without its " *xxxxxxxx" (if it has one).
std::string body_of(const std::string& line) {
  const size_t star = line.rfind(" *");
  return star != std::string::npos && line.size() - star == 10 ? line.substr(0, star) : line;
}

std::string checksummed(const std::string& body) {
  char crc[16];
  std::snprintf(crc, sizeof crc, " *%08x", gp_crc32(reinterpret_cast<const uint8_t*>(body.data()), body.size()));
  return body + crc;
}

}  // namespace

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
  std::minstd_rand rng(seed);
  if (size < 2 || max_size < 16 || rng() % 5 == 0) return LLVMFuzzerMutate(data, size, max_size);
  std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  bool last_complete = true;
  std::vector<std::string> lines = lines_of(text, last_complete);
  if (lines.empty()) lines.push_back("{}");
  const size_t pick = rng() % lines.size();
  switch (rng() % 8) {
    case 0:  // a position recorded twice
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(rng() % (lines.size() + 1)), lines[pick]);
      break;
    case 1:  // a line lost
      if (lines.size() > 1) lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(pick));
      break;
    case 2:  // two lines swapped
      std::swap(lines[pick], lines[rng() % lines.size()]);
      break;
    case 3:  // the last line torn at a byte (a power cut)
      lines.back().resize(rng() % (lines.back().size() + 1));
      last_complete = false;
      break;
    default: {  // one record's text mutated, with its right checksum
      std::string body = body_of(lines[pick]);
      if (body.empty()) body = "{}";
      const size_t used = body.size();
      const size_t room = std::max<size_t>(used * 2, 64);
      body.resize(room);
      body.resize(LLVMFuzzerMutate(reinterpret_cast<uint8_t*>(body.data()), used, room));
      body.erase(std::remove(body.begin(), body.end(), '\n'), body.end());
      lines[pick] = checksummed(body);
      break;
    }
  }
  std::string out;
  for (size_t i = 0; i < lines.size(); ++i) {
    out += lines[i];
    if (i + 1 < lines.size() || last_complete) out += '\n';
  }
  data[0] = static_cast<uint8_t>(data[0] & ~1u);  // the checksums are the mutator's: none added
  if (out.size() > max_size - 2) out.resize(max_size - 2);
  std::memcpy(data + 2, out.data(), out.size());
  return out.size() + 2;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t mode = data[0];
  std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  if (mode & 1u) text = with_checksums(text);
  if (mode & 2u) text.resize(text.size() - std::min<size_t>(data[1], text.size()));
  // In memory: every append is fdatasync'd, which on a disk made this target 2.4x slower.
  const auto path =
      fuzz::write_scratch("journal.jsonl", reinterpret_cast<const uint8_t*>(text.data()), text.size(), true);

  acquisition::JournalContents contents;
  if (!fuzz::accepts([&] { contents = acquisition::read_journal(path); })) return 0;
  if (contents.valid_bytes + contents.torn_bytes != text.size()) fuzz::fail("journal bytes not accounted for");
  if (contents.valid_bytes > 0 && text[contents.valid_bytes - 1] != '\n') fuzz::fail("valid part ends mid-line");
  std::set<int> indices;
  for (const auto& o : contents.observations) {
    if (!indices.insert(o.index).second) fuzz::fail("a position accepted twice");
  }

  // Reopening for the next append cuts the torn line; one more record reads back cleanly.
  {
    acquisition::JournalWriter writer(path);
    if (writer.existing().observations.size() != contents.observations.size()) fuzz::fail("writer read otherwise");
    writer.append(acquisition::JournalNote{"fuzz", "appended after reopening", 1});
  }
  acquisition::JournalContents after;
  if (!fuzz::accepts([&] { after = acquisition::read_journal(path); }))
    fuzz::fail("the journal is unreadable after a clean append");
  if (after.torn_bytes != 0) fuzz::fail("torn bytes left after the writer's repair");
  if (after.observations.size() != contents.observations.size() || after.notes.size() != contents.notes.size() + 1)
    fuzz::fail("records lost or added by reopening and appending");
  return 0;
}
