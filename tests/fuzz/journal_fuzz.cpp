// libFuzzer target: the run journal's reader and its torn-line repair
// (host/acquisition/journal.cpp), on truncated and corrupted journals.
//
// Input: byte 0 selects what is done to the rest before it is written as the journal:
//   bit 0  append a correct " *<crc>" to every line, so corrupted *records* get past the CRC
//          and reach the JSON reader (random bytes almost never match a CRC)
//   bit 1  cut the file short by byte 1 bytes (a write torn by a crash)
// The reader must refuse corruption with Error(bad_input), accept a torn last line, account for
// every byte, and a JournalWriter opened on it must cut the torn line and append cleanly.
#include <cstdint>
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

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t mode = data[0];
  std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  if (mode & 1u) text = with_checksums(text);
  if (mode & 2u) text.resize(text.size() - std::min<size_t>(data[1], text.size()));
  const auto path = fuzz::write_scratch("journal.jsonl", reinterpret_cast<const uint8_t*>(text.data()), text.size());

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
