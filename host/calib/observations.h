// Rotary-table observations: the CSV every tool exchanges (`point,psi_deg,phi_deg,u,v`, an optional
// integer `mount` column (default 0: the camera's mount, issue 15), extra columns ignored, '#' comments and blank lines allowed) and the checks that refuse bad input
// with the file, row and field named.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "calib/result.h"

namespace goniocal::calib {

struct Observation {
  std::string point;      // reference-point id
  double psi_deg = 0;     // outer axis, as latched by the encoder
  double phi_deg = 0;     // inner axis
  double u = 0, v = 0;    // spot centroid, pixels (centre of the top-left pixel = 0,0)
  int mount = 0;          // the camera's mount (each has its own R_RC); point ids are shared
  size_t line = 0;        // 1-based line in the source file, for messages
};

struct ObservationSet {
  std::string source;  // file name, for messages
  std::vector<Observation> observations;
};

// Largest |angle| accepted: beyond it the camera could not see a point in front of the table.
inline constexpr double kMaxSaneAngleDeg = 90.0;

// Parses CSV text; `source` names it in errors. Throws Error(bad_input) naming row and field for
// missing columns, unparsable / NaN / infinite numbers, insane angles, empty ids, duplicated rows,
// a mount that is not an integer in 0..9999.
ObservationSet parse_observations_csv(std::string_view text, const std::string& source);
// Reads a CSV file, or `observations.csv` inside a run directory.
ObservationSet read_observations(const std::filesystem::path& path);
// Writes the `mount` column (first) only when some observation is not on mount 0.
std::string observations_to_csv(const std::vector<Observation>& observations);
// The distinct mounts, ascending.
std::vector<int> mounts_of(const std::vector<Observation>& observations);

// Checks that need the camera and the model: spots inside the image (bad_input), enough
// observations for `n_parameters` and not all on a line (solve_failed).
void check_observations_fit_camera(const ObservationSet& set, const CameraSpec& camera);
void check_observations_determine_model(const ObservationSet& set, size_t n_parameters);

}  // namespace goniocal::calib
