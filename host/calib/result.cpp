// RESULT.json: writing and reading a CalibrationResult. NaN and absent values become null.
#include "calib/result.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/json_integer.h"

namespace goniocal::calib {
namespace {

using nlohmann::json;

json number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json vector_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json intrinsics_json(const model::Intrinsics& values) {
  json out = json::object();
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    out[std::string(model::kIntrinsicNames[static_cast<size_t>(i)])] =
        number_or_null(values[static_cast<size_t>(i)]);
  }
  return out;
}

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw Error(ErrorKind::bad_input, where + ": " + what);
}

const json& member(const json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) bad(where, std::string("missing key '") + key + "'");
  return object.at(key);
}

double number(const json& value, const std::string& where, const std::string& key) {
  if (value.is_null()) return std::nan("");
  if (!value.is_number()) bad(where, "key '" + key + "' is not a number");
  return value.get<double>();
}

// An integer field; get<int>() of 1e99 or get<size_t>() of -5.5 would be undefined behaviour.
template <typename T>
T whole(const json& value, const std::string& where, const std::string& key) {
  if (const auto x = io::json_integer<T>(value)) return *x;
  bad(where, "key '" + key + "' is not an integer in range: " + value.dump());
}

template <typename T>
T whole_or(const json& object, const char* key, T fallback, const std::string& where, const std::string& prefix) {
  return object.contains(key) ? whole<T>(object[key], where, prefix + key) : fallback;
}

Eigen::Vector3d vector_from(const json& value, const std::string& where, const std::string& key) {
  if (!value.is_array() || value.size() != 3) bad(where, "key '" + key + "' is not a 3-vector");
  return {number(value[0], where, key), number(value[1], where, key), number(value[2], where, key)};
}

model::Intrinsics intrinsics_from(const json& object, const std::string& where, const std::string& key) {
  model::Intrinsics out{};
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const std::string name(model::kIntrinsicNames[static_cast<size_t>(i)]);
    out[static_cast<size_t>(i)] = number(member(object, name.c_str(), where + ": " + key), where, key + "." + name);
  }
  return out;
}

using model::kDegToRad;
using model::kRadToArcsec;
using model::kRadToDeg;

json axes_json(double psi, double phi) { return {{"psi", number_or_null(psi)}, {"phi", number_or_null(phi)}}; }

json table_json(const TableResult& t) {
  const model::TableErrors& e = t.errors;
  const double nan = std::nan("");
  json j = {{"nonorthogonality_arcsec",
             number_or_null(t.is_truth || t.nonorthogonality_estimated ? e.nonorthogonality_rad * kRadToArcsec : nan)},
            {"encoder_scale_ppm", axes_json(t.is_truth || t.encoder_scale_estimated ? e.psi.scale * 1e6 : nan,
                                            t.is_truth ? e.phi.scale * 1e6 : nan)}};
  if (t.is_truth) {
    j["eccentricity_arcsec"] = axes_json(e.psi.ecc1_rad * kRadToArcsec, e.phi.ecc1_rad * kRadToArcsec);
    j["eccentricity_phase_deg"] = axes_json(e.psi.ecc1_phase_rad * kRadToDeg, e.phi.ecc1_phase_rad * kRadToDeg);
    j["eccentricity2_arcsec"] = axes_json(e.psi.ecc2_rad * kRadToArcsec, e.phi.ecc2_rad * kRadToArcsec);
    j["eccentricity2_phase_deg"] = axes_json(e.psi.ecc2_phase_rad * kRadToDeg, e.phi.ecc2_phase_rad * kRadToDeg);
    j["wobble_arcsec"] = e.wobble_rad * kRadToArcsec;
    j["wobble_phase_deg"] = e.wobble_phase_rad * kRadToDeg;
    j["axis_offset_mm"] = e.axis_offset_m * 1000;
  }
  return j;
}

json table_std_json(const TableResult& t) {
  return {{"nonorthogonality_arcsec", number_or_null(t.nonorthogonality_std_arcsec)},
          {"encoder_scale_ppm", axes_json(t.encoder_scale_psi_std_ppm, std::nan(""))}};
}

