#pragma once
// Errors that reach the user: every message names the file, line or element that is wrong.
#include <stdexcept>
#include <string>

namespace graft {

// Bad input (a broken file, a selection out of range, labels that do not match the mesh).
// The front doors turn it into one `error: ...` line and exit code 1.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace graft
