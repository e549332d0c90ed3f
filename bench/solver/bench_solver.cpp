// Benchmarks of the rotary-table solver (issue 4). Prints Markdown for docs/BENCHMARKS.md.
//   bench_solver accuracy   Monte Carlo: |error| RMS vs median reported sigma vs Cramer-Rao bound
//   bench_solver distance   the method's Table 2 (paper model per distance, 5 mm axial offset)
//                           against the full model over all three distances
//   bench_solver speed      one 625-position solve with covariance; solve time against count
//   bench_solver            all of them
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "calib/validation.h"

using namespace goniocal;
using namespace goniocal::calib;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}

// Process CPU time: the machine is shared (load averages of 8-9 on 2 cores while this ran), so
// wall-clock time measures the neighbours; the solver is single-threaded.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double load_average() {
  double load = std::nan("");
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = std::nan("");
    std::fclose(f);
  }
  return load;
}

const int kReported[] = {model::ax, model::ay, model::u0, model::v0, model::k1, model::k2,
                         model::k3, model::p1, model::p2, model::b2};

void accuracy(int trials) {
  SimulationConfig config;  // the published experiment: 25x25 grid, 0.06 px
  SolveOptions options;
  // Cramer-Rao: the covariance at the truth with the true noise (noise-free data, known sigma).
  SimulationConfig exact = config;
  exact.noise_px = 0;
  SolveOptions crb_options = options;
  crb_options.known_sigma_px = config.noise_px;
  const CalibrationResult crb = solve_rotary(ObservationSet{"exact", simulate(exact).observations}, config.camera, crb_options);
  std::vector<std::vector<double>> errors(11), sigmas(11);
  std::vector<double> times, predicted, actual_angle;
  for (int t = 0; t < trials; ++t) {
    config.seed = 500 + static_cast<uint64_t>(t);
    const Simulation sim = simulate(config);
    const double t0 = cpu_seconds();
    const CalibrationResult r = solve_rotary(ObservationSet{"mc", sim.observations}, config.camera, options);
    times.push_back(cpu_seconds() - t0);
    for (int p : kReported) {
      errors[static_cast<size_t>(p)].push_back(r.intrinsics[static_cast<size_t>(p)] - config.intrinsics[static_cast<size_t>(p)]);
      sigmas[static_cast<size_t>(p)].push_back(r.std[static_cast<size_t>(p)]);
    }
    predicted.push_back(r.predicted_angular_error_arcsec);
    // The actual angular error over the field, common rotation removed: compare by projection.
    actual_angle.push_back(compare_by_projection(sim.truth, r).rms_px / config.intrinsics[model::ax] * 206264.8);
  }
  std::printf("### Monte Carlo accuracy (%d trials, published camera and 25x25 grid, 0.06 px noise, paper model)\n\n", trials);
  std::printf("| parameter | truth | RMS error | median reported sigma | Cramer-Rao bound | error / reported | reported / CRB |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (int p : kReported) {
    const auto k = static_cast<size_t>(p);
    double s2 = 0;
    for (double e : errors[k]) s2 += e * e;
    const double rms = std::sqrt(s2 / trials), rep = median(sigmas[k]);
    std::printf("| %s | %.6g | %.3g | %.3g | %.3g | %.2f | %.2f |\n", std::string(model::kIntrinsicNames[k]).c_str(),
                config.intrinsics[k], rms, rep, crb.std[k], rms / rep, rep / crb.std[k]);
  }
  std::printf("\nPredicted angular error (median) %.3f arcsec; actual RMS projection difference to the truth after the\n"
              "best rotation, as an angle: median %.3f arcsec. Solve with covariance: median %.1f ms CPU.\n\n",
              median(predicted), median(actual_angle), 1000 * median(times));
}

