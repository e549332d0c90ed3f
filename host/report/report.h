// `goniocal report`: PNG plots of a CalibrationResult (drawn with OpenCV) and a Markdown summary
// that links them. Works for every result that carries residuals (rotary table, chessboard).
#pragma once

#include <filesystem>
#include <vector>

#include "calib/result.h"

namespace goniocal::report {

struct ReportFiles {
  std::filesystem::path summary;             // report.md
  std::vector<std::filesystem::path> plots;  // PNGs, in the order the summary shows them
};

// Writes into `directory` (created if missing): spots.png (board-view results, whose residual ids
// are "view:corner": coverage.png and view_rms.png instead, and a table of views), residuals_image.png,
// residuals_table.png (when the observations have table angles), distortion.png,
// uncertainty.png, projection_uncertainty.png (results with a covariance: report/projection_uncertainty.h),
// focal_vs_distance.png (multi-distance sets) and report.md.
ReportFiles write_report(const calib::CalibrationResult& result, const std::filesystem::path& directory);

}  // namespace goniocal::report
