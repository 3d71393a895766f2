#pragma once
/// @file
/// The exception type of safeform. See docs/conventions.md for when the library throws.

#include <stdexcept>
#include <string>
#include <string_view>

namespace safeform {

/// Thrown for invalid configuration or misuse of the API, with a message a user can act on.
/// Expected runtime outcomes (an infeasible QP, a missing measurement) are statuses, never an
/// Error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameter validation: throws Error("<owner> parameter <field> must be <rule>") unless `ok`,
/// e.g. require_parameter(gain > 0.0, "composed", "robot_gain", "> 0").
inline void require_parameter(bool ok, std::string_view owner, std::string_view field,
                              std::string_view rule) {
  if (!ok) {
    throw Error(std::string(owner) + " parameter " + std::string(field) + " must be " +
                std::string(rule));
  }
}

}  // namespace safeform
