// The one error type the host library throws. Its kind decides the CLI's exit code;
// its message says what went wrong and where (file, row, field, port).
#pragma once

#include <stdexcept>
#include <string>

namespace goniocal {

enum class ErrorKind {
  usage = 2,            // bad command-line arguments
  bad_input = 3,        // a malformed file, row, field, image or value
  device = 4,           // a port, camera or device that is missing, busy or vanished
  communication = 5,    // timeouts, garbage or a broken link to the rig
  incompatible = 6,     // a peer of another protocol version, MCU or board
  rig_fault = 7,        // the rig reported a fault that needs a person
  solve_failed = 8,     // the data cannot determine the model (degenerate, no convergence)
  io = 9,               // a file could not be written
  internal = 10,        // a bug: an invariant did not hold
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const { return static_cast<int>(kind_); }

 private:
  ErrorKind kind_;
};

}  // namespace goniocal
