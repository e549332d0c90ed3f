// `goniocal solve | simulate | report | compare`: the rotary-table calibration front end (issue 4).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>

#include "acquisition/plan.h"
#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "calib/validation.h"
#include "calib/writer.h"
#include "cli/commands.h"
#include "cli/style.h"
#include "io/atomic_file.h"
#include "io/progress.h"
#include "io/verbosity.h"
#include "io/error.h"
#include "report/report.h"

namespace goniocal::cli {
namespace {

calib::CameraSpec parse_camera(const std::string& size, double pitch_um, double focal_mm) {
  calib::CameraSpec camera;
  char x = 0;
  std::istringstream in(size);
  if (!(in >> camera.width >> x >> camera.height) || x != 'x' || !in.eof() || camera.width <= 0 || camera.height <= 0)
    throw Error(ErrorKind::usage, "--image-size '" + size + "': expected WxH, e.g. 2048x2048");
  if (!(pitch_um > 0) || !(focal_mm > 0)) throw Error(ErrorKind::usage, "--pixel-pitch-um and --focal-mm must be positive");
  camera.pixel_pitch_um = pitch_um;
  camera.focal_mm = focal_mm;
  return camera;
}

std::vector<double> parse_numbers(const std::string& text, char separator, size_t count, const std::string& option) {
  std::vector<double> values;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, separator)) {
    try {
      size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::logic_error&) {
      throw Error(ErrorKind::usage, option + " '" + text + "': '" + item + "' is not a number");
    }
  }
  if (values.size() != count) throw Error(ErrorKind::usage, option + " '" + text + "': expected " + std::to_string(count) + " numbers");
  return values;
}

calib::AngleGrid parse_grid(const std::string& text, const std::string& option) {
  const auto v = parse_numbers(text, ':', 3, option);
  const calib::AngleGrid grid{v[0], v[1], v[2]};
  if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]) || !(v[2] > 0) || v[1] < v[0] ||
      std::abs(v[0]) > 90 || std::abs(v[1]) > 90)
    throw Error(ErrorKind::usage, option + " '" + text + "': need MIN <= MAX within +-90 degrees and STEP > 0");
  return grid;
}

void print_summary(const calib::CalibrationResult& r) {
  std::printf("model %s: %zu observations, %zu rejected, RMS u %.4f v %.4f px (%.2f arcsec)\n", r.model.c_str(),
              r.n_observations, r.n_rejected, r.rms_u_px, r.rms_v_px, r.angular_rms_arcsec);
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const auto k = static_cast<size_t>(i);
    if (std::isfinite(r.std[k]))
      std::printf("  %-3s %16.9g  +- %.3g\n", std::string(model::kIntrinsicNames[k]).c_str(), r.intrinsics[k], r.std[k]);
    else
      std::printf("  %-3s %16.9g  (held)\n", std::string(model::kIntrinsicNames[k]).c_str(), r.intrinsics[k]);
  }
  if (r.t_rc_mm) std::printf("  t_RC [mm] %.3f %.3f %.3f\n", r.t_rc_mm->x(), r.t_rc_mm->y(), r.t_rc_mm->z());
  if (r.n_mounts > 1) std::printf("  mounts %d\n", r.n_mounts);
  if (r.table.nonorthogonality_estimated)
    std::printf("  table non-orthogonality %.3f +- %.3g arcsec\n", r.table.errors.nonorthogonality_rad * model::kRadToArcsec,
                r.table.nonorthogonality_std_arcsec);
  if (r.table.encoder_scale_estimated)
    std::printf("  psi encoder scale (relative to phi) %.3f +- %.3g ppm\n", r.table.errors.psi.scale * 1e6,
                r.table.encoder_scale_psi_std_ppm);
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
}

constexpr const char* kWhatToCheckRotary =
    "the observations' column order (point,psi_deg,phi_deg,u,v: psi is the outer axis), that angles are degrees and "
    "spots pixels, --image-size, --pixel-pitch-um and --focal-mm, and the plan the data came from";

