#include "io/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "io/verbosity.h"

namespace goniocal::io {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(text, sizeof text, "%lds", s);
  return text;
}

Progress::Progress(std::string label, size_t total, std::string unit, std::FILE* out)
    : label_(std::move(label)), total_(total), unit_(std::move(unit)), out_(out),
      terminal_(::isatty(::fileno(out)) == 1), start_(std::chrono::steady_clock::now()), last_line_(start_) {}

Progress::~Progress() { finish(); }

void Progress::restart(std::string label, size_t total, std::string unit) {
  finish();
  label_ = std::move(label);
  if (!unit.empty()) unit_ = std::move(unit);
  total_ = total;
  done_ = 0;
  done_before_ = 0;
  finished_ = false;
  last_decile_ = -1;
  start_ = last_line_ = std::chrono::steady_clock::now();
}

void Progress::resume_from(size_t done) {
  done_before_ = done_ = std::min(done, total_);
  start_ = std::chrono::steady_clock::now();
}

void Progress::update(size_t done) {
  done_ = std::min(done, total_);
  draw(done_, false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  draw(done_, true);
}

void Progress::draw(size_t done, bool final) {
  if (quiet()) return;  // -q: the result only
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  // Over this job's own items, once it ran long enough for a rate to mean something.
  const size_t own = done > done_before_ ? done - done_before_ : 0;
  const bool warm = now - start_ >= kProgressWarmUp && own > 0;
  const double rate = warm ? static_cast<double>(own) / elapsed : NAN;
  const double eta = warm ? static_cast<double>(total_ - done) / rate : NAN;
  char rate_text[32] = "-";
  if (warm) std::snprintf(rate_text, sizeof rate_text, "%.1f", rate);
  if (terminal_) {
    constexpr int width = 30;
    const int filled = static_cast<int>(fraction * width);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(out_, "\r%-8s [%s] %3.0f%% %zu/%zu %s  %s %s/s  ETA %s\033[K", label_.c_str(), bar.c_str(),
                 fraction * 100, done, total_, unit_.c_str(), rate_text, unit_.c_str(),
                 final ? "0s" : format_duration(eta).c_str());
    if (final) std::fputc('\n', out_);
    std::fflush(out_);
    return;
  }
  const int decile = static_cast<int>(fraction * 10);
  if (final || decile != last_decile_ || now - last_line_ > std::chrono::seconds(30)) {
    std::fprintf(out_, "%s: %zu/%zu %s (%.0f%%), %s %s/s, %s %s\n", label_.c_str(), done, total_, unit_.c_str(),
                 fraction * 100, rate_text, unit_.c_str(), final ? "took" : "ETA",
                 format_duration(final ? elapsed : eta).c_str());
    std::fflush(out_);
    last_decile_ = decile;
    last_line_ = now;
  }
}

}  // namespace goniocal::io
