// One reason a position must be taken again; after RunOptions::max_attempts it stops the run.
#pragma once

#include <string>

namespace goniocal::acquisition {

struct Retry {
  std::string cause;  // short key for run_stats.json
  std::string why;
  bool camera_suspect = false;  // the camera, not the rig, may be the cause
};

}  // namespace goniocal::acquisition
