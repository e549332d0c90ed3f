#include "acquisition/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/json_integer.h"

extern "C" {
#include "goniocal/protocol/wire.h"
}

namespace goniocal::acquisition {
namespace {

using nlohmann::json;

std::string crc_of(const std::string& text) {
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", gp_crc32(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
  return hex;
}

const char* kind_name(PositionKind k) { return k == PositionKind::zero_revisit ? "zero" : "grid"; }

json to_json(const Observation& o) {
  json j = {{"type", "position"},
          {"index", o.index},
          {"pass", o.pass},
          {"point", o.point},
          {"kind", kind_name(o.kind)},
          {"commanded_psi_deg", o.commanded_psi_deg},
          {"commanded_phi_deg", o.commanded_phi_deg},
          {"latched_psi_counts", o.latched_psi_counts},
          {"latched_phi_counts", o.latched_phi_counts},
          {"psi_deg", o.psi_deg},
          {"phi_deg", o.phi_deg},
          {"trigger_count", o.trigger_count},
          {"mcu_ticks", o.mcu_ticks},
          {"frame_id", o.frame_id},
          {"camera_timestamp_ns", o.camera_timestamp_ns},
          {"host_timestamp_ns", o.host_timestamp_ns},
          {"settle_ms", o.settle_ms},
          {"exposure_us", o.exposure_us},
          {"exposures", o.exposures},
          {"u", o.u},
          {"v", o.v},
          {"sigma_u", o.sigma_u},
          {"sigma_v", o.sigma_v},
          {"peak", o.peak},
          {"snr", o.snr},
          {"size", o.size},
          {"spot_flags", o.spot_flags}};
  if (!o.board_status.empty()) {
    json corners = json::array();
    for (const BoardCorner& c : o.corners) corners.push_back({c.id, c.u, c.v, c.sigma});
    j["board_status"] = o.board_status;
    j["corners"] = corners;
  }
  return j;
}

// A field that is JSON but not a value of its type (e.g. "index": 1e99): corruption, like a
// malformed record. (get<int> of such a number would be undefined behaviour.)
struct BadField : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <typename T>
T whole(const json& j, const char* key) {
  const json& v = j.at(key);
  if (const auto x = io::json_integer<T>(v)) return *x;
  throw BadField(std::string("field '") + key + "' is not an integer in range: " + v.dump());
}

Observation observation_from(const json& j) {
  Observation o;
  o.index = whole<int>(j, "index");
  o.pass = whole<int>(j, "pass");
  o.point = j.at("point").get<std::string>();
  o.kind = j.at("kind").get<std::string>() == "zero" ? PositionKind::zero_revisit : PositionKind::grid;
  o.commanded_psi_deg = j.at("commanded_psi_deg").get<double>();
  o.commanded_phi_deg = j.at("commanded_phi_deg").get<double>();
  o.latched_psi_counts = whole<int32_t>(j, "latched_psi_counts");
  o.latched_phi_counts = whole<int32_t>(j, "latched_phi_counts");
  o.psi_deg = j.at("psi_deg").get<double>();
  o.phi_deg = j.at("phi_deg").get<double>();
  o.trigger_count = whole<uint32_t>(j, "trigger_count");
  o.mcu_ticks = whole<uint64_t>(j, "mcu_ticks");
  o.frame_id = whole<uint64_t>(j, "frame_id");
  o.camera_timestamp_ns = whole<uint64_t>(j, "camera_timestamp_ns");
  o.host_timestamp_ns = whole<uint64_t>(j, "host_timestamp_ns");
  o.settle_ms = j.at("settle_ms").get<double>();
  o.exposure_us = j.at("exposure_us").get<double>();
  o.exposures = whole<int>(j, "exposures");
  o.u = j.at("u").get<double>();
  o.v = j.at("v").get<double>();
  o.sigma_u = j.at("sigma_u").get<double>();
  o.sigma_v = j.at("sigma_v").get<double>();
  o.peak = j.at("peak").get<double>();
  o.snr = j.at("snr").get<double>();
  o.size = j.at("size").get<double>();
  o.spot_flags = whole<uint32_t>(j, "spot_flags");
  if (j.contains("board_status")) {
    o.board_status = j.at("board_status").get<std::string>();
    for (const json& c : j.at("corners")) {
      if (!c.is_array() || c.size() != 4) throw BadField("a corner is not [id, u, v, sigma]: " + c.dump());
      const auto id = io::json_integer<int>(c.at(0));
      if (!id) throw BadField("a corner's id is not an integer in range: " + c.at(0).dump());
      BoardCorner corner{*id, c.at(1).get<double>(), c.at(2).get<double>(), c.at(3).get<double>()};
      if (!std::isfinite(corner.u) || !std::isfinite(corner.v) || !std::isfinite(corner.sigma)) {
        throw BadField("corner " + std::to_string(corner.id) + " is not finite");
      }
      o.corners.push_back(corner);
    }
  }
  return o;
}

}  // namespace

JournalContents read_journal(const std::filesystem::path& path) {
  JournalContents contents;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) return contents;  // a run that has not measured yet
    throw Error(ErrorKind::bad_input, "journal '" + path.string() + "' cannot be read");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::set<int> seen;
  size_t start = 0;
  for (int number = 1; start < text.size(); ++number) {
    const size_t newline = text.find('\n', start);
    const bool complete = newline != std::string::npos;
    const std::string line = text.substr(start, complete ? newline - start : std::string::npos);
    const size_t next = complete ? newline + 1 : text.size();
    const bool last = next >= text.size();
    auto fail = [&](const std::string& why) {
      if (last) {  // a write cut short by a crash: the position is simply measured again
        contents.torn_bytes = text.size() - start;
        return false;
      }
      throw Error(ErrorKind::bad_input, "journal '" + path.string() + "' line " + std::to_string(number) + ": " + why +
                                            " (the journal is corrupted; it is never rewritten, so this is a "
                                            "storage fault or an edit by hand)");
    };
    const size_t star = line.rfind(" *");
    if (!complete) {
      fail("incomplete line");
      break;
    }
    if (star == std::string::npos || line.size() - star != 10) {
      if (!fail("no checksum")) break;
    }
    const std::string body = line.substr(0, star);
    if (crc_of(body) != line.substr(star + 2)) {
      if (!fail("checksum mismatch")) break;
    }
    json j;
    try {
      j = json::parse(body);
      const std::string type = j.at("type").get<std::string>();
      if (type == "position") {
        Observation o = observation_from(j);
        if (!seen.insert(o.index).second) {
          throw Error(ErrorKind::bad_input, "journal '" + path.string() + "' line " + std::to_string(number) +
                                                ": position " + std::to_string(o.index) + " recorded twice");
        }
        contents.observations.push_back(std::move(o));
      } else if (type == "note") {
        contents.notes.push_back({j.at("kind").get<std::string>(), j.at("message").get<std::string>(),
                                  j.contains("host_timestamp_ns") ? whole<uint64_t>(j, "host_timestamp_ns") : 0});
      } else {
        if (!fail("unknown record type '" + type + "'")) break;
      }
    } catch (const json::exception& e) {
      if (!fail(std::string("malformed record: ") + e.what())) break;
    } catch (const BadField& e) {
      if (!fail(std::string("malformed record: ") + e.what())) break;
    }
    contents.valid_bytes = next;
    start = next;
  }
  return contents;
}

