// Several exposures at one table position averaged into one observation; their scatter is kept
// as the observation's noise estimate. The run loop journals this (goniocal run with
// exposures_per_position > 1): peak, SNR and size are the means over the exposures, like the
// centre, not the first exposure's.
#pragma once

#include <cstdint>
#include <span>

#include "vision/spot.h"

namespace goniocal::vision {

struct SpotAverage {
  double u = 0.0, v = 0.0;          // mean centre of the usable exposures; NaN if none
  double std_u = 0.0, std_v = 0.0;  // sample standard deviation of one exposure (0 when n == 1)
  double sem_u = 0.0, sem_v = 0.0;  // standard error of the mean: std / sqrt(n)
  double peak = 0.0, snr = 0.0, size = 0.0;  // means
  int used = 0;                     // usable exposures averaged
  int rejected = 0;                 // exposures with flags, left out
  std::uint32_t flags = 0;          // spot_none if no exposure was usable, else the OR of the used
                                    // exposures' flags (only spot_fit_failed can be among them)
  std::uint32_t rejected_flags = 0; // OR of the rejected exposures' flags (why they were left out)
};

SpotAverage average_spots(std::span<const SpotResult> exposures);

}  // namespace goniocal::vision
