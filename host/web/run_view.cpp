#include "web/run_view.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "io/error.h"
#include "web/page_response.h"

namespace goniocal::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::optional<std::string> read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Whether a goniocal run holds the journal's lock (JournalWriter keeps an exclusive flock while
// it writes): a shared lock that cannot be had means a run is writing this directory now.
bool journal_being_written(const fs::path& journal) {
  const int fd = ::open(journal.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return locked;
}

json observation_json(const acquisition::Observation& o) {
  return {{"index", o.index},
          {"pass", o.pass},
          {"point", o.point},
          {"kind", o.kind == acquisition::PositionKind::grid ? "grid" : "zero_revisit"},
          {"psi_deg", o.psi_deg},
          {"phi_deg", o.phi_deg},
          {"u", o.u},
          {"v", o.v},
          {"peak", o.peak},
          {"snr", o.snr},
          {"size", o.size},
          {"spot_flags", o.spot_flags},
          {"host_timestamp_ns", o.host_timestamp_ns}};
}

// A file of the run directory a page may fetch: each component a plain name (letters, digits,
// '.', '_', '-', not starting with '.': no "..", no hidden temporaries), at most two deep, no
// symbolic link anywhere on the way, a regular file. nullopt with the refusal otherwise.
std::optional<fs::path> servable(const fs::path& root, const std::string& relative, Response& refusal) {
  static const std::regex component("[A-Za-z0-9_][A-Za-z0-9._-]*");
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(relative);
  while (std::getline(in, part, '/')) parts.push_back(part);
  if (parts.empty() || parts.size() > 2) {
    refusal = json_error(404, "not a file of the run directory: '" + relative + "'");
    return std::nullopt;
  }
  fs::path path = root;
  for (const std::string& p : parts) {
    if (!std::regex_match(p, component)) {
      refusal = json_error(403, "refused: '" + relative + "' is not a plain path inside the run directory");
      return std::nullopt;
    }
    path /= p;
    struct stat st;
    if (::lstat(path.c_str(), &st) != 0) {
      refusal = json_error(404, "no '" + relative + "' in the run directory");
      return std::nullopt;
    }
    if (S_ISLNK(st.st_mode)) {
      refusal = json_error(403, "refused: '" + relative + "' is a symbolic link");
      return std::nullopt;
    }
    if (&p != &parts.back() && !S_ISDIR(st.st_mode)) {
      refusal = json_error(404, "no '" + relative + "' in the run directory");
      return std::nullopt;
    }
    if (&p == &parts.back() && !S_ISREG(st.st_mode)) {
      refusal = json_error(404, "'" + relative + "' is not a file");
      return std::nullopt;
    }
  }
  return path;
}

std::string content_type_of(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".png") return "image/png";
  if (ext == ".json") return "application/json";
  if (ext == ".csv") return "text/csv; charset=utf-8";
  return "text/plain; charset=utf-8";  // .md, .yaml, .cameramodel, the journal
}

}  // namespace

struct RunView::State {
  fs::path directory;
  mutable std::mutex mutex;
  // The journal as last read, and the length it had: read again only when it grew or shrank.
  mutable std::uintmax_t journal_size = static_cast<std::uintmax_t>(-1);
  mutable acquisition::JournalContents journal;
  mutable std::string journal_error;

  void refresh() const {
    const fs::path path = directory / "journal";
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) {
      journal = {};
      journal_size = static_cast<std::uintmax_t>(-1);
      journal_error = fs::exists(directory / "plan.json") ? "" : "no journal and no plan.json: not a run directory";
      return;
    }
    if (size == journal_size) return;
    try {
      journal = acquisition::read_journal(path);
      journal_error.clear();
    } catch (const std::exception& e) {
      journal_error = e.what();
    }
    journal_size = size;
  }
};

RunView::RunView(fs::path directory) : state_(std::make_unique<State>()) { state_->directory = std::move(directory); }
RunView::~RunView() = default;

