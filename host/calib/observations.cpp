#include "calib/observations.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "io/error.h"

namespace goniocal::calib {
namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    std::string_view field = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    while (!field.empty() && (field.front() == ' ' || field.front() == '\t')) field.remove_prefix(1);
    while (!field.empty() && (field.back() == ' ' || field.back() == '\t')) field.remove_suffix(1);
    fields.push_back(field);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

[[noreturn]] void bad_row(const std::string& source, size_t line, const std::string& what) {
  throw Error(ErrorKind::bad_input, source + ":" + std::to_string(line) + ": " + what);
}

double parse_number(std::string_view field, const std::string& source, size_t line, const char* name) {
  double value = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (field.empty() || ec != std::errc() || end != field.data() + field.size()) {
    bad_row(source, line, std::string("field '") + name + "' is not a number: '" + std::string(field) + "'");
  }
  if (!std::isfinite(value)) bad_row(source, line, std::string("field '") + name + "' is not finite");
  return value;
}

}  // namespace

ObservationSet parse_observations_csv(std::string_view text, const std::string& source) {
  ObservationSet set;
  set.source = source;
  const char* kColumns[] = {"point", "psi_deg", "phi_deg", "u", "v", "mount"};
  constexpr int kRequired = 5, kColumnCount = 6;  // mount is optional
  int column_index[kColumnCount] = {-1, -1, -1, -1, -1, -1};
  size_t header_fields = 0;
  bool have_header = false;
  std::map<std::tuple<int, std::string, double, double>, size_t> seen;
  size_t line_number = 0;
  size_t pos = 0;
  // A spreadsheet's "CSV UTF-8" starts with a byte-order mark: it is no part of the header.
  if (text.substr(0, 3) == "\xEF\xBB\xBF") pos = 3;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split_fields(line);
    if (!have_header) {
      header_fields = fields.size();
      for (size_t f = 0; f < fields.size(); ++f)
        for (int c = 0; c < kColumnCount; ++c)
          if (fields[f] == kColumns[c]) {
            if (column_index[c] >= 0) bad_row(source, line_number, std::string("column '") + kColumns[c] + "' appears twice");
            column_index[c] = static_cast<int>(f);
          }
      for (int c = 0; c < kRequired; ++c)
        if (column_index[c] < 0)
          bad_row(source, line_number, std::string("header lacks column '") + kColumns[c] +
                                           "' (expected point,psi_deg,phi_deg,u,v)");
      have_header = true;
      continue;
    }
    if (fields.size() != header_fields) {
      bad_row(source, line_number, "has " + std::to_string(fields.size()) + " fields, the header has " +
                                       std::to_string(header_fields));
    }
    Observation o;
    o.line = line_number;
    o.point = std::string(fields[static_cast<size_t>(column_index[0])]);
    if (o.point.empty()) bad_row(source, line_number, "field 'point' is empty");
    // Written back first on its line, such an id would turn the row into a comment (and lose it).
    if (o.point.front() == '#') bad_row(source, line_number, "field 'point' starts with '#', which marks a comment");
    o.psi_deg = parse_number(fields[static_cast<size_t>(column_index[1])], source, line_number, "psi_deg");
    o.phi_deg = parse_number(fields[static_cast<size_t>(column_index[2])], source, line_number, "phi_deg");
    o.u = parse_number(fields[static_cast<size_t>(column_index[3])], source, line_number, "u");
    o.v = parse_number(fields[static_cast<size_t>(column_index[4])], source, line_number, "v");
    if (column_index[5] >= 0) {
      const std::string_view field = fields[static_cast<size_t>(column_index[5])];
      const auto [mount_end, ec] = std::from_chars(field.data(), field.data() + field.size(), o.mount);
      if (field.empty() || ec != std::errc() || mount_end != field.data() + field.size() || o.mount < 0 || o.mount > 9999)
        bad_row(source, line_number, "field 'mount' is not an integer in 0..9999: '" + std::string(field) + "'");
    }
    if (std::abs(o.psi_deg) > kMaxSaneAngleDeg) bad_row(source, line_number, "field 'psi_deg' is outside +-90 degrees");
    if (std::abs(o.phi_deg) > kMaxSaneAngleDeg) bad_row(source, line_number, "field 'phi_deg' is outside +-90 degrees");
    const auto key = std::make_tuple(o.mount, o.point, o.psi_deg, o.phi_deg);
    if (auto it = seen.find(key); it != seen.end()) {
      bad_row(source, line_number, "duplicates line " + std::to_string(it->second) + " (same mount, point, psi_deg and phi_deg)");
    }
    seen.emplace(key, line_number);
    set.observations.push_back(std::move(o));
  }
  if (!have_header) throw Error(ErrorKind::bad_input, source + ": empty file, no header point,psi_deg,phi_deg,u,v");
  if (set.observations.empty()) throw Error(ErrorKind::bad_input, source + ": no observations after the header");
  return set;
}