void distance(int seeds) {
  const double distances[] = {2.5, 3.75, 5.0};
  std::printf("### Distance drift: 5 mm axial camera offset (t_RC = 0, 0, 5 mm), %d seeds\n\n", seeds);
  std::vector<std::vector<double>> paper_ax(3), paper_ay(3);
  std::vector<double> full_ax, full_ay, full_tz, full_tz_std, full_ax_std;
  for (int s = 0; s < seeds; ++s) {
    SimulationConfig config;
    config.points = points_at_distances({2.5, 3.75, 5.0});
    config.t_rc_mm = {0, 0, 5};
    config.seed = 900 + static_cast<uint64_t>(s);
    const Simulation sim = simulate(config);
    const ObservationSet all{"sim", sim.observations};
    SolveOptions full;
    full.model = ModelKind::full;
    for (int k = 0; k < 3; ++k) full.distances.push_back({config.points[static_cast<size_t>(k)].id, distances[k], 0.005});
    const auto fits = per_point_paper_fits(all, config.camera, full);
    for (size_t k = 0; k < 3; ++k) paper_ax[k].push_back(fits[k].intrinsics[model::ax]), paper_ay[k].push_back(fits[k].intrinsics[model::ay]);
    const CalibrationResult r = solve_rotary(all, config.camera, full);
    full_ax.push_back(r.intrinsics[model::ax]);
    full_ay.push_back(r.intrinsics[model::ay]);
    full_ax_std.push_back(r.std[model::ax]);
    full_tz.push_back(r.t_rc_mm->z());
    full_tz_std.push_back(r.t_rc_std_mm->z());
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  const double truth_ax = published_intrinsics()[model::ax];
  std::printf("| fit | ax | ay | ax - truth |\n| --- | ---: | ---: | ---: |\n");
  std::vector<double> means;
  for (size_t k = 0; k < 3; ++k) {
    means.push_back(mean(paper_ax[k]));
    std::printf("| paper model, %.2f m only | %.2f | %.2f | %+.2f |\n", distances[k], mean(paper_ax[k]), mean(paper_ay[k]),
                mean(paper_ax[k]) - truth_ax);
  }
  double m = (means[0] + means[1] + means[2]) / 3, var = 0;
  for (double x : means) var += (x - m) * (x - m) / 2;
  std::printf("| full model, all three (t_z %.3f +- %.3f mm) | %.2f | %.2f | %+.2f (reported sigma %.2f) |\n\n", mean(full_tz),
              mean(full_tz_std), mean(full_ax), mean(full_ay), mean(full_ax) - truth_ax, mean(full_ax_std));
  std::printf("Paper model: ax std across the three distances %.2f px (the method's Table 2: 2.00 px); full model bias %.3f px.\n\n",
              std::sqrt(var), mean(full_ax) - truth_ax);
}

void speed() {
  std::printf("### Solve time against observation count (paper model, published camera, median of repeats)\n\n");
  std::printf("Process CPU time (load average %.1f on 2 cores at the start).\n\n", load_average());
  std::printf("| positions | grid step [deg] | solve, no covariance [ms CPU] | solve + covariance [ms CPU] | ratio | LM iterations |\n");
  std::printf("| ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (double step : {2.0, 1.0, 0.5, 0.25, 0.125, 0.075}) {
    SimulationConfig config;
    config.psi = config.phi = AngleGrid{-12, 12, step};
    const Simulation sim = simulate(config);
    const ObservationSet set{"speed", sim.observations};
    const int repeats = sim.observations.size() > 20000 ? 3 : 11;
    std::vector<double> plain, with_cov;
    int iterations = 0;
    for (int r = 0; r < repeats; ++r) {
      SolveOptions options;
      options.compute_covariance = false;
      double t0 = cpu_seconds();
      iterations = solve_rotary(set, config.camera, options).solver.iterations;
      plain.push_back(cpu_seconds() - t0);
      options.compute_covariance = true;
      t0 = cpu_seconds();
      solve_rotary(set, config.camera, options);
      with_cov.push_back(cpu_seconds() - t0);
    }
    std::printf("| %zu | %.3g | %.1f | %.1f | %.2f | %d |\n", sim.observations.size(), step, 1000 * median(plain),
                1000 * median(with_cov), median(with_cov) / median(plain), iterations);
  }
  std::printf("\n(Every solve includes the b1 test pass and the final weighted pass, so the LM iteration count is the sum of three solves.)\n\n");
}

}  // namespace

int main(int argc, char** argv) {
  const std::string section = argc > 1 ? argv[1] : "all";
  const int trials = argc > 2 ? std::atoi(argv[2]) : 200;
  if (section == "accuracy" || section == "all") accuracy(trials);
  if (section == "distance" || section == "all") distance(std::max(1, trials / 20));
  if (section == "speed" || section == "all") speed();
  return 0;
}
