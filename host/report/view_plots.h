// Figures for calibrations from board views (chessboard / Zhang), whose residual ids are
// "view:corner" and which have no table angles.
#pragma once

#include <string>
#include <vector>

#include "calib/result.h"
#include "report/plot.h"

namespace goniocal::report {

struct ViewSummary {
  std::string name;
  double rms_px = 0;  // per corner, Euclidean, under the result
  std::size_t corners = 0;
  bool rejected = false;  // an outlier view, left out of the solve
};

// The views of a board-view result in the order they first appear; empty when the result's
// residuals are not "view:corner" without table angles (e.g. a rotary-table result).
std::vector<ViewSummary> view_summaries(const calib::CalibrationResult& r);

// Every view's corners over the image, one colour per view, with the 8x8-cell coverage.
Canvas coverage_plot(const calib::CalibrationResult& r, const std::vector<ViewSummary>& views);
// A bar per view; outlier views red.
Canvas view_rms_plot(const std::vector<ViewSummary>& views);

}  // namespace goniocal::report
