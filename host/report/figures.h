// The report's figures as drawn canvases, each with the record of its layout (report/plot.h):
// what write_report saves as PNGs, and what the tests check (aspect, ticks, legends, colour bars,
// reference arrows, the shaded region the data never reached).
#pragma once

#include <string>
#include <vector>

#include "calib/result.h"
#include "report/plot.h"

namespace goniocal::report {

struct Figure {
  std::string file;  // e.g. "distortion.png"
  Canvas canvas;
};

// Every figure of a result, in the order the summary shows them (report/report.h names them).
std::vector<Figure> draw_figures(const calib::CalibrationResult& result);

// The image's extent in pixel coordinates: [-0.5, W - 0.5] x [-0.5, H - 0.5] (docs/conventions.md).
Canvas image_canvas(const calib::CalibrationResult& result, const std::string& title, CanvasOptions options = {});

}  // namespace goniocal::report