ObservationSet read_observations(const std::filesystem::path& path) {
  std::filesystem::path file = path;
  if (std::filesystem::is_directory(path)) {
    file = path / "observations.csv";
    if (!std::filesystem::exists(file))
      throw Error(ErrorKind::bad_input, path.string() + ": a run directory needs an observations.csv");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, file.string() + ": cannot open");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_observations_csv(buffer.str(), file.string());
}

std::vector<int> mounts_of(const std::vector<Observation>& observations) {
  std::vector<int> mounts;
  for (const auto& o : observations)
    if (std::find(mounts.begin(), mounts.end(), o.mount) == mounts.end()) mounts.push_back(o.mount);
  std::sort(mounts.begin(), mounts.end());
  return mounts;
}

std::string observations_to_csv(const std::vector<Observation>& observations) {
  const bool with_mount = mounts_of(observations) != std::vector<int>{0} && !observations.empty();
  std::string out = with_mount ? "mount,point,psi_deg,phi_deg,u,v\n" : "point,psi_deg,phi_deg,u,v\n";
  for (const auto& o : observations) {
    // Sized to fit: %.6f of a huge (finite, accepted) u has over 300 digits, and a fixed buffer
    // cut the row off, merging it with the next one (found by fuzz.observations_csv).
    auto print = [&o](char* buffer, size_t capacity) {
      return std::snprintf(buffer, capacity, ",%.9f,%.9f,%.6f,%.6f\n", o.psi_deg, o.phi_deg, o.u, o.v);
    };
    std::string line(static_cast<size_t>(print(nullptr, 0)), '\0');
    print(line.data(), line.size() + 1);
    if (with_mount) out += std::to_string(o.mount) + ",";
    out += o.point;
    out += line;
  }
  return out;
}

void check_observations_fit_camera(const ObservationSet& set, const CameraSpec& camera) {
  if (camera.width <= 0 || camera.height <= 0) throw Error(ErrorKind::usage, "image size must be positive");
  for (const auto& o : set.observations) {
    // Pixel centres are integers, so the image spans [-0.5, W - 0.5).
    if (o.u < -0.5 || o.u >= camera.width - 0.5 || o.v < -0.5 || o.v >= camera.height - 0.5) {
      bad_row(set.source, o.line, "spot (" + std::to_string(o.u) + ", " + std::to_string(o.v) + ") lies outside the " +
                                      std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                      " image: wrong --image-size?");
    }
  }
}

void check_observations_determine_model(const ObservationSet& set, size_t n_parameters) {
  const size_t m = 2 * set.observations.size();
  if (m <= n_parameters) {
    throw Error(ErrorKind::solve_failed, set.source + ": " + std::to_string(set.observations.size()) +
                                             " observations give " + std::to_string(m) + " equations for " +
                                             std::to_string(n_parameters) + " parameters");
  }
  // Spots on one line (one table axis never moved) leave the distortion and one focal length free.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& o : set.observations) mean += Eigen::Vector2d(o.u, o.v);
  mean /= static_cast<double>(set.observations.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& o : set.observations) {
    const Eigen::Vector2d d = Eigen::Vector2d(o.u, o.v) - mean;
    scatter += d * d.transpose();
  }
  scatter /= static_cast<double>(set.observations.size());
  const Eigen::Vector2d spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues();
  if (spread(0) < 1.0 || spread(0) < 1e-6 * spread(1)) {
    throw Error(ErrorKind::solve_failed, set.source + ": all spots lie on a line (spread across it " +
                                             std::to_string(std::sqrt(std::max(spread(0), 0.0))) +
                                             " px): both table axes must move");
  }
}

}  // namespace goniocal::calib