// Reads `table` / `table_std`; a value present is estimated (or, with the truth's extra keys, true).
TableResult table_from(const json& j, const std::string& where) {
  TableResult t;
  auto value = [&](const json& object, const char* key, const std::string& name) {
    return object.is_object() && object.contains(key) ? number(object[key], where, name) : std::nan("");
  };
  auto axes = [&](const json& object, const char* key, double* psi, double* phi) {
    const std::string name = std::string("table.") + key;
    if (!object.contains(key)) return;
    *psi = value(object[key], "psi", name + ".psi");
    *phi = value(object[key], "phi", name + ".phi");
  };
  auto or_zero = [](double x) { return std::isfinite(x) ? x : 0.0; };
  if (j.contains("table") && j["table"].is_object()) {
    const json& table = j["table"];
    t.is_truth = table.contains("wobble_arcsec");
    const double delta = value(table, "nonorthogonality_arcsec", "table.nonorthogonality_arcsec");
    double scale_psi = std::nan(""), scale_phi = std::nan("");
    axes(table, "encoder_scale_ppm", &scale_psi, &scale_phi);
    t.nonorthogonality_estimated = std::isfinite(delta) && !t.is_truth;
    t.encoder_scale_estimated = std::isfinite(scale_psi) && !t.is_truth;
    t.errors.nonorthogonality_rad = or_zero(delta) / kRadToArcsec;
    t.errors.psi.scale = or_zero(scale_psi) * 1e-6;
    t.errors.phi.scale = or_zero(scale_phi) * 1e-6;
    if (t.is_truth) {
      double a = 0, b = 0;
      axes(table, "eccentricity_arcsec", &a, &b);
      t.errors.psi.ecc1_rad = or_zero(a) / kRadToArcsec, t.errors.phi.ecc1_rad = or_zero(b) / kRadToArcsec;
      axes(table, "eccentricity_phase_deg", &a, &b);
      t.errors.psi.ecc1_phase_rad = or_zero(a) * kDegToRad, t.errors.phi.ecc1_phase_rad = or_zero(b) * kDegToRad;
      axes(table, "eccentricity2_arcsec", &a, &b);
      t.errors.psi.ecc2_rad = or_zero(a) / kRadToArcsec, t.errors.phi.ecc2_rad = or_zero(b) / kRadToArcsec;
      axes(table, "eccentricity2_phase_deg", &a, &b);
      t.errors.psi.ecc2_phase_rad = or_zero(a) * kDegToRad, t.errors.phi.ecc2_phase_rad = or_zero(b) * kDegToRad;
      t.errors.wobble_rad = or_zero(value(table, "wobble_arcsec", "table.wobble_arcsec")) / kRadToArcsec;
      t.errors.wobble_phase_rad = or_zero(value(table, "wobble_phase_deg", "table.wobble_phase_deg")) * kDegToRad;
      t.errors.axis_offset_m = or_zero(value(table, "axis_offset_mm", "table.axis_offset_mm")) / 1000;
    }
  }
  if (j.contains("table_std") && j["table_std"].is_object()) {
    const json& sd = j["table_std"];
    t.nonorthogonality_std_arcsec = value(sd, "nonorthogonality_arcsec", "table_std.nonorthogonality_arcsec");
    double phi = 0;
    axes(sd, "encoder_scale_ppm", &t.encoder_scale_psi_std_ppm, &phi);
  }
  return t;
}

}  // namespace

PixelBox calibrated_field(const CalibrationResult& r) {
  PixelBox box{0, r.camera.width - 1.0, 0, r.camera.height - 1.0};
  if (r.residuals.empty()) return box;
  box = {1e300, -1e300, 1e300, -1e300};
  for (const auto& o : r.residuals) {
    box.u_min = std::min(box.u_min, o.u), box.u_max = std::max(box.u_max, o.u);
    box.v_min = std::min(box.v_min, o.v), box.v_max = std::max(box.v_max, o.v);
  }
  return box;
}

