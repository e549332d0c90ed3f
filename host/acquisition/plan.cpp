#include "acquisition/plan.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "io/error.h"

namespace goniocal::acquisition {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& source, const std::string& what) {
  throw Error(ErrorKind::bad_input, "plan '" + source + "': " + what);
}

void refuse_unknown_keys(const json& j, const std::set<std::string>& known, const std::string& where,
                         const std::string& source) {
  for (const auto& [key, value] : j.items()) {
    if (!known.count(key)) bad(source, "unknown key '" + where + key + "'");
  }
}

double number(const json& j, const std::string& key, double fallback, double lo, double hi, const std::string& where,
              const std::string& source) {
  if (!j.contains(key)) return fallback;
  const json& v = j.at(key);
  if (!v.is_number()) bad(source, "'" + where + key + "' must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) {
    std::ostringstream s;
    s << "'" << where << key << "' = " << x << " is outside [" << lo << ", " << hi << "]";
    bad(source, s.str());
  }
  return x;
}

int integer(const json& j, const std::string& key, int fallback, int lo, int hi, const std::string& where,
            const std::string& source) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_number_integer()) bad(source, "'" + where + key + "' must be an integer");
  const double x = number(j, key, fallback, lo, hi, where, source);
  return static_cast<int>(x);
}

bool boolean(const json& j, const std::string& key, bool fallback, const std::string& source) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_boolean()) bad(source, "'" + key + "' must be true or false");
  return j.at(key).get<bool>();
}

AxisRange axis(const json& j, const std::string& name, const AxisRange& fallback, const std::string& source) {
  if (!j.contains(name)) return fallback;
  const json& a = j.at(name);
  if (!a.is_object()) bad(source, "'" + name + "' must be an object {from_deg, to_deg, step_deg}");
  const std::string where = name + ".";
  refuse_unknown_keys(a, {"from_deg", "to_deg", "step_deg"}, where, source);
  AxisRange r;
  r.from_deg = number(a, "from_deg", fallback.from_deg, -170, 170, where, source);
  r.to_deg = number(a, "to_deg", fallback.to_deg, -170, 170, where, source);
  r.step_deg = number(a, "step_deg", fallback.step_deg, 1e-4, 340, where, source);
  if (r.to_deg < r.from_deg) bad(source, "'" + where + "to_deg' is below '" + where + "from_deg'");
  if (r.values().size() > 10000) bad(source, "'" + name + "' has more than 10000 steps");
  return r;
}

}  // namespace

std::vector<double> AxisRange::values() const {
  std::vector<double> v;
  const double n = std::floor((to_deg - from_deg) / step_deg + 1e-9);
  for (int i = 0; i <= static_cast<int>(n); ++i) v.push_back(from_deg + i * step_deg);
  return v;
}

std::vector<PlannedPosition> positions(const Plan& plan) {
  std::vector<PlannedPosition> out;
  const std::vector<double> psi = plan.psi.values(), phi = plan.phi.values();
  int since_zero = 0;
  auto add = [&](int pass, PositionKind kind, double p, double f) {
    out.push_back({static_cast<int>(out.size()), pass, kind, p, f});
  };
  for (int pass = 0; pass < static_cast<int>(plan.passes.size()); ++pass) {
    if (plan.revisit_zero_every > 0) add(pass, PositionKind::zero_revisit, 0, 0);  // the drift reference
    since_zero = 0;
    for (size_t row = 0; row < psi.size(); ++row) {
      const bool reversed = plan.serpentine && row % 2 == 1;
      for (size_t k = 0; k < phi.size(); ++k) {
        add(pass, PositionKind::grid, psi[row], phi[reversed ? phi.size() - 1 - k : k]);
        if (plan.revisit_zero_every > 0 && ++since_zero == plan.revisit_zero_every) {
          add(pass, PositionKind::zero_revisit, 0, 0);
          since_zero = 0;
        }
      }
    }
    if (plan.revisit_zero_every > 0 && since_zero > 0) add(pass, PositionKind::zero_revisit, 0, 0);
  }
  return out;
}

