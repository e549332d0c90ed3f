// SIGINT (Ctrl-C) and SIGTERM while a run goes on: the first asks the run to stop once the
// position in hand is journaled; a second one ends the process at once (exit 130). The journal
// is append-only and fsync'd, so even that loses nothing a kill -9 would not.
#pragma once

#include <csignal>

namespace goniocal::acquisition {

class StopRequest {
 public:
  StopRequest();   // installs the handlers (one StopRequest at a time per process)
  ~StopRequest();  // restores the previous ones
  StopRequest(const StopRequest&) = delete;
  StopRequest& operator=(const StopRequest&) = delete;

  bool requested() const;
  const char* signal_name() const;  // "SIGINT" or "SIGTERM"; "" when none came

 private:
  struct sigaction previous_int_{}, previous_term_{};
};

}  // namespace goniocal::acquisition
