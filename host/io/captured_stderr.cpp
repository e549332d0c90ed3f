#include "io/captured_stderr.h"

#include <unistd.h>

#include <cstdio>

namespace goniocal::io {
namespace {

class Redirect {
 public:
  Redirect() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (!file_) return;
    saved_ = ::dup(2);
    if (saved_ < 0 || ::dup2(::fileno(file_), 2) < 0) restore();
  }
  ~Redirect() { restore(); }
  Redirect(const Redirect&) = delete;
  Redirect& operator=(const Redirect&) = delete;

  std::string text() {
    restore();
    if (!file_) return {};
    std::string all;
    std::rewind(file_);
    char buffer[512];
    size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, file_)) > 0 && all.size() < 4096) all.append(buffer, n);
    std::fclose(file_);
    file_ = nullptr;
    std::string line;
    for (char c : all) {
      if (c == '\n') {
        while (!line.empty() && line.back() == ' ') line.pop_back();
        if (!line.empty() && line.back() != ';') line += ';';
        line += ' ';
      } else {
        line += c;
      }
    }
    while (!line.empty() && (line.back() == ' ' || line.back() == ';')) line.pop_back();
    return line;
  }

 private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
  }
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

}  // namespace

std::string capture_stderr(const std::function<void()>& call) {
  Redirect redirect;
  call();
  return redirect.text();
}

}  // namespace goniocal::io
