// A few file operations of goniocal's io, run under the power-loss trace shim by
// power_loss_model_test.cpp to pin the replay's model and the io layer's syncs.
//   power_loss_probe MODE ROOT
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "acquisition/journal.h"
#include "io/atomic_file.h"

extern "C" {
#include "stm32rom.h"
}

namespace {
void no_transmit(void*, const uint8_t*, size_t) {}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: power_loss_probe MODE ROOT\n");
    return 2;
  }
  namespace io = goniocal::io;
  const std::string mode = argv[1];
  const std::filesystem::path root = argv[2];
  if (mode == "durable-dirs") {
    io::create_directories_durably(root / "a" / "b");
    io::write_file_atomically(root / "a" / "b" / "f", "new");
  } else if (mode == "plain-dirs") {
    std::filesystem::create_directories(root / "a" / "b");
    io::write_file_atomically(root / "a" / "b" / "f", "new");
  } else if (mode == "unsynced") {
    const int fd = ::open((root / "f").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0 || ::write(fd, "hello", 5) != 5 || ::close(fd) != 0) return 1;
    io::sync_parent_directory(root / "f");  // the name is durable, the data is not
  } else if (mode == "replace") {
    io::write_file_atomically(root / "r", "old");
    io::write_file_atomically(root / "r", "new");
  } else if (mode == "journal") {
    goniocal::acquisition::JournalWriter journal(root / "journal");
    for (int i = 0; i < 3; ++i) journal.append(goniocal::acquisition::JournalNote{"note", "line " + std::to_string(i), 0});
  } else if (mode == "reused-descriptor") {
    // closedir(3) closes inside libc, out of the shim's sight; the socket then gets the
    // directory's descriptor number, and what goes through it is no file's data.
    io::write_file_atomically(root / "f", "kept");
    for (const auto& entry : std::filesystem::directory_iterator(root)) (void)entry;
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) != 0 || ::write(fds[0], "not a file", 10) != 10) return 1;
    ::close(fds[0]);
    ::close(fds[1]);
  } else if (mode == "rom-image") {  // goniocal-stm32rom's flash image, saved twice
    static struct stm32rom rom;  // 1.2 MiB: not on the stack
    stm32rom_init(&rom, no_transmit, nullptr);
    const std::string image = (root / "flash.bin").string();
    for (uint8_t version = 1; version <= 2; ++version) {
      rom.flash[0] = version;
      if (stm32rom_save_image(&rom, image.c_str()) != 0) return 1;
    }
  } else {
    std::fprintf(stderr, "power_loss_probe: unknown mode '%s'\n", mode.c_str());
    return 2;
  }
  return 0;
}
