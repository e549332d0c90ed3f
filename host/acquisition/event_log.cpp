// The run's JSON Lines event log: see event_log.h.
#include "acquisition/event_log.h"

#include <cerrno>
#include <cmath>
#include <cstring>

#include "io/error.h"
#include "io/provenance.h"

namespace goniocal::acquisition {

EventLog::EventLog(const std::string& target) : target_(target) {
  if (target == "-") {
    file_ = stdout;
    return;
  }
  file_ = std::fopen(target.c_str(), "a");
  if (file_ == nullptr) {
    throw Error(ErrorKind::io, "--log-json: cannot open '" + target + "' for appending: " + std::strerror(errno));
  }
  owned_ = true;
}

EventLog::~EventLog() {
  if (owned_) std::fclose(file_);
}

std::string EventLog::emit(const std::string& name, const nlohmann::json& fields) {
  if (file_ == nullptr || failed_) return "";
  const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  // "event" first, for a person reading the log too.
  nlohmann::ordered_json event = {{"event", name}, {"utc", io::utc_now_iso8601()}, {"t_s", std::round(t_s * 1000) / 1000}};
  for (const auto& [key, value] : fields.items()) event[key] = value;
  // Replace, not throw, on invalid UTF-8 in a message (a device's name): the line stays JSON.
  const std::string line = event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0) {
    failed_ = true;
    return "--log-json: writing '" + target_ + "' failed (" + std::strerror(errno) + "); no more events are logged";
  }
  return "";
}

nlohmann::json position_event(const Observation& o, size_t done, size_t planned) {
  nlohmann::json event = {{"index", o.index},
                          {"pass", o.pass},
                          {"point", o.point},
                          {"kind", o.kind == PositionKind::zero_revisit ? "zero" : "grid"},
                          {"psi_deg", o.psi_deg},
                          {"phi_deg", o.phi_deg},
                          {"done", done},
                          {"planned", planned}};
  if (o.board_status.empty()) {
    event.update({{"u", o.u}, {"v", o.v}, {"peak", o.peak}, {"snr", o.snr}});
  } else {
    event.update({{"board_status", o.board_status}, {"corners", o.corners.size()}});
  }
  return event;
}

nlohmann::json end_event(const RunSummary& summary, const std::string& ended, int exit_code, const std::string& reason) {
  nlohmann::json event = {{"ended", ended},
                          {"exit_code", exit_code},
                          {"positions_planned", summary.positions_planned},
                          {"positions_measured", summary.positions_measured},
                          {"positions_kept", summary.positions_kept},
                          {"retries", summary.retries}};
  if (!reason.empty()) event["reason"] = reason;
  if (!summary.result.empty()) event["result"] = summary.result.string();
  return event;
}

}  // namespace goniocal::acquisition
