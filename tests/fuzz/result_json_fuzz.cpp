// libFuzzer target: the RESULT.json reader (host/calib/result.cpp, used by `goniocal report`
// and the exports). Any text either reads or is refused with Error(bad_input); what reads
// writes out and reads back to the same JSON.
#include <cstdint>
#include <string>

#include "calib/result.h"
#include "fuzz_support.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  calib::CalibrationResult result;
  if (!fuzz::accepts([&] { result = calib::result_from_json(text, "fuzz-RESULT.json"); })) return 0;
  const std::string json = calib::result_to_json(result);
  calib::CalibrationResult back;
  std::string why;
  if (!fuzz::accepts([&] { back = calib::result_from_json(json, "again.json"); }, ErrorKind::bad_input, &why))
    fuzz::fail("result_to_json wrote a RESULT.json the reader refuses: " + why + "\n" + json);
  if (calib::result_to_json(back) != json) fuzz::fail("RESULT.json round trip changed it:\n" + json);
  return 0;
}
