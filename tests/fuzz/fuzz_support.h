// Helpers shared by the C++ libFuzzer targets.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include <unistd.h>

#include "io/error.h"

namespace goniocal::fuzz {

// Prints why and aborts: libFuzzer then saves the input as a crash.
[[noreturn]] inline void fail(const std::string& why) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", why.c_str());
  std::abort();
}

// Runs `parse`. Bad input must end in goniocal::Error of the kind `allowed` (bad_input unless
// said otherwise) with a message; any other exception is a bug. Returns true when it succeeded;
// `why` (if given) receives the message of the refusal.
template <typename F>
bool accepts(F&& parse, ErrorKind allowed = ErrorKind::bad_input, std::string* why = nullptr) {
  try {
    parse();
    return true;
  } catch (const Error& e) {
    if (e.kind() != allowed) fail(std::string("unexpected error kind ") + std::to_string(int(e.kind())) + ": " + e.what());
    if (std::string_view(e.what()).empty()) fail("an error without a message");
    if (why) *why = e.what();
    return false;
  } catch (const std::exception& e) {
    fail(std::string("escaped exception (not goniocal::Error): ") + e.what());
  }
}

// A file of this process's own in the temporary directory, for readers that take a path. The
// directory goes when the process exits normally (libFuzzer's end of -max_total_time/-runs).
// `in_memory`: in /dev/shm when there is one (tmpfs: fsync returns at once), for targets whose
// code under test syncs every write (the journal: 2.4x the executions per second measured).
inline std::filesystem::path scratch_file(const std::string& name, bool in_memory = false) {
  struct ScratchDir {
    std::filesystem::path path;
    explicit ScratchDir(const std::filesystem::path& base) : path(base / ("goniocal-fuzz-" + std::to_string(::getpid()))) {
      std::filesystem::create_directories(path);
    }
    ~ScratchDir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  if (in_memory) {
    std::error_code ec;
    static const ScratchDir shm(std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                                             : std::filesystem::temp_directory_path());
    return shm.path / name;
  }
  static const ScratchDir dir(std::filesystem::temp_directory_path());
  return dir.path / name;
}

inline std::filesystem::path write_scratch(const std::string& name, const uint8_t* data, size_t size,
                                           bool in_memory = false) {
  const std::filesystem::path path = scratch_file(name, in_memory);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) fail("cannot write " + path.string());
  return path;
}

inline std::filesystem::path write_scratch(const std::string& name, const std::string& text) {
  return write_scratch(name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

// The round trip every reader with a writer owes. `parse(text, name)` reads a document (name:
// the file name its errors must carry), `write(value)` writes one. The input either is refused
// (Error(bad_input), checked by accepts) or reads; then what it reads writes out a document that
// reads back and writes out byte for byte the same. Returns what the input read as, if it did.
template <typename Parse, typename Write>
auto round_trip(const uint8_t* data, size_t size, const std::string& what, Parse&& parse, Write&& write)
    -> std::optional<std::decay_t<std::invoke_result_t<Parse&, const std::string&, const std::string&>>> {
  using Value = std::decay_t<std::invoke_result_t<Parse&, const std::string&, const std::string&>>;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<Value> value;
  if (!accepts([&] { value = parse(text, "fuzz-" + what); })) return std::nullopt;
  const std::string written = write(*value);
  std::optional<Value> back;
  std::string why;
  if (!accepts([&] { back = parse(written, "again-" + what); }, ErrorKind::bad_input, &why))
    fail("the " + what + " writer wrote what its reader refuses: " + why + "\n" + written);
  if (write(*back) != written) fail("the " + what + " round trip changed it:\n" + written);
  return value;
}

}  // namespace goniocal::fuzz
