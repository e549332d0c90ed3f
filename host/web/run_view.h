// A run directory as a page (issue 18): `goniocal serve RUN_DIR` for a finished or interrupted
// run, and `goniocal run --serve` for the one in progress. The view only reads the directory
// (the journal, plan.json, run_stats.json, RESULT.json, report/), on the server's threads, at
// each request: the run never waits on a page, and a page shows what is durably recorded.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "web/server.h"

namespace goniocal::web {

class RunView {
 public:
  explicit RunView(std::filesystem::path directory);
  ~RunView();
  RunView(const RunView&) = delete;
  RunView& operator=(const RunView&) = delete;

  // Adds /, the page's files, /js/chart.js, GET /api/run, /api/observations, /api/journal and
  // /files/PATH (a file of the run directory; see docs/web.md) to `server`.
  void serve(Server& server);

  // /api/run's answer: the run's state, progress, rate and ETA, the last position, the notes.
  nlohmann::json run_json() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace goniocal::web
