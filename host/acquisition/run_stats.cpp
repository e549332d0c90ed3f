// run_stats.json: see run_stats.h.
#include "acquisition/run_stats.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/provenance.h"

namespace goniocal::acquisition {

using nlohmann::json;

void append_session_stats(const std::filesystem::path& directory, const SessionStats& s) {
  const auto path = directory / "run_stats.json";
  json all = {{"sessions", json::array()}};
  if (std::ifstream in(path); in) {
    json before = json::parse(in, nullptr, false);
    if (before.is_object() && before.contains("sessions") && before["sessions"].is_array()) all = before;
  }
  const RunSummary& summary = s.summary;
  json session = {{"started_utc", s.started_utc},
                  {"ended_utc", io::utc_now_iso8601()},
                  {"ended", s.ended},
                  {"reason", s.reason},
                  {"resumed", s.resumed},
                  {"positions_planned", summary.positions_planned},
                  {"positions_kept", summary.positions_kept},
                  {"positions_measured", summary.positions_measured},
                  {"attempts_redone", summary.attempts_redone},
                  {"retries", summary.retries},
                  {"camera_reopens", summary.camera_reopens}};
  if (!summary.host_ms_per_position.empty()) {
    std::vector<double> ms = summary.host_ms_per_position;
    std::sort(ms.begin(), ms.end());
    auto rank = [&](double q) {  // nearest rank
      return ms[static_cast<size_t>(std::ceil(q * static_cast<double>(ms.size()))) - 1];
    };
    session["host_ms_per_position"] = {{"count", ms.size()}, {"median", rank(0.5)}, {"p99", rank(0.99)}, {"max", ms.back()}};
  }
  if (s.link) {
    const link::LinkHealth& h = *s.link;
    session["link"] = {{"frames_received", h.host.frames_received}, {"frames_sent", h.host.frames_sent},
                       {"crc_errors", h.host.crc_errors},           {"framing_errors", h.host.framing_errors},
                       {"retransmits", h.host.retransmits},         {"duplicates", h.host.duplicates},
                       {"out_of_order", h.host.out_of_order},       {"resets", h.host.resets},
                       {"sessions", h.sessions},                    {"reconnects", h.reconnects}};
  }
  if (s.camera) {
    const camera::StreamStats& c = *s.camera;
    session["camera"] = {{"frames", c.frames},           {"failed_frames", c.failed_frames},
                         {"timeouts", c.timeouts},       {"underruns", c.underruns},
                         {"missing_packets", c.missing_packets}, {"resent_packets", c.resent_packets},
                         {"lost_frame_ids", c.lost_frame_ids}};
  }
  all["sessions"].push_back(session);
  io::write_file_atomically(path, all.dump(2) + "\n");
}

}  // namespace goniocal::acquisition
