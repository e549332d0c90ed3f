// StopRequest: see stop_request.h.
#include "acquisition/stop_request.h"

#include <unistd.h>

#include <atomic>

namespace goniocal::acquisition {
namespace {

std::atomic<int> g_signal{0};  // the first stop signal, 0 while none came
static_assert(std::atomic<int>::is_always_lock_free, "the handler needs a lock-free flag");

void on_stop_signal(int sig) {
  int none = 0;
  if (g_signal.compare_exchange_strong(none, sig)) {
    constexpr char text[] = "\ngoniocal: stopping once the position in hand is journaled (again to stop at once)\n";
    (void)!::write(STDERR_FILENO, text, sizeof text - 1);
    return;
  }
  constexpr char text[] = "\ngoniocal: stopped at once; the journal is consistent: resume the run with --resume\n";
  (void)!::write(STDERR_FILENO, text, sizeof text - 1);
  ::_exit(130);
}

}  // namespace

StopRequest::StopRequest() {
  g_signal = 0;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // interrupted reads and writes carry on
  sigaction(SIGINT, &action, &previous_int_);
  sigaction(SIGTERM, &action, &previous_term_);
}

StopRequest::~StopRequest() {
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
}

bool StopRequest::requested() const { return g_signal.load() != 0; }

const char* StopRequest::signal_name() const {
  switch (g_signal.load()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "";
  }
}

}  // namespace goniocal::acquisition
