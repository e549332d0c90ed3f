#include "calib/writer.h"

#include "calib/validation.h"
#include "io/error.h"
#include "io/provenance.h"
#include "io/sha256.h"
#include "report/report.h"

namespace goniocal::calib {

void add_input(CalibrationResult& result, const std::string& role, const std::filesystem::path& path) {
  InputFile file;
  file.role = role;
  file.path = path.string();
  file.sha256 = io::sha256_file_hex(path);
  std::error_code error;
  file.bytes = std::filesystem::file_size(path, error);
  result.provenance.inputs.push_back(file);
}

void stamp_provenance(CalibrationResult& result) {
  const io::BuildInfo& build = io::build_info();
  Provenance& p = result.provenance;
  p.goniocal_version = build.version;
  p.git_commit = build.git_commit;
  p.build_date = build.build_date;
  p.created_utc = io::utc_now_iso8601();
  if (p.command_line.empty()) p.command_line = io::command_line();
}

WrittenCalibration write_calibration(CalibrationResult& result, const CalibrationOutputs& outputs) {
  stamp_provenance(result);
  WrittenCalibration written;
  result.failure = calibration_failures(result);
  if (!result.failure.empty()) {
    result.status = "failed";
    std::string why;
    for (const std::string& reason : result.failure) why += (why.empty() ? "" : "; ") + reason;
    std::string message = "the calibration failed: " + why + ". Check " +
                          (outputs.what_to_check.empty() ? std::string("the input data and the camera options")
                                                         : outputs.what_to_check) +
                          ".";
    if (outputs.keep_failed) {
      write_result_json(outputs.result, result);
      message += " " + outputs.result.string() + " is written, marked failed (--keep-failed).";
    } else {
      message += " No " + outputs.result.filename().string() + " written (--keep-failed writes one, marked failed).";
    }
    throw Error(ErrorKind::solve_failed, message);
  }
  result.status = "ok";
  if (!outputs.opencv_yaml.empty() || !outputs.mrcal_model.empty()) {
    const OpenCvFit fit = fit_opencv_model(result);
    result.warnings.push_back("export: " + fit.note);
    if (!outputs.opencv_yaml.empty()) export_opencv_yaml(result, fit, written.opencv_yaml = outputs.opencv_yaml);
    if (!outputs.mrcal_model.empty()) export_mrcal_cameramodel(result, fit, written.mrcal_model = outputs.mrcal_model);
  }
  write_result_json(written.result = outputs.result, result);
  if (!outputs.report_dir.empty()) {
    const report::ReportFiles files = report::write_report(result, outputs.report_dir);
    written.report_summary = files.summary;
    written.report_plots = files.plots.size();
  }
  return written;
}

}  // namespace goniocal::calib
