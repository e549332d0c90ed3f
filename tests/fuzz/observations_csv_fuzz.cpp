// libFuzzer target: the observations CSV reader (host/calib/observations.cpp). Any text either
// parses or is refused with Error(bad_input); what parses is sane, and writing it out and
// reading it back gives the same observations.
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <tuple>

#include "calib/observations.h"
#include "fuzz_support.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  calib::ObservationSet set;
  if (!fuzz::accepts([&] { set = calib::parse_observations_csv(text, "fuzz.csv"); })) return 0;
  if (set.observations.empty()) fuzz::fail("accepted a file without observations");
  for (const auto& o : set.observations) {
    if (o.point.empty()) fuzz::fail("empty point id accepted");
    if (!std::isfinite(o.u) || !std::isfinite(o.v)) fuzz::fail("non-finite spot accepted");
    if (!(std::abs(o.psi_deg) <= calib::kMaxSaneAngleDeg) || !(std::abs(o.phi_deg) <= calib::kMaxSaneAngleDeg))
      fuzz::fail("insane angle accepted");
    if (o.line == 0) fuzz::fail("observation without its line number");
  }
  // What we write, we read back (as the solver's tools exchange it), unless two rows differ by
  // less than the 1e-9 degrees the writer keeps: they then read back as duplicates, rightly.
  std::set<std::tuple<std::string, double, double>> rounded;
  for (const auto& o : set.observations) {
    auto round9 = [](double x) { return std::round(x * 1e9) / 1e9 + 0.0; };  // + 0.0: -0 is 0
    if (!rounded.emplace(o.point, round9(o.psi_deg), round9(o.phi_deg)).second) return 0;
  }
  const std::string again = calib::observations_to_csv(set.observations);
  calib::ObservationSet back;
  std::string why;
  if (!fuzz::accepts([&] { back = calib::parse_observations_csv(again, "again.csv"); }, ErrorKind::bad_input, &why))
    fuzz::fail("observations_to_csv wrote a file the reader refuses: " + why);
  if (back.observations.size() != set.observations.size()) fuzz::fail("round trip changed the row count");
  for (size_t i = 0; i < set.observations.size(); ++i) {
    const auto& a = set.observations[i];
    const auto& b = back.observations[i];
    auto close = [](double x, double y, double tol) { return std::abs(x - y) <= tol * (1 + std::abs(x)); };
    if (a.point != b.point || !close(a.psi_deg, b.psi_deg, 1e-9) || !close(a.phi_deg, b.phi_deg, 1e-9) ||
        !close(a.u, b.u, 1e-6) || !close(a.v, b.v, 1e-6))
      fuzz::fail("round trip changed row " + std::to_string(i));
  }
  return 0;
}
