// goniocal-run-check RUN_DIR TRUTH.json: checks a finished emulated run (see run_check.h) and
// prints the result as JSON. Exit 0 when every position is there once and every spot matches
// the truth, 1 when not, 3 for an unreadable run directory or truth.
#include <cstdio>
#include <exception>

#include "io/error.h"
#include "run_check.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: goniocal-run-check RUN_DIR TRUTH.json\n");
    return 2;
  }
  try {
    const goniocal::fault::RunCheck check = goniocal::fault::check_run(argv[1], argv[2]);
    std::printf("%s\n", goniocal::fault::to_json(check).c_str());
    return check.ok() ? 0 : 1;
  } catch (const goniocal::Error& e) {
    std::fprintf(stderr, "goniocal-run-check: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goniocal-run-check: %s\n", e.what());
    return 3;
  }
}