json RunView::run_json() const {
  const State& s = *state_;
  std::lock_guard lock(s.mutex);
  s.refresh();
  const auto& observations = s.journal.observations;
  json j = {{"directory", s.directory.string()}};
  if (!s.journal_error.empty()) j["journal_error"] = s.journal_error;

  std::optional<int> total;
  if (const auto plan_text = read_text(s.directory / "plan.json")) {
    try {
      const acquisition::Plan plan = acquisition::parse_plan(*plan_text, (s.directory / "plan.json").string());
      total = static_cast<int>(acquisition::positions(plan).size());
      j["plan"] = {{"positions", *total},
                   {"passes", plan.passes.size()},
                   {"board", plan.board},
                   {"image_width", plan.image_width},
                   {"image_height", plan.image_height}};
    } catch (const std::exception& e) {
      j["plan_error"] = e.what();
    }
  }
  const bool running = journal_being_written(s.directory / "journal");
  const bool solved = fs::exists(s.directory / "RESULT.json");
  const int done = static_cast<int>(observations.size());
  j["done"] = done;
  j["total"] = total ? json(*total) : json(nullptr);
  j["fraction"] = total && *total > 0 ? json(double(done) / *total) : json(nullptr);
  j["state"] = running ? "running" : solved ? "finished" : done == 0 ? "not started" : "interrupted";

  // The rate over this session's positions (since the last resume note), from the host's
  // timestamps, the first few left out as warm-up; the ETA from it while the run is going.
  uint64_t session_start_ns = 0;
  for (const auto& n : s.journal.notes)
    if (n.kind == "resume") session_start_ns = std::max(session_start_ns, n.host_timestamp_ns);
  std::vector<uint64_t> times;
  for (const auto& o : observations)
    if (o.host_timestamp_ns > session_start_ns) times.push_back(o.host_timestamp_ns);
  std::sort(times.begin(), times.end());
  const size_t warm_up = std::min<size_t>(2, times.size() / 4);
  json rate = nullptr, eta = nullptr;
  if (times.size() >= warm_up + 2) {
    const double seconds = double(times.back() - times[warm_up]) * 1e-9;
    if (seconds > 0) {
      const double per_s = double(times.size() - 1 - warm_up) / seconds;
      rate = per_s;
      if (running && total) eta = std::max(0, *total - done) / per_s;
    }
  }
  j["rate_positions_per_s"] = rate;
  j["eta_s"] = eta;
  j["last"] = observations.empty() ? json(nullptr) : observation_json(observations.back());
  j["pass"] = observations.empty() ? json(nullptr) : json(observations.back().pass);

  // The zero revisits: how far the spot at the zero position moved from its first sighting.
  json drift = json::array();
  const acquisition::Observation* first_zero = nullptr;
  for (const auto& o : observations) {
    if (o.kind != acquisition::PositionKind::zero_revisit) continue;
    if (!first_zero) first_zero = &o;
    drift.push_back({{"index", o.index}, {"pass", o.pass}, {"du", o.u - first_zero->u}, {"dv", o.v - first_zero->v}});
  }
  j["drift"] = drift;

  json notes = json::array();
  int faults = 0;
  for (const auto& n : s.journal.notes) {
    if (n.kind == "fault") ++faults;
    notes.push_back({{"kind", n.kind}, {"message", n.message}, {"host_timestamp_ns", n.host_timestamp_ns}});
  }
  if (notes.size() > 50) notes.erase(notes.begin(), notes.end() - 50);
  j["notes"] = notes;
  j["faults"] = faults;

  if (const auto stats = read_text(s.directory / "run_stats.json")) {
    try {
      j["run_stats"] = json::parse(*stats);
    } catch (const std::exception&) {
      j["run_stats"] = nullptr;  // being replaced, or not goniocal's: the page shows none
    }
  }
  if (solved) {
    try {
      const json result = json::parse(*read_text(s.directory / "RESULT.json"));
      json summary = json::object();
      for (const char* key : {"status", "rms_px", "n_observations", "model", "camera"})
        if (result.contains(key)) summary[key] = result[key];
      j["result"] = summary;
    } catch (const std::exception& e) {
      j["result_error"] = std::string("RESULT.json: ") + e.what();
    }
  }
  json figures = json::array();
  std::error_code ec;
  if (fs::is_directory(s.directory / "report", ec)) {
    for (const auto& e : fs::directory_iterator(s.directory / "report", ec)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && !e.is_symlink() && e.path().extension() == ".png" && name[0] != '.') figures.push_back("report/" + name);
    }
  }
  std::sort(figures.begin(), figures.end());
  j["figures"] = figures;
  return j;
}

void RunView::serve(Server& server) {
  State* s = state_.get();
  const std::string token = server.options().token;
  server.get("/", [token](const Request&) { return page_file("run.html", token); });
  for (const std::string name : {"run.js", "run.css"}) server.get("/" + name, [name](const Request&) { return page_file(name); });
  serve_chart_js(server);
  server.get("/api/run", [this](const Request&) { return Response{200, "application/json", run_json().dump()}; });
  server.get("/api/observations", [s](const Request&) {
    std::lock_guard lock(s->mutex);
    s->refresh();
    json points = json::array();
    for (const auto& o : s->journal.observations)
      points.push_back({o.index, o.pass, o.kind == acquisition::PositionKind::grid ? "grid" : "zero_revisit", o.u, o.v});
    return Response{200, "application/json", json{{"columns", {"index", "pass", "kind", "u", "v"}}, {"points", points}}.dump()};
  });
  server.get("/api/journal", [s](const Request& r) {
    long from = 0, limit = 100;
    try {
      if (r.query.count("from")) from = std::stol(r.query.at("from"));
      if (r.query.count("limit")) limit = std::stol(r.query.at("limit"));
    } catch (const std::exception&) {
      return json_error(400, "from and limit must be integers");
    }
    if (from < 0 || limit < 1 || limit > 1000) return json_error(400, "from must be >= 0 and limit 1..1000");
    std::lock_guard lock(s->mutex);
    s->refresh();
    // The records as written, without their checksums, up to the last good line.
    const auto text = read_text(s->directory / "journal");
    json records = json::array();
    long n = 0;
    if (text) {
      std::istringstream in(text->substr(0, std::min<size_t>(text->size(), s->journal.valid_bytes)));
      for (std::string line; std::getline(in, line); ++n) {
        if (n < from || n >= from + limit) continue;
        const auto star = line.rfind(" *");
        try {
          records.push_back(json::parse(line.substr(0, star)));
        } catch (const std::exception&) {
          records.push_back(nullptr);
        }
      }
    }
    return Response{200, "application/json", json{{"from", from}, {"total", n}, {"records", records}}.dump()};
  });
  server.get_prefix("/files/", [s](const Request& r) {
    Response refusal;
    const auto path = servable(s->directory, r.path.substr(std::string("/files/").size()), refusal);
    if (!path) return refusal;
    const auto body = read_text(*path);
    if (!body) return json_error(404, "cannot read '" + r.path + "'");
    return Response{200, content_type_of(*path), *body};
  });
}

}  // namespace goniocal::web
