// The angle units goniocal converts between, defined once: degrees in files and on the command
// line, radians inside the model, arcseconds in reported errors.
#pragma once

#include <cmath>

namespace goniocal::model {

inline constexpr double kDegToRad = M_PI / 180.0;
inline constexpr double kRadToDeg = 180.0 / M_PI;
inline constexpr double kArcsecPerDeg = 3600.0;
inline constexpr double kRadToArcsec = 180.0 / M_PI * 3600.0;

}  // namespace goniocal::model
