#pragma once
/// @file
/// The exception type of safeform. See docs/conventions.md for when the library throws.

#include <stdexcept>

namespace safeform {

/// Thrown for invalid configuration or misuse of the API, with a message a user can act on.
/// Expected runtime outcomes (an infeasible QP, a missing measurement) are statuses, never an
/// Error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace safeform
