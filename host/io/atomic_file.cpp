#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "io/error.h"
#include "io/verbosity.h"

namespace goniocal::io {
namespace {

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& path, int err) {
  throw Error(ErrorKind::io, what + " '" + path.string() + "': " + std::strerror(err));
}

}  // namespace

void sync_parent_directory(const std::filesystem::path& path) {
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail("cannot open directory", dir, errno);
  if (::fsync(fd) != 0 && errno != EINVAL) {
    int err = errno;
    ::close(fd);
    fail("cannot sync directory", dir, err);
  }
  ::close(fd);
}

void create_directories_durably(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> made;  // innermost first
  for (fs::path p = dir; !p.empty(); p = p.parent_path()) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) break;
    made.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail("cannot create directory", dir, ec.value());
  // Outermost first: a directory's entry is synced into a parent that is itself durable.
  for (auto it = made.rbegin(); it != made.rend(); ++it) sync_parent_directory(*it);
}

namespace {

// ".NAME.tmpXXXXXX" with mkstemp's six characters from [A-Za-z0-9].
bool is_abandoned_temporary(const std::string& name) {
  constexpr std::string_view suffix = ".tmp";
  if (name.size() < 1 + 1 + suffix.size() + 6 || name[0] != '.') return false;
  const size_t at = name.size() - 6 - suffix.size();
  if (name.compare(at, suffix.size(), suffix) != 0) return false;
  for (size_t i = name.size() - 6; i < name.size(); ++i) {
    const char c = name[i];
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))) return false;
  }
  return true;
}

}  // namespace

size_t remove_abandoned_temporaries(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  size_t removed = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    std::error_code entry_ec;
    if (!entry.is_regular_file(entry_ec) || !is_abandoned_temporary(entry.path().filename().string())) continue;
    if (::unlink(entry.path().c_str()) != 0 && errno != ENOENT) fail("cannot remove the abandoned temporary", entry.path(), errno);
    ++removed;
  }
  if (ec) fail("cannot list directory", dir, ec.value());
  if (removed > 0) sync_parent_directory(dir / ".");
  return removed;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  std::filesystem::path dir = path.parent_path();
  std::string temp_template = (dir.empty() ? std::filesystem::path(".") : dir).string() + "/." +
                              path.filename().string() + ".tmpXXXXXX";
  int fd = ::mkstemp(temp_template.data());
  if (fd < 0) fail("cannot create a temporary file beside", path, errno);
  const std::filesystem::path temp_path = temp_template;
  auto abandon = [&](const char* what) {
    int err = errno;
    ::close(fd);
    ::unlink(temp_path.c_str());
    fail(what, path, err);
  };
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("cannot write");
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) abandon("cannot set permissions of");
  if (::fsync(fd) != 0) abandon("cannot sync");
  if (::close(fd) != 0) {
    int err = errno;
    ::unlink(temp_path.c_str());
    fail("cannot close", path, err);
  }
  if (::rename(temp_path.c_str(), path.c_str()) != 0) {
    int err = errno;
    ::unlink(temp_path.c_str());
    fail("cannot rename the temporary file onto", path, err);
  }
  sync_parent_directory(path);
  detail("wrote %s (%zu bytes)", path.c_str(), contents.size());
}

}  // namespace goniocal::io
