// describe_plan (plan.h): what a dry run prints. Apart from plan.cpp, which reads plan.json on
// its own (the fuzz targets compile it without the solver this needs).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "acquisition/plan.h"
#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "io/error.h"
#include "io/format.h"
#include "io/progress.h"
#include "model/camera_model.h"

namespace goniocal::acquisition {
namespace {

constexpr double kExpectedCentroidNoisePx = 0.06;  // the published experiment's residual RMS

}  // namespace

std::string describe_plan(const Plan& plan) {
  const std::vector<PlannedPosition> all = positions(plan);
  size_t grid = 0;
  for (const auto& p : all) grid += p.kind == PositionKind::grid;
  std::ostringstream out;
  if (!plan.board.empty()) {
    out << "plan: " << all.size() << " views of the board " << plan.board << "\n";
  } else {
    out << "plan: " << all.size() << " positions (" << grid << " grid, " << all.size() - grid
        << " zero revisits) in " << plan.passes.size() << " pass(es)\n";
  }
  out << "  psi " << plan.psi.from_deg << ".." << plan.psi.to_deg << " step " << plan.psi.step_deg << " deg, phi "
      << plan.phi.from_deg << ".." << plan.phi.to_deg << " step " << plan.phi.step_deg << " deg"
      << (plan.serpentine ? ", serpentine" : "") << ", " << plan.exposures_per_position << " exposure(s) each\n";
  for (size_t i = 0; plan.board.empty() && i < plan.passes.size(); ++i) {
    out << "  pass " << i << ": point " << plan.passes[i].point_id << " at " << plan.passes[i].distance_m << " m"
        << (plan.passes[i].prompt.empty() ? "" : " (prompt: " + plan.passes[i].prompt + ")") << "\n";
  }
  // A real table steps ~1 deg in about 1 s and settles to an arcsecond in about 2 s.
  double seconds = 0;
  for (size_t i = 1; i < all.size(); ++i) {
    const double step = std::max(std::abs(all[i].psi_deg - all[i - 1].psi_deg), std::abs(all[i].phi_deg - all[i - 1].phi_deg));
    seconds += 2.0 + step * 1.0 + 0.05 * plan.exposures_per_position;
  }
  out << "  estimated duration on a real table: " << io::format_duration(seconds) << "\n";
  if (!plan.board.empty()) return out.str();  // the board's views are predicted by nothing simpler than running them

  // The calibration this plan can give: the same grid and LEDs simulated with the nominal camera
  // at the published experiment's centroid noise, solved as the run will be.
  try {
    calib::SimulationConfig sim;
    sim.camera = {plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm};
    sim.intrinsics = model::nominal_intrinsics(plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm);
    sim.psi = {plan.psi.from_deg, plan.psi.to_deg, plan.psi.step_deg};
    sim.phi = {plan.phi.from_deg, plan.phi.to_deg, plan.phi.step_deg};
    sim.noise_px = kExpectedCentroidNoisePx / std::sqrt(static_cast<double>(plan.exposures_per_position));
    std::vector<double> distances;
    for (const Pass& p : plan.passes) distances.push_back(p.distance_m);
    sim.points = calib::points_at_distances(distances);
    const calib::Simulation simulated = calib::simulate(sim);
    calib::ObservationSet set{"plan", simulated.observations};
    calib::SolveOptions solve;
    const calib::CalibrationResult r = calib::solve_rotary(set, sim.camera, solve);
    out << io::format("  expected uncertainty at %.3f px centroid noise: ax %.3f px, ay %.3f px, u0 %.3f px, "
                      "v0 %.3f px, k1 %.2g; angular error %.2f arcsec\n",
                      sim.noise_px, r.std[model::ax], r.std[model::ay], r.std[model::u0], r.std[model::v0], r.std[model::k1],
               r.predicted_angular_error_arcsec);
  } catch (const Error& e) {
    out << "  expected uncertainty: this plan cannot determine the camera model: " << e.what() << "\n";
  }
  return out.str();
}

}  // namespace goniocal::acquisition
