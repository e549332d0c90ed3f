// THE writer of what a calibration leaves: RESULT.json stamped with its provenance, the OpenCV and
// mrcal exports and the report, one path for `goniocal solve`, `goniocal chessboard calibrate` and
// the solve of a run directory, so a calibration reads the same whoever wrote it.
//
//   CalibrationResult r = solve...;
//   calib::add_input(r, "observations", csv_path);               // hashed (SHA-256) now
//   calib::write_calibration(r, {.result = "RESULT.json", .opencv_yaml = "camera.yaml"});
//
// Order: the exports first (their conversion note joins r.warnings), then RESULT.json, then the
// report, which shows the result as written. Keys and units: docs/result-format.md.
#pragma once

#include <filesystem>
#include <string>
#include <utility>

#include "calib/result.h"

namespace goniocal::calib {

struct CalibrationOutputs {
  CalibrationOutputs(std::filesystem::path result_json, std::filesystem::path opencv = {},
                     std::filesystem::path mrcal = {}, std::filesystem::path report = {})
      : result(std::move(result_json)), opencv_yaml(std::move(opencv)), mrcal_model(std::move(mrcal)),
        report_dir(std::move(report)) {}
  std::filesystem::path result;       // RESULT.json (required)
  std::filesystem::path opencv_yaml;  // OpenCV FileStorage YAML; empty: not written
  std::filesystem::path mrcal_model;  // mrcal .cameramodel; empty: not written
  std::filesystem::path report_dir;   // plots + report.md; empty: not written
  // A calibration that fails calib::calibration_failures is refused (Error solve_failed, exit 8)
  // and nothing is written; with keep_failed RESULT.json is still written, marked "failed".
  bool keep_failed = false;
  // What the person should check when it fails, e.g. the CSV's column order or the board spec.
  std::string what_to_check;
};

struct WrittenCalibration {
  std::filesystem::path result, opencv_yaml, mrcal_model;
  std::filesystem::path report_summary;  // report.md, or empty
  size_t report_plots = 0;
};

// Records an input file with its SHA-256 and size. Throws Error(bad_input) naming the file when it
// cannot be read.
void add_input(CalibrationResult& result, const std::string& role, const std::filesystem::path& path);

// Fills result.provenance's build, created_utc and (when empty) the command line this process
// recorded (io::record_command_line).
void stamp_provenance(CalibrationResult& result);

// Stamps the provenance, checks the calibration (calib::calibration_failures), then writes every
// output asked for. A failed calibration throws Error(solve_failed) saying why and what to check,
// after writing RESULT.json (status "failed", no exports, no report) only when keep_failed asks.
// Throws Error(io) naming a file not written.
WrittenCalibration write_calibration(CalibrationResult& result, const CalibrationOutputs& outputs);

}  // namespace goniocal::calib
