// libFuzzer target: the plan parser (host/acquisition/plan.cpp). Any text either parses or is
// refused with Error(bad_input); an accepted plan survives plan_to_json -> parse_plan unchanged
// and expands to the positions its grid promises.
#include <cstdint>

#include "acquisition/plan.h"
#include "fuzz_support.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parsed = fuzz::round_trip(data, size, "plan.json", acquisition::parse_plan, acquisition::plan_to_json);
  if (!parsed) return 0;
  const acquisition::Plan& plan = *parsed;
  const size_t psi = plan.psi.values().size(), phi = plan.phi.values().size();
  if (psi == 0 || phi == 0 || psi > 10000 || phi > 10000) fuzz::fail("an axis range with no or too many values");
  const size_t grid = psi * phi * plan.passes.size();
  if (grid <= 100000) {  // the expansion itself, when it is small enough to run often
    const auto list = acquisition::positions(plan);
    size_t grid_positions = 0;
    for (size_t i = 0; i < list.size(); ++i) {
      if (list[i].index != static_cast<int>(i)) fuzz::fail("positions are not numbered in order");
      if (list[i].kind == acquisition::PositionKind::grid) ++grid_positions;
    }
    if (grid_positions != grid) fuzz::fail("positions() lost or added grid positions");
  }
  return 0;
}