JournalWriter::JournalWriter(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(ErrorKind::io, "cannot open journal '" + path.string() + "': " + std::strerror(errno));
  // One writer at a time (a run and a resume of the same directory, or a service restarted
  // beside a resume typed by hand, would interleave their lines): locked before it is read, so
  // what is read is what this writer continues. The lock goes with the descriptor.
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw Error(ErrorKind::usage, "journal '" + path.string() +
                                        "' is being written by another goniocal run (it holds the journal's lock): "
                                        "wait for that run to end or stop it, then resume");
    }
    throw Error(ErrorKind::io, "cannot lock journal '" + path.string() + "': " + std::strerror(err));
  }
  try {
    existing_ = read_journal(path);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  if (existing_.torn_bytes > 0) {
    if (::ftruncate(fd_, static_cast<off_t>(existing_.valid_bytes)) != 0 || ::fdatasync(fd_) != 0) {
      int err = errno;
      ::close(fd_);
      throw Error(ErrorKind::io, "cannot cut the torn last line off journal '" + path.string() + "': " +
                                     std::strerror(err));
    }
  }
  if (::lseek(fd_, 0, SEEK_END) < 0) {
    ::close(fd_);
    throw Error(ErrorKind::io, "cannot seek journal '" + path.string() + "'");
  }
  io::sync_parent_directory(path);
}

JournalWriter::~JournalWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void JournalWriter::append_line(const std::string& json_text) {
  const std::string line = json_text + " *" + crc_of(json_text) + "\n";
  size_t written = 0;
  while (written < line.size()) {
    ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(ErrorKind::io, "cannot append to journal '" + path_.string() + "': " + std::strerror(errno));
    }
    written += static_cast<size_t>(n);
  }
  if (::fdatasync(fd_) != 0) {
    throw Error(ErrorKind::io, "cannot sync journal '" + path_.string() + "': " + std::strerror(errno));
  }
}

void JournalWriter::append(const Observation& observation) {
  const json record = to_json(observation);
  for (const BoardCorner& c : observation.corners) {
    if (!std::isfinite(c.u) || !std::isfinite(c.v) || !std::isfinite(c.sigma)) {
      throw Error(ErrorKind::internal, "refusing to journal position " + std::to_string(observation.index) +
                                           ": corner " + std::to_string(c.id) + " is not finite");
    }
  }
  for (const auto& [key, value] : record.items()) {
    // JSON has no NaN: it would be written as null and read back as corruption.
    if (value.is_number_float() && !std::isfinite(value.get<double>())) {
      throw Error(ErrorKind::internal, "refusing to journal position " + std::to_string(observation.index) +
                                           ": field '" + key + "' is not finite");
    }
  }
  append_line(record.dump());
}

void JournalWriter::append(const JournalNote& note) {
  append_line(json{{"type", "note"}, {"kind", note.kind}, {"message", note.message},
                   {"host_timestamp_ns", note.host_timestamp_ns}}
                  .dump());
}

}  // namespace goniocal::acquisition
