// libFuzzer target: the RESULT.json reader (host/calib/result.cpp, used by `goniocal report`
// and the exports). Any text either reads or is refused with Error(bad_input); what reads
// writes out and reads back to the same JSON.
#include <cstdint>

#include "calib/result.h"
#include "fuzz_support.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)fuzz::round_trip(data, size, "RESULT.json", calib::result_from_json, calib::result_to_json);
  return 0;
}
