// RESULT.json as the one writer emits it: every key named in docs/result-format.md (and nothing
// named there that the writer never emits), and every file traceable to its maker and inputs.
#include <gtest/gtest.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "calib/validation.h"
#include "calib/writer.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/provenance.h"

namespace goniocal::calib {
namespace {

using nlohmann::json;

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

class ResultFormat : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("goniocal-result-format-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A solve of simulated observations read back from a CSV file, as `goniocal solve` does it.
  CalibrationResult solved(const SimulationConfig& config, const SolveOptions& options, ObservationSet* set_out = nullptr) {
    const Simulation sim = simulate(config);
    const auto csv = dir_ / "observations.csv";
    io::write_file_atomically(csv, observations_to_csv(sim.observations));
    const ObservationSet set = read_observations(csv);
    CalibrationResult r = solve_rotary(set, config.camera, options);
    add_input(r, "observations", csv);
    if (set_out) *set_out = set;
    return r;
  }

  json written(CalibrationResult r, const std::string& name) {
    const auto path = dir_ / name;
    write_calibration(r, {path, {}, {}, {}});
    return json::parse(read_text(path));
  }

  std::filesystem::path dir_;
};

bool is_intrinsics_object(const json& value) {
  if (!value.is_object() || value.size() != model::kIntrinsicNames.size()) return false;
  for (const auto name : model::kIntrinsicNames)
    if (!value.contains(std::string(name))) return false;
  return true;
}

// Key paths as the document writes them: "a.b" for objects, "a[].b" inside arrays of objects;
// an intrinsics object is one key (its eleven names are documented once).
void collect_keys(const json& value, const std::string& prefix, std::set<std::string>* keys) {
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) {
      const std::string path = prefix.empty() ? key : prefix + "." + key;
      keys->insert(path);
      if (!is_intrinsics_object(child)) collect_keys(child, path, keys);
    }
  } else if (value.is_array()) {
    for (const auto& child : value) {
      if (child.is_object()) collect_keys(child, prefix + "[]", keys);
    }
  }
}

// The key paths the document names: backticked words in the first column of its tables.
std::set<std::string> documented_keys() {
  std::set<std::string> keys;
  std::istringstream doc(read_text(std::filesystem::path(GONIOCAL_SOURCE_DIR) / "docs" / "result-format.md"));
  const std::regex token("`([A-Za-z_][A-Za-z0-9_.\\[\\]]*)`");
  std::string line;
  while (std::getline(doc, line)) {
    if (line.rfind("| ", 0) != 0) continue;
    const std::string first_column = line.substr(2, line.find(" |", 1) - 2);
    for (std::sregex_iterator it(first_column.begin(), first_column.end(), token), end; it != end; ++it)
      keys.insert((*it)[1]);
  }
  return keys;
}

TEST_F(ResultFormat, TheDocumentNamesEveryKeyTheWriterEmitsAndNoOther) {
  std::set<std::string> emitted;
  // The paper model with every check the solve command adds, over two points...
  SimulationConfig two_points;
  two_points.points = points_at_distances({2.5, 5.0});
  two_points.psi = two_points.phi = AngleGrid{-12, 12, 2};
  ObservationSet set;
  CalibrationResult paper = solved(two_points, SolveOptions{}, &set);
  paper.cross_validation = cross_validate(set, two_points.camera, SolveOptions{});
  SolveOptions full;
  full.model = ModelKind::full;
  for (const auto& p : two_points.points) full.distances.push_back({p.id, p.distance_m, 0.001});
  paper.per_point_fits = per_point_paper_fits(set, two_points.camera, full);
  collect_keys(written(paper, "paper.json"), "", &emitted);
  // ...the full model (t_rc_mm, distances) and a chessboard result's two uncertainties.
  collect_keys(written(solved(two_points, full), "full.json"), "", &emitted);
  CalibrationResult board = paper;
  board.std_covariance = board.std_jackknife = board.std;
  board.std_method = "the larger of the two per parameter";
  collect_keys(written(board, "board.json"), "", &emitted);
  // ...two mounts of the camera on a table with errors (mounts, the table, a residual's mount)
  // and the simulation's ground truth, which states every table error.
  SimulationConfig two_mounts;
  two_mounts.psi = two_mounts.phi = AngleGrid{-12, 12, 3};
  two_mounts.mount_roll_deg = {0, 90};
  two_mounts.table.nonorthogonality_rad = 10.0 / model::kRadToArcsec;
  two_mounts.table.psi.scale = 20e-6;
  collect_keys(written(solved(two_mounts, SolveOptions{}), "mounts.json"), "", &emitted);
  collect_keys(json::parse(result_to_json(simulate(two_mounts).truth)), "", &emitted);

  const std::set<std::string> documented = documented_keys();
  for (const auto& key : emitted) EXPECT_TRUE(documented.count(key)) << "docs/result-format.md does not name '" << key << "'";
  std::set<std::string> known = emitted;
  for (const auto name : model::kIntrinsicNames) known.insert(std::string(name));
  for (const auto& key : documented)
    EXPECT_TRUE(known.count(key)) << "docs/result-format.md names '" << key << "', which the writer never emits";
}