std::string result_to_json(const CalibrationResult& r) {
  json j;
  j["format"] = kResultFormat;
  j["format_version"] = kResultFormatVersion;
  const Provenance& prov = r.provenance;
  j["goniocal_version"] = {{"version", prov.goniocal_version}, {"git_commit", prov.git_commit}, {"build_date", prov.build_date}};
  j["created_utc"] = prov.created_utc;
  j["command_line"] = prov.command_line;
  j["inputs"] = json::array();
  for (const InputFile& f : prov.inputs) {
    j["inputs"].push_back({{"role", f.role}, {"path", f.path}, {"sha256", f.sha256}, {"bytes", f.bytes}});
  }
  j["status"] = r.status;
  j["failure"] = r.failure;
  j["model"] = r.model;
  j["camera"] = {{"width", r.camera.width},
                 {"height", r.camera.height},
                 {"pixel_pitch_um", r.camera.pixel_pitch_um},
                 {"focal_mm", r.camera.focal_mm}};
  j["intrinsics"] = intrinsics_json(r.intrinsics);
  j["std"] = intrinsics_json(r.std);
  if (r.std_covariance) j["std_covariance"] = intrinsics_json(*r.std_covariance);
  if (r.std_jackknife) j["std_jackknife"] = intrinsics_json(*r.std_jackknife);
  if (!r.std_method.empty()) j["std_method"] = r.std_method;
  j["held"] = r.held;
  j["R_rc"] = json::array();
  for (int row = 0; row < 3; ++row) j["R_rc"].push_back({r.R_rc(row, 0), r.R_rc(row, 1), r.R_rc(row, 2)});
  j["t_rc_mm"] = r.t_rc_mm ? vector_json(*r.t_rc_mm) : json(nullptr);
  j["t_rc_std_mm"] = r.t_rc_std_mm ? vector_json(*r.t_rc_std_mm) : json(nullptr);
  j["points"] = json::array();
  for (const auto& p : r.points) {
    j["points"].push_back({{"id", p.id},
                           {"direction", vector_json(p.direction)},
                           {"distance_m", p.distance_m ? json(*p.distance_m) : json(nullptr)},
                           {"distance_std_m", p.distance_std_m ? number_or_null(*p.distance_std_m) : json(nullptr)}});
  }
  j["rms_px"] = {{"u", r.rms_u_px}, {"v", r.rms_v_px}};
  j["angular_rms_arcsec"] = number_or_null(r.angular_rms_arcsec);
  j["predicted_angular_error_arcsec"] = number_or_null(r.predicted_angular_error_arcsec);
  j["n_observations"] = r.n_observations;
  j["n_rejected"] = r.n_rejected;
  j["warnings"] = r.warnings;
  json matrix = json::array();
  for (Eigen::Index row = 0; row < r.correlation.rows(); ++row) {
    json line = json::array();
    for (Eigen::Index col = 0; col < r.correlation.cols(); ++col) line.push_back(number_or_null(r.correlation(row, col)));
    matrix.push_back(line);
  }
  j["correlation"] = {{"names", r.correlation_names}, {"matrix", matrix}};
  j["solver"] = {{"iterations", r.solver.iterations},
                 {"final_cost", r.solver.final_cost},
                 {"converged", r.solver.converged},
                 {"seconds", r.solver.seconds}};
  j["residuals"] = json::array();
  for (const auto& o : r.residuals) {
    j["residuals"].push_back({{"point", o.point},
                              {"psi_deg", number_or_null(o.psi_deg)},
                              {"phi_deg", number_or_null(o.phi_deg)},
                              {"u", o.u},
                              {"v", o.v},
                              {"du", o.du},
                              {"dv", o.dv},
                              {"rejected", o.rejected}});
    if (o.mount != 0) j["residuals"].back()["mount"] = o.mount;
  }
  if (r.cross_validation) {
    json groups = json::array();
    for (const auto& g : r.cross_validation->groups) {
      groups.push_back({{"name", g.name},
                        {"n_observations", g.n_observations},
                        {"intrinsics", intrinsics_json(g.intrinsics)},
                        {"rms_px", g.rms_px},
                        {"heldout_rms_px", g.heldout_rms_px},
                        {"heldout_rms_arcsec", g.heldout_rms_arcsec}});
    }
    j["cross_validation"] = {{"groups", groups},
                             {"mean", intrinsics_json(r.cross_validation->mean)},
                             {"std", intrinsics_json(r.cross_validation->std_dev)},
                             {"outer_ring", {{"n_observations", r.cross_validation->outer_ring_n},
                                             {"rms_px", r.cross_validation->outer_ring_rms_px},
                                             {"rms_arcsec", r.cross_validation->outer_ring_rms_arcsec}}}};
  } else {
    j["cross_validation"] = nullptr;
  }
  j["per_point_fits"] = json::array();
  for (const auto& f : r.per_point_fits) {
    j["per_point_fits"].push_back({{"point", f.point},
                                   {"distance_m", f.distance_m},
                                   {"intrinsics", intrinsics_json(f.intrinsics)},
                                   {"std", intrinsics_json(f.std)}});
  }
  j["source"] = r.source;
  j["n_mounts"] = r.n_mounts;
  j["table"] = table_json(r.table);
  j["table_std"] = table_std_json(r.table);
  if (!r.mounts.empty()) {
    j["mounts"] = json::array();
    for (const auto& m : r.mounts) {
      json rows = json::array();
      for (int row = 0; row < 3; ++row) rows.push_back({m.R_rc(row, 0), m.R_rc(row, 1), m.R_rc(row, 2)});
      j["mounts"].push_back({{"mount", m.mount}, {"R_rc", rows}, {"t_rc_mm", m.t_rc_mm ? vector_json(*m.t_rc_mm) : json(nullptr)}});
    }
  }
  return j.dump(2) + "\n";
}

