#include "vision/spot_average.h"

#include <cmath>
#include <limits>

namespace goniocal::vision {

SpotAverage average_spots(std::span<const SpotResult> exposures) {
  SpotAverage a;
  double su = 0, sv = 0, suu = 0, svv = 0;
  for (const SpotResult& r : exposures) {
    if (!r.usable()) {
      ++a.rejected;
      a.rejected_flags |= r.flags;
      continue;
    }
    ++a.used;
    a.flags |= r.flags;
    su += r.u;
    sv += r.v;
    a.peak += r.peak;
    a.snr += r.snr;
    a.size += r.size;
  }
  if (a.used == 0) {
    a.u = a.v = std::numeric_limits<double>::quiet_NaN();
    a.flags = spot_none;
    return a;
  }
  const double n = a.used;
  a.u = su / n;
  a.v = sv / n;
  a.peak /= n;
  a.snr /= n;
  a.size /= n;
  for (const SpotResult& r : exposures) {
    if (!r.usable()) continue;
    suu += (r.u - a.u) * (r.u - a.u);  // two passes: no cancellation at large pixel coordinates
    svv += (r.v - a.v) * (r.v - a.v);
  }
  if (a.used > 1) {
    a.std_u = std::sqrt(suu / (n - 1));
    a.std_v = std::sqrt(svv / (n - 1));
    a.sem_u = a.std_u / std::sqrt(n);
    a.sem_v = a.std_v / std::sqrt(n);
  }
  return a;
}

}  // namespace goniocal::vision