TEST_F(ResultFormat, AResultNamesItsMakerItsTimeItsCommandAndItsInputsByHash) {
  const std::vector<const char*> argv = {"goniocal", "solve", "observations.csv", "-o", "RESULT.json"};
  io::record_command_line(static_cast<int>(argv.size()), argv.data());
  const std::time_t before = std::time(nullptr);
  const json j = written(solved(SimulationConfig{}, SolveOptions{}), "RESULT.json");
  const std::time_t after = std::time(nullptr);

  EXPECT_EQ(j["format"], "goniocal-result");
  EXPECT_EQ(j["format_version"], 1);
  EXPECT_EQ(j["goniocal_version"]["version"], io::build_info().version);
  EXPECT_TRUE(std::regex_match(j["goniocal_version"]["git_commit"].get<std::string>(),
                               std::regex("[0-9a-f]{40}(-dirty)?|unknown")))
      << j["goniocal_version"];
  EXPECT_TRUE(std::regex_match(j["goniocal_version"]["build_date"].get<std::string>(), std::regex("\\d{4}-\\d\\d-\\d\\d")));
  std::tm tm{};
  ASSERT_TRUE(strptime(j["created_utc"].get<std::string>().c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) << j["created_utc"];
  const std::time_t created = timegm(&tm);
  EXPECT_LE(before, created);
  EXPECT_LE(created, after);
  EXPECT_EQ(j["command_line"], json(std::vector<std::string>(argv.begin(), argv.end())));

  // The hash is the one sha256sum (coreutils) gives for the same file.
  const auto csv = dir_ / "observations.csv";
  ASSERT_EQ(j["inputs"].size(), 1u);
  EXPECT_EQ(j["inputs"][0]["role"], "observations");
  EXPECT_EQ(j["inputs"][0]["path"], csv.string());
  EXPECT_EQ(j["inputs"][0]["bytes"], std::filesystem::file_size(csv));
  FILE* pipe = ::popen(("sha256sum '" + csv.string() + "'").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char digest[65] = {};
  ASSERT_EQ(std::fread(digest, 1, 64, pipe), 64u);
  ::pclose(pipe);
  EXPECT_EQ(j["inputs"][0]["sha256"], std::string(digest));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["failure"], json::array());
}

TEST_F(ResultFormat, ProvenanceSurvivesAReadAndAnotherFormatIsRefused) {
  CalibrationResult r = solved(SimulationConfig{}, SolveOptions{});
  write_calibration(r, {dir_ / "RESULT.json", {}, {}, {}});
  const CalibrationResult back = read_result_json(dir_ / "RESULT.json");
  EXPECT_EQ(back.provenance.git_commit, r.provenance.git_commit);
  EXPECT_EQ(back.provenance.created_utc, r.provenance.created_utc);
  EXPECT_EQ(back.provenance.command_line, r.provenance.command_line);
  ASSERT_EQ(back.provenance.inputs.size(), 1u);
  EXPECT_EQ(back.provenance.inputs[0].sha256, r.provenance.inputs[0].sha256);
  EXPECT_EQ(result_to_json(back), result_to_json(r));

  json j = json::parse(read_text(dir_ / "RESULT.json"));
  j["format_version"] = 2;
  try {
    result_from_json(j.dump(), "newer.json");
    FAIL() << "a newer format_version was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("newer.json: format_version 2 is newer"), std::string::npos) << e.what();
  }
  j["format_version"] = 1;
  j["format"] = "something-else";
  EXPECT_THROW(result_from_json(j.dump(), "other.json"), Error);
}

TEST_F(ResultFormat, TheExportsAndTheReportGoThroughTheSameWriter) {
  CalibrationResult r = solved(SimulationConfig{}, SolveOptions{});
  const WrittenCalibration w =
      write_calibration(r, {dir_ / "RESULT.json", dir_ / "camera.yaml", dir_ / "camera.cameramodel", dir_ / "report"});
  EXPECT_TRUE(std::filesystem::file_size(w.opencv_yaml) > 0);
  EXPECT_TRUE(std::filesystem::file_size(w.mrcal_model) > 0);
  EXPECT_EQ(w.report_summary, dir_ / "report" / "report.md");
  EXPECT_GT(w.report_plots, 0u);
  // The conversion note is in RESULT.json as written, and the report shows the same warnings.
  const json j = json::parse(read_text(w.result));
  bool noted = false;
  for (const auto& warning : j["warnings"]) noted |= warning.get<std::string>().rfind("export: ", 0) == 0;
  EXPECT_TRUE(noted) << j["warnings"];
  EXPECT_NE(read_text(w.report_summary).find("export: "), std::string::npos);

}

TEST_F(ResultFormat, AFailedCalibrationIsRefusedSayingWhyAndKeptOnlyWhenAsked) {
  CalibrationResult r = solved(SimulationConfig{}, SolveOptions{});
  r.intrinsics[model::u0] = -71544;  // what swapped psi/phi columns once gave
  r.rms_u_px = 4.5, r.rms_v_px = 8.5;
  CalibrationOutputs outputs{dir_ / "RESULT.json", dir_ / "camera.yaml", {}, dir_ / "report"};
  outputs.what_to_check = "the column order";
  try {
    CalibrationResult copy = r;
    write_calibration(copy, outputs);
    FAIL() << "a failed calibration was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::solve_failed);
    const std::string m = e.what();
    EXPECT_NE(m.find("residual RMS 4.5 / 8.5 px (u / v) is above 2 px"), std::string::npos) << m;
    EXPECT_NE(m.find("the principal point (-71544, "), std::string::npos) << m;
    EXPECT_NE(m.find("Check the column order."), std::string::npos) << m;
    EXPECT_NE(m.find("No RESULT.json written (--keep-failed"), std::string::npos) << m;
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "RESULT.json"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "camera.yaml"));

  outputs.keep_failed = true;
  EXPECT_THROW(write_calibration(r, outputs), Error);
  const json j = json::parse(read_text(dir_ / "RESULT.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["failure"].size(), 2u) << j["failure"];
  EXPECT_FALSE(std::filesystem::exists(dir_ / "camera.yaml"));  // never exported
  EXPECT_FALSE(std::filesystem::exists(dir_ / "report"));
}

TEST(CalibrationFailures, NameEachCheckThatFailsAndNoneOnAGoodCalibration) {
  SimulationConfig config;
  config.psi = config.phi = AngleGrid{-12, 12, 3};
  CalibrationResult r = solve_rotary(ObservationSet{"simulated", simulate(config).observations}, config.camera, SolveOptions{});
  EXPECT_EQ(calibration_failures(r), std::vector<std::string>{});
  CalibrationResult far = r;
  far.camera.focal_mm = 35;  // ax 4562 px against 6364 px nominal: 28 % away
  ASSERT_EQ(calibration_failures(far).size(), 1u);
  EXPECT_NE(calibration_failures(far)[0].find("ax = 456"), std::string::npos) << calibration_failures(far)[0];
  EXPECT_NE(calibration_failures(far)[0].find("28 % away"), std::string::npos) << calibration_failures(far)[0];
  CalibrationResult unknown_lens = far;
  unknown_lens.camera.focal_mm = 0;  // a chessboard calibration given no lens: nothing to compare with
  EXPECT_EQ(calibration_failures(unknown_lens), std::vector<std::string>{});
  CalibrationResult stopped = r;
  stopped.solver.converged = false;
  EXPECT_EQ(calibration_failures(stopped), std::vector<std::string>{"the solver stopped without converging"});
  CalibrationResult edge = r;
  edge.intrinsics[model::v0] = 2047.5;  // the image's last edge is inside
  edge.rms_u_px = kFailedResidualRmsPx;
  EXPECT_EQ(calibration_failures(edge), std::vector<std::string>{});
}

}  // namespace
}  // namespace goniocal::calib