CalibrationResult result_from_json(std::string_view text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    bad(where, std::string("not valid JSON: ") + e.what());
  }
  CalibrationResult r;
  try {
    if (j.contains("format") && j["format"] != kResultFormat)
      bad(where, "key 'format' is " + j["format"].dump() + ", not \"" + kResultFormat + "\": not a goniocal result");
    if (j.contains("format_version")) {
      const int version = whole<int>(j["format_version"], where, "format_version");
      if (version > kResultFormatVersion)
        bad(where, "format_version " + std::to_string(version) + " is newer than this goniocal reads (" +
                       std::to_string(kResultFormatVersion) + "): update goniocal");
    }
    Provenance& prov = r.provenance;
    if (j.contains("goniocal_version") && j["goniocal_version"].is_object()) {
      const auto& v = j["goniocal_version"];
      prov.goniocal_version = v.value("version", "");
      prov.git_commit = v.value("git_commit", "");
      prov.build_date = v.value("build_date", "");
    }
    prov.created_utc = j.value("created_utc", "");
    if (j.contains("command_line")) prov.command_line = j["command_line"].get<std::vector<std::string>>();
    if (j.contains("inputs")) {
      for (const auto& f : j["inputs"]) {
        InputFile input;
        input.role = member(f, "role", where).get<std::string>();
        input.path = member(f, "path", where).get<std::string>();
        input.sha256 = member(f, "sha256", where).get<std::string>();
        input.bytes = whole<uintmax_t>(member(f, "bytes", where), where, "inputs.bytes");
        prov.inputs.push_back(input);
      }
    }
    r.status = j.value("status", "ok");
    if (r.status != "ok" && r.status != "failed") bad(where, "key 'status' is '" + r.status + "', not ok or failed");
    if (j.contains("failure")) r.failure = j["failure"].get<std::vector<std::string>>();
    r.model = member(j, "model", where).get<std::string>();
    if (j.contains("camera")) {
      const auto& c = j["camera"];
      r.camera.width = whole<int>(member(c, "width", where), where, "camera.width");
      r.camera.height = whole<int>(member(c, "height", where), where, "camera.height");
      r.camera.pixel_pitch_um = number(member(c, "pixel_pitch_um", where), where, "camera.pixel_pitch_um");
      r.camera.focal_mm = number(member(c, "focal_mm", where), where, "camera.focal_mm");
    }
    r.intrinsics = intrinsics_from(member(j, "intrinsics", where), where, "intrinsics");
    r.std = intrinsics_from(member(j, "std", where), where, "std");
    for (const char* key : {"std_covariance", "std_jackknife"}) {
      if (!j.contains(key) || j[key].is_null()) continue;
      (std::string(key) == "std_covariance" ? r.std_covariance : r.std_jackknife) = intrinsics_from(j[key], where, key);
    }
    if (j.contains("std_method")) {
      if (!j["std_method"].is_string()) bad(where, "key 'std_method' is not a string");
      r.std_method = j["std_method"].get<std::string>();
    }
    if (j.contains("held")) r.held = j["held"].get<std::vector<std::string>>();
    const json& rows = member(j, "R_rc", where);
    if (!rows.is_array() || rows.size() != 3) bad(where, "key 'R_rc' is not 3 rows");
    for (int row = 0; row < 3; ++row) r.R_rc.row(row) = vector_from(rows[static_cast<size_t>(row)], where, "R_rc").transpose();
    const json& t = member(j, "t_rc_mm", where);
    if (!t.is_null()) r.t_rc_mm = vector_from(t, where, "t_rc_mm");
    if (j.contains("t_rc_std_mm") && !j["t_rc_std_mm"].is_null()) r.t_rc_std_mm = vector_from(j["t_rc_std_mm"], where, "t_rc_std_mm");
    for (const auto& p : member(j, "points", where)) {
      ReferencePointResult point;
      point.id = member(p, "id", where).get<std::string>();
      point.direction = vector_from(member(p, "direction", where), where, "points.direction");
      if (p.contains("distance_m") && !p["distance_m"].is_null()) point.distance_m = p["distance_m"].get<double>();
      if (p.contains("distance_std_m") && !p["distance_std_m"].is_null()) point.distance_std_m = p["distance_std_m"].get<double>();
      r.points.push_back(point);
    }
    const json& rms = member(j, "rms_px", where);
    r.rms_u_px = number(member(rms, "u", where), where, "rms_px.u");
    r.rms_v_px = number(member(rms, "v", where), where, "rms_px.v");
    if (j.contains("angular_rms_arcsec")) r.angular_rms_arcsec = number(j["angular_rms_arcsec"], where, "angular_rms_arcsec");
    if (j.contains("predicted_angular_error_arcsec"))
      r.predicted_angular_error_arcsec = number(j["predicted_angular_error_arcsec"], where, "predicted_angular_error_arcsec");
    r.n_observations = whole<size_t>(member(j, "n_observations", where), where, "n_observations");
    r.n_rejected = whole<size_t>(member(j, "n_rejected", where), where, "n_rejected");
    r.warnings = member(j, "warnings", where).get<std::vector<std::string>>();
    if (j.contains("correlation") && j["correlation"].is_object()) {
      r.correlation_names = j["correlation"]["names"].get<std::vector<std::string>>();
      const auto& m = j["correlation"]["matrix"];
      const auto n = static_cast<Eigen::Index>(m.size());
      r.correlation = Eigen::MatrixXd::Zero(n, n);
      for (Eigen::Index row = 0; row < n; ++row)
        for (Eigen::Index col = 0; col < n; ++col)
          // at(): a short row must be refused, not read past (const operator[] does not check;
          // found by fuzz.result_json under ASan).
          r.correlation(row, col) = number(m.at(static_cast<size_t>(row)).at(static_cast<size_t>(col)), where, "correlation.matrix");
    }
    if (j.contains("solver")) {
      const auto& s = j["solver"];
      r.solver.iterations = whole_or(s, "iterations", 0, where, "solver.");
      r.solver.final_cost = s.value("final_cost", 0.0);
      r.solver.converged = s.value("converged", false);
      r.solver.seconds = s.value("seconds", 0.0);
    }
    if (j.contains("residuals")) {
      for (const auto& o : j["residuals"]) {
        ObservationResidual res;
        res.point = member(o, "point", where).get<std::string>();
        res.psi_deg = number(member(o, "psi_deg", where), where, "residuals.psi_deg");
        res.phi_deg = number(member(o, "phi_deg", where), where, "residuals.phi_deg");
        res.u = number(member(o, "u", where), where, "residuals.u");
        res.v = number(member(o, "v", where), where, "residuals.v");
        res.du = number(member(o, "du", where), where, "residuals.du");
        res.dv = number(member(o, "dv", where), where, "residuals.dv");
        res.rejected = o.value("rejected", false);
        res.mount = whole_or(o, "mount", 0, where, "residuals.");
        r.residuals.push_back(res);
      }
    }
    if (j.contains("cross_validation") && j["cross_validation"].is_object()) {
      const auto& cv = j["cross_validation"];
      CrossValidation out;
      for (const auto& g : member(cv, "groups", where)) {
        CrossValidationGroup group;
        group.name = g.value("name", "");
        group.n_observations = whole_or(g, "n_observations", size_t{0}, where, "cross_validation.groups.");
        group.intrinsics = intrinsics_from(member(g, "intrinsics", where), where, "cross_validation.groups.intrinsics");
        group.rms_px = g.value("rms_px", 0.0);
        group.heldout_rms_px = g.value("heldout_rms_px", 0.0);
        group.heldout_rms_arcsec = g.value("heldout_rms_arcsec", 0.0);
        out.groups.push_back(group);
      }
      out.mean = intrinsics_from(member(cv, "mean", where), where, "cross_validation.mean");
      out.std_dev = intrinsics_from(member(cv, "std", where), where, "cross_validation.std");
      if (cv.contains("outer_ring")) {
        const auto& ring = cv["outer_ring"];
        out.outer_ring_n = whole_or(ring, "n_observations", size_t{0}, where, "cross_validation.outer_ring.");
        out.outer_ring_rms_px = ring.value("rms_px", 0.0);
        out.outer_ring_rms_arcsec = ring.value("rms_arcsec", 0.0);
      }
      r.cross_validation = out;
    }
    if (j.contains("per_point_fits")) {
      for (const auto& f : j["per_point_fits"]) {
        PointFit fit;
        fit.point = member(f, "point", where).get<std::string>();
        fit.distance_m = number(member(f, "distance_m", where), where, "per_point_fits.distance_m");
        fit.intrinsics = intrinsics_from(member(f, "intrinsics", where), where, "per_point_fits.intrinsics");
        fit.std = intrinsics_from(member(f, "std", where), where, "per_point_fits.std");
        r.per_point_fits.push_back(fit);
      }
    }
    if (j.contains("source")) r.source = j["source"].get<std::string>();
    r.n_mounts = whole_or(j, "n_mounts", 1, where, "");
    r.table = table_from(j, where);
    if (j.contains("mounts") && j["mounts"].is_array()) {
      for (const auto& m : j["mounts"]) {
        MountResult mount;
        mount.mount = whole<int>(member(m, "mount", where), where, "mounts.mount");
        const json& mrows = member(m, "R_rc", where);
        if (!mrows.is_array() || mrows.size() != 3) bad(where, "key 'mounts.R_rc' is not 3 rows");
        for (int row = 0; row < 3; ++row)
          mount.R_rc.row(row) = vector_from(mrows[static_cast<size_t>(row)], where, "mounts.R_rc").transpose();
        if (m.contains("t_rc_mm") && !m["t_rc_mm"].is_null()) mount.t_rc_mm = vector_from(m["t_rc_mm"], where, "mounts.t_rc_mm");
        r.mounts.push_back(mount);
      }
    }
  } catch (const json::exception& e) {
    bad(where, std::string("unexpected value: ") + e.what());
  }
  return r;
}

void write_result_json(const std::filesystem::path& path, const CalibrationResult& result) {
  io::write_file_atomically(path, result_to_json(result));
}

CalibrationResult read_result_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open the result file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return result_from_json(buffer.str(), path.string());
}

}  // namespace goniocal::calib