Plan parse_plan(const std::string& json_text, const std::string& source) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {
    bad(source, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) bad(source, "must be a JSON object");
  refuse_unknown_keys(j,
                      {"psi", "phi", "serpentine", "passes", "exposures_per_position", "revisit_zero_every",
                       "correct_drift", "keep_frames", "exposure_us", "peak_target", "image_width", "image_height",
                       "pixel_pitch_um", "focal_mm", "board"},
                      "", source);
  Plan p;
  p.psi = axis(j, "psi", p.psi, source);
  p.phi = axis(j, "phi", p.phi, source);
  p.serpentine = boolean(j, "serpentine", p.serpentine, source);
  if (j.contains("passes")) {
    const json& passes = j.at("passes");
    if (!passes.is_array() || passes.empty()) bad(source, "'passes' must be a non-empty array");
    p.passes.clear();
    std::set<std::string> ids;
    for (size_t i = 0; i < passes.size(); ++i) {
      const json& q = passes[i];
      const std::string where = "passes[" + std::to_string(i) + "].";
      if (!q.is_object()) bad(source, "'" + where.substr(0, where.size() - 1) + "' must be an object");
      refuse_unknown_keys(q, {"point", "distance_m", "distance_sigma_m", "prompt"}, where, source);
      Pass pass;
      if (q.contains("point")) {
        if (!q.at("point").is_string() || q.at("point").get<std::string>().empty()) {
          bad(source, "'" + where + "point' must be a non-empty string");
        }
        pass.point_id = q.at("point").get<std::string>();
      } else {
        pass.point_id = std::to_string(i);
      }
      if (!ids.insert(pass.point_id).second) bad(source, "'" + where + "point' repeats id '" + pass.point_id + "'");
      pass.distance_m = number(q, "distance_m", pass.distance_m, 0.05, 1000, where, source);
      pass.distance_sigma_m = number(q, "distance_sigma_m", pass.distance_sigma_m, 0, 10, where, source);
      if (q.contains("prompt")) {
        if (!q.at("prompt").is_string()) bad(source, "'" + where + "prompt' must be a string");
        pass.prompt = q.at("prompt").get<std::string>();
      }
      p.passes.push_back(pass);
    }
  }
  p.exposures_per_position = integer(j, "exposures_per_position", p.exposures_per_position, 1, 100, "", source);
  if (j.contains("board")) {
    if (!j.at("board").is_string()) bad(source, "'board' must be a board spec such as \"improved\" or \"plain:9x6:25\"");
    p.board = j.at("board").get<std::string>();  // its spec is checked by the run, before anything moves
    if (p.board.empty()) bad(source, "'board' is empty");
    p.revisit_zero_every = 0;
    if (j.contains("revisit_zero_every") && j.at("revisit_zero_every") != 0) {
      bad(source, "'revisit_zero_every' measures an LED spot's drift; a board plan has no spot (leave it out)");
    }
    if (j.contains("passes") || j.contains("correct_drift")) {
      bad(source, "'passes' and 'correct_drift' belong to LED plans, not to a board plan");
    }
    if (p.exposures_per_position != 1) bad(source, "a board plan takes one exposure per view");
  }
  p.revisit_zero_every = integer(j, "revisit_zero_every", p.revisit_zero_every, 0, 100000, "", source);
  p.correct_drift = boolean(j, "correct_drift", p.correct_drift, source);
  p.keep_frames = boolean(j, "keep_frames", p.keep_frames, source);
  p.exposure_us = number(j, "exposure_us", p.exposure_us, 1, 10e6, "", source);
  p.peak_target = number(j, "peak_target", p.peak_target, 0.05, 0.95, "", source);
  p.image_width = integer(j, "image_width", p.image_width, 16, 65535, "", source);
  p.image_height = integer(j, "image_height", p.image_height, 16, 65535, "", source);
  p.pixel_pitch_um = number(j, "pixel_pitch_um", p.pixel_pitch_um, 0.1, 100, "", source);
  p.focal_mm = number(j, "focal_mm", p.focal_mm, 0.5, 5000, "", source);
  return p;
}

Plan load_plan(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::bad_input, "plan '" + path + "' cannot be opened");
  std::stringstream text;
  text << in.rdbuf();
  return parse_plan(text.str(), path);
}

std::string plan_to_json(const Plan& p) {
  auto range = [](const AxisRange& a) {
    return json{{"from_deg", a.from_deg}, {"to_deg", a.to_deg}, {"step_deg", a.step_deg}};
  };
  json passes = json::array();
  for (const Pass& q : p.passes) {
    passes.push_back({{"point", q.point_id},
                      {"distance_m", q.distance_m},
                      {"distance_sigma_m", q.distance_sigma_m},
                      {"prompt", q.prompt}});
  }
  json j = {{"psi", range(p.psi)},
            {"phi", range(p.phi)},
            {"serpentine", p.serpentine},
            {"passes", passes},
            {"exposures_per_position", p.exposures_per_position},
            {"revisit_zero_every", p.revisit_zero_every},
            {"correct_drift", p.correct_drift},
            {"keep_frames", p.keep_frames},
            {"exposure_us", p.exposure_us},
            {"peak_target", p.peak_target},
            {"image_width", p.image_width},
            {"image_height", p.image_height},
            {"pixel_pitch_um", p.pixel_pitch_um},
            {"focal_mm", p.focal_mm}};
  if (!p.board.empty()) {
    j["board"] = p.board;
    j.erase("passes");
    j.erase("correct_drift");
  }
  return j.dump(2) + "\n";
}

}  // namespace goniocal::acquisition