void add_solve(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("solve", "Calibrate from rotary-table observations (CSV or run directory)");
  struct Args {
    std::string input, output, size, model = "paper", export_opencv, export_mrcal, table_errors = "auto";
    double pitch = 0, focal = 0;
    std::vector<std::string> distances;
    bool robust = false, cross_validate = false, json = false, hold_b1 = false, keep_failed = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("observations", args->input, "observations CSV (point,psi_deg,phi_deg,u,v) or a run directory")->required();
  cmd->add_option("-o,--output", args->output, "RESULT.json to write")->required();
  // A run directory's plan.json gives the camera and the distances; these flags override it.
  auto* size = cmd->add_option("--image-size", args->size, "WxH in pixels; a run directory's plan.json gives it when not set");
  auto* pitch = cmd->add_option("--pixel-pitch-um", args->pitch, "pixel pitch in micrometres; the plan's when not set")->check(positive());
  auto* focal = cmd->add_option("--focal-mm", args->focal, "nominal lens focal length in mm, the initial value; the plan's when not set")
                    ->check(positive());
  cmd->add_option("--distance", args->distances,
                  "ID=METRES[+-SIGMA]: measured distance of a reference point; the plan's passes when not set");
  auto* model_option = cmd->add_option("--model", args->model,
                                "paper (t_RC = 0, unit directions) or full (distances, t_RC); full when not set for a run "
                                "directory whose plan has two or more distances, else paper")
                    ->check(CLI::IsMember({"paper", "full"}));
  cmd->add_flag("--robust", args->robust, "reject outliers (Cauchy pass, then iterative k-sigma)");
  cmd->add_option("--table-errors", args->table_errors,
                  "table errors to estimate: auto (what the data separate), none, or a list of nonorthogonality, "
                  "encoder-scale (refused when the mounts cannot separate them)")
      ->capture_default_str();
  cmd->add_flag("--hold-b1", args->hold_b1, "hold b1 at 0 without testing whether the data separate it from ax");
  cmd->add_flag("--cross-validate", args->cross_validate, "add the four-interleaved-subset table and held-out check");
  cmd->add_flag("--keep-failed", args->keep_failed,
                "write RESULT.json (marked failed, no exports) even when the calibration fails its checks (exit 8)");
  cmd->add_option("--export-opencv", args->export_opencv, "also write an OpenCV FileStorage YAML");
  cmd->add_option("--export-mrcal", args->export_mrcal, "also write a mrcal .cameramodel");
  cmd->add_flag("--json", args->json, "print RESULT.json to stdout instead of a summary");
  examples(cmd, {"goniocal solve night1 -o night1/RESULT.json --export-opencv camera.yaml",
                 "goniocal solve obs.csv --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 -o RESULT.json",
                 "goniocal solve obs.csv --image-size 2048x2048 --pixel-pitch-um 5.5 --focal-mm 25 --model full "
                 "--distance near=2.5 --distance far=5 -o RESULT.json"});
  cmd->callback([args, size, pitch, focal, model_option, &exit_code] {
    refuse_stdout(args->output, "-o", "solve writes RESULT.json with its exports beside it (--json prints it too)");
    const std::filesystem::path plan_file = std::filesystem::path(args->input) / "plan.json";
    std::optional<acquisition::Plan> plan;
    if (std::filesystem::is_directory(args->input) && std::filesystem::exists(plan_file))
      plan = acquisition::load_plan(plan_file.string());
    auto needed = [&](const char* flag) {
      return Error(ErrorKind::usage, std::string(flag) + " is required (or a run directory whose plan.json gives it)");
    };
    if (!plan && size->count() == 0) throw needed("--image-size");
    if (!plan && pitch->count() == 0) throw needed("--pixel-pitch-um");
    if (!plan && focal->count() == 0) throw needed("--focal-mm");
    if (plan && size->count() == 0) args->size = std::to_string(plan->image_width) + "x" + std::to_string(plan->image_height);
    if (plan && pitch->count() == 0) args->pitch = plan->pixel_pitch_um;
    if (plan && focal->count() == 0) args->focal = plan->focal_mm;
    const calib::CameraSpec camera = parse_camera(args->size, args->pitch, args->focal);
    calib::SolveOptions options;
    for (const auto& d : args->distances) options.distances.push_back(calib::parse_distance_prior(d));
    std::set<double> plan_distances;
    for (const auto& p : plan ? plan->passes : std::vector<acquisition::Pass>{}) plan_distances.insert(p.distance_m);
    const bool full = model_option->count() > 0 ? args->model == "full" : plan_distances.size() >= 2;
    options.model = full ? calib::ModelKind::full : calib::ModelKind::paper;
    if (full && plan && args->distances.empty()) {
      for (const auto& p : plan->passes) options.distances.push_back({p.point_id, p.distance_m, std::max(p.distance_sigma_m, 1e-6)});
    }
    options.robust = args->robust;
    options.allow_b1 = !args->hold_b1;
    options.table_errors = calib::parse_table_errors(args->table_errors);
    const calib::ObservationSet set = calib::read_observations(args->input);
    calib::CalibrationResult result = calib::solve_rotary(set, camera, options);
    if (args->cross_validate) result.cross_validation = calib::cross_validate(set, camera, options);
    result.per_point_fits = calib::per_point_paper_fits(set, camera, options);
    calib::add_input(result, "observations", set.source);
    if (plan) calib::add_input(result, "plan", plan_file);
    calib::CalibrationOutputs outputs{args->output, args->export_opencv, args->export_mrcal, {}};
    outputs.keep_failed = args->keep_failed;
    outputs.what_to_check = kWhatToCheckRotary;
    calib::write_calibration(result, outputs);
    if (args->json) std::cout << calib::result_to_json(result);
    else print_summary(result);
    exit_code = 0;
  });
}

void add_simulate(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("simulate", "Write simulated rotary-table observations and their ground truth");
  struct Args {
    std::string output, truth, size = "2048x2048", intrinsics, grid, psi_grid, phi_grid, t_rc = "0,0,0",
                                   rotation = "0.2,-0.3,0.1";
    double pitch = 5.5, focal = 25, noise = 0.06, encoder_noise = 0, nonorthogonality = 0, wobble = 0, wobble_phase = 0,
           axis_offset = 0;
    std::string mounts = "0", encoder_scale = "0,0", eccentricity = "0,0", eccentricity_phase = "0,0",
                eccentricity2 = "0,0", eccentricity2_phase = "0,0";
    std::vector<std::string> distances;
    int outliers = 0;
    uint64_t seed = 1;
    size_t max_observations = 4'000'000;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("-o,--output", args->output, "observations CSV to write (-: stdout)")->required();
  cmd->add_option("--truth", args->truth, "ground truth (RESULT.json form, model \"truth\") to write");
  cmd->add_option("--image-size", args->size, "WxH")->capture_default_str();
  cmd->add_option("--pixel-pitch-um", args->pitch, "pixel pitch in micrometres")->capture_default_str()->check(positive());
  cmd->add_option("--focal-mm", args->focal, "lens focal length in mm")->capture_default_str()->check(positive());
  cmd->add_option("--intrinsics", args->intrinsics, "overrides of the published camera, e.g. ax=4500,k1=-0.2");
  shown_default(cmd->add_option("--grid", args->grid, "MIN:MAX:STEP degrees for both axes"), "-12:12:1");
  cmd->add_option("--psi-grid", args->psi_grid, "MIN:MAX:STEP for the outer axis");
  cmd->add_option("--phi-grid", args->phi_grid, "MIN:MAX:STEP for the inner axis");
  cmd->add_option("--noise-px", args->noise, "centroid noise per coordinate")->capture_default_str()->check(non_negative());
  cmd->add_option("--encoder-noise-arcsec", args->encoder_noise, "angle noise per axis")
      ->capture_default_str()
      ->check(non_negative());
  cmd->add_option("--t-rc-mm", args->t_rc, "camera centre offset x,y,z in mm")->capture_default_str();
  cmd->add_option("--rotation-deg", args->rotation, "R_RC as rotations about x,y,z in degrees")->capture_default_str();
  shown_default(cmd->add_option("--distance", args->distances, "ID=METRES: a reference point (repeat)"), "L1=3.75");
  cmd->add_option("--outliers", args->outliers, "observations displaced by 3-10 px")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", args->seed, "random seed")->capture_default_str();
  cmd->add_option("--mounts", args->mounts, "the camera's mounts: their rolls about the optical axis in degrees, e.g. 0,90")
      ->capture_default_str();
  cmd->add_option("--nonorthogonality-arcsec", args->nonorthogonality, "table: psi axis tilted toward +y")->capture_default_str();
  cmd->add_option("--encoder-scale-ppm", args->encoder_scale, "table: encoder scale errors psi,phi")->capture_default_str();
  cmd->add_option("--eccentricity-arcsec", args->eccentricity, "table: 1x encoder errors psi,phi")->capture_default_str();
  cmd->add_option("--eccentricity-phase-deg", args->eccentricity_phase, "their phases psi,phi")->capture_default_str();
  cmd->add_option("--eccentricity2-arcsec", args->eccentricity2, "table: 2x encoder errors psi,phi")->capture_default_str();
  cmd->add_option("--eccentricity2-phase-deg", args->eccentricity2_phase, "their phases psi,phi")->capture_default_str();
  cmd->add_option("--wobble-arcsec", args->wobble, "table: inner-axis tilt turning with phi")->capture_default_str();
  cmd->add_option("--wobble-phase-deg", args->wobble_phase, "its phase")->capture_default_str();
  cmd->add_option("--axis-offset-mm", args->axis_offset, "table: the axes miss each other by this")->capture_default_str();
  cmd->add_option("--max-observations", args->max_observations, "refuse a simulation larger than this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  examples(cmd, {"goniocal simulate -o obs.csv --truth truth.json",
                 "goniocal simulate -o obs.csv --grid -20:20:0.5 --noise-px 0.1 --distance near=2.5 --distance far=5",
                 "goniocal simulate -o - --grid -3:3:3 | head",
                 "goniocal simulate -o both.csv --grid -12:12:2 --mounts 0,90 --nonorthogonality-arcsec 10"});
  cmd->callback([args, &exit_code] {
    calib::SimulationConfig config;
    config.camera = parse_camera(args->size, args->pitch, args->focal);
    if (args->size != "2048x2048" || args->pitch != 5.5 || args->focal != 25) {
      // Another camera: start from its nominal model with the published distortion.
      const auto nominal = model::nominal_intrinsics(config.camera.width, config.camera.height, args->pitch, args->focal);
      for (int p : {model::ax, model::ay, model::u0, model::v0}) config.intrinsics[static_cast<size_t>(p)] = nominal[static_cast<size_t>(p)];
    }
    std::istringstream overrides(args->intrinsics);
    std::string item;
    while (std::getline(overrides, item, ',')) {
      const auto eq = item.find('=');
      const auto index = model::intrinsic_index(item.substr(0, eq == std::string::npos ? 0 : eq));
      if (!index) throw Error(ErrorKind::usage, "--intrinsics: '" + item + "' is not NAME=VALUE with NAME one of ax ay u0 v0 k1 k2 k3 p1 p2 b1 b2");
      config.intrinsics[static_cast<size_t>(*index)] = parse_numbers(item.substr(eq + 1), ',', 1, "--intrinsics")[0];
    }
    if (!args->grid.empty()) config.psi = config.phi = parse_grid(args->grid, "--grid");
    if (!args->psi_grid.empty()) config.psi = parse_grid(args->psi_grid, "--psi-grid");
    if (!args->phi_grid.empty()) config.phi = parse_grid(args->phi_grid, "--phi-grid");
    const auto t = parse_numbers(args->t_rc, ',', 3, "--t-rc-mm");
    config.t_rc_mm = {t[0], t[1], t[2]};
    const auto rot = parse_numbers(args->rotation, ',', 3, "--rotation-deg");
    config.rotation_deg = {rot[0], rot[1], rot[2]};
    if (!args->distances.empty()) {
      std::vector<double> metres;
      std::vector<std::string> ids;
      for (const auto& d : args->distances) {
        const auto prior = calib::parse_distance_prior(d);
        metres.push_back(prior.metres), ids.push_back(prior.point);
      }
      config.points = calib::points_at_distances(metres);
      for (size_t k = 0; k < ids.size(); ++k) config.points[k].id = ids[k];
    }
    config.noise_px = args->noise;
    config.encoder_noise_arcsec = args->encoder_noise;
    config.outliers = args->outliers;
    config.seed = args->seed;
    config.mount_roll_deg.clear();
    {
      std::istringstream rolls(args->mounts);
      std::string roll;
      while (std::getline(rolls, roll, ',')) config.mount_roll_deg.push_back(parse_numbers(roll, ',', 1, "--mounts")[0]);
      if (config.mount_roll_deg.empty()) throw Error(ErrorKind::usage, "--mounts: at least one roll in degrees");
    }
    constexpr double kArcsec = 1.0 / model::kRadToArcsec, kDeg = model::kDegToRad;
    model::TableErrors& table = config.table;
    table.nonorthogonality_rad = args->nonorthogonality * kArcsec;
    auto pair = [](const std::string& text, const char* option) { return parse_numbers(text, ',', 2, option); };
    const auto scale = pair(args->encoder_scale, "--encoder-scale-ppm"), ecc = pair(args->eccentricity, "--eccentricity-arcsec"),
               ecc_phase = pair(args->eccentricity_phase, "--eccentricity-phase-deg"),
               ecc2 = pair(args->eccentricity2, "--eccentricity2-arcsec"),
               ecc2_phase = pair(args->eccentricity2_phase, "--eccentricity2-phase-deg");
    model::EncoderErrors* axes[2] = {&table.psi, &table.phi};
    for (size_t k = 0; k < 2; ++k) {
      *axes[k] = {scale[k] * 1e-6, ecc[k] * kArcsec, ecc_phase[k] * kDeg, ecc2[k] * kArcsec, ecc2_phase[k] * kDeg};
    }
    table.wobble_rad = args->wobble * kArcsec;
    table.wobble_phase_rad = args->wobble_phase * kDeg;
    table.axis_offset_m = args->axis_offset / 1000.0;
    // How big before making it: a fine grid is billions of rows, hours and gigabytes.
    const double positions = static_cast<double>(config.psi.count()) * static_cast<double>(config.phi.count()) *
                             static_cast<double>(config.points.size()) * static_cast<double>(config.mount_roll_deg.size());
    if (positions > static_cast<double>(args->max_observations)) {
      char text[200];
      std::snprintf(text, sizeof text, "the grid makes %.3g observations, more than --max-observations %zu",
                    positions, args->max_observations);
      throw Error(ErrorKind::usage, std::string(text) + " (a CSV of ~" + std::to_string(static_cast<long long>(positions * 40 / 1e6)) +
                                        " MB): use a coarser --grid/--psi-grid/--phi-grid or raise the limit");
    }
    std::unique_ptr<io::Progress> bar;
    constexpr double kShowProgressFrom = 200'000;
    if (positions >= kShowProgressFrom) {
      io::info("simulating %.0f positions", positions);
      config.progress = [&bar](size_t done, size_t total) {
        if (!bar) bar = std::make_unique<io::Progress>("simulate", total, "positions");
        bar->update(done);
      };
    }
    const calib::Simulation sim = calib::simulate(config);
    bar.reset();
    write_output(args->output, calib::observations_to_csv(sim.observations));
    if (!args->truth.empty()) {
      calib::CalibrationResult truth = sim.truth;
      calib::stamp_provenance(truth);
      calib::write_result_json(args->truth, truth);
    }
    // The summary is a note beside the data: on stderr when the data go to stdout.
    if (is_stdout(args->output))
      io::info("%zu observations written to stdout (%zu spots outside the image dropped)", sim.observations.size(),
               sim.n_outside_image);
    else
      std::printf("%zu observations written to %s (%zu spots outside the image dropped)\n", sim.observations.size(),
                  args->output.c_str(), sim.n_outside_image);
    exit_code = 0;
  });
}

void add_report(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("report", "Write PNG plots and a Markdown summary of a RESULT.json");
  auto input = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  auto old_output = std::make_shared<std::string>();
  cmd->add_option("result", *input, "RESULT.json")->required();
  shown_default(cmd->add_option("-d,--dir", *output, "directory for the plots and report.md"), "RESULT_report");
  // -o names an output file everywhere else; a report is a directory.
  cmd->add_option("-o,--output", *old_output)->group("");
  examples(cmd, {"goniocal report RESULT.json                    # RESULT_report/report.md and the plots",
                 "goniocal report night1/RESULT.json --dir night1/report"});
  cmd->callback([input, output, old_output, &exit_code] {
    if (!old_output->empty())
      throw Error(ErrorKind::usage, "-o " + *old_output + ": a report is a directory of plots and report.md: use --dir " + *old_output);
    const calib::CalibrationResult r = calib::read_result_json(*input);
    std::filesystem::path dir = output->empty() ? std::filesystem::path(*input).replace_extension("").string() + "_report" : *output;
    const report::ReportFiles files = report::write_report(r, dir);
    std::printf("%s (%zu plots)\n", files.summary.c_str(), files.plots.size());
    exit_code = 0;
  });
}

void add_compare(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("compare", "Compare two calibrations by their projections after the best rotation");
  auto a = std::make_shared<std::string>(), b = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false), rescale = std::make_shared<bool>(false);
  cmd->add_option("a", *a, "RESULT.json (its field is sampled)")->required();
  cmd->add_option("b", *b, "RESULT.json")->required();
  cmd->add_flag("--rescale", *rescale, "compare calibrations of different image sizes, b scaled to a's (binning, resizing)");
  cmd->add_flag("--json", *json, "print JSON");
  examples(cmd, {"goniocal compare night1/RESULT.json night2/RESULT.json",
                 "goniocal compare RESULT.json truth.json --json",
                 "goniocal compare binned.json full.json --rescale"});
  cmd->callback([a, b, json, rescale, &exit_code] {
    const calib::CalibrationResult ra = calib::read_result_json(*a);
    calib::CalibrationResult rb = calib::read_result_json(*b);
    const auto size = [](const calib::CalibrationResult& r) {
      return std::to_string(r.camera.width) + "x" + std::to_string(r.camera.height);
    };
    if (ra.camera.width != rb.camera.width || ra.camera.height != rb.camera.height) {
      if (!*rescale)
        throw Error(ErrorKind::bad_input, *a + " is a calibration of a " + size(ra) + " image, " + *b + " of a " + size(rb) +
                                              " image: their pixels are not comparable (--rescale compares them scaled "
                                              "to the same size, for a binned or resized sensor)");
      rb = calib::rescaled(rb, ra.camera.width, ra.camera.height);
    }
    const auto c = calib::compare_by_projection(ra, rb);
    if (*json)
      std::printf("{\"n_samples\": %zu, \"rms_px\": %.6g, \"max_px\": %.6g, \"rotation_arcsec\": %.6g}\n", c.n_samples,
                  c.rms_px, c.max_px, c.rotation_arcsec);
    else
      std::printf("projection difference over %zu samples: RMS %.4f px, max %.4f px (after a rotation of %.1f arcsec)\n",
                  c.n_samples, c.rms_px, c.max_px, c.rotation_arcsec);
    exit_code = 0;
  });
}

}  // namespace

void add_solve_commands(CLI::App& app, int& exit_code) {
  add_solve(app, exit_code);
  add_simulate(app, exit_code);
  add_report(app, exit_code);
  add_compare(app, exit_code);
}

}  // namespace goniocal::cli
