#pragma once
// Errors that name what is wrong: a field path and the reason.
#include <stdexcept>
#include <string>
#include <vector>

namespace debris {

struct FieldError {
  std::string field;   // e.g. "shallow.material.bed_friction_deg"
  std::string reason;  // e.g. "must be in (0, 90)"
};

// "field: reason; field: reason" (or just the reasons where a field is empty).
std::string describe(const std::vector<FieldError>& errors);

// A scenario that cannot be run; carries every problem found.
class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(std::vector<FieldError> errors);
  ScenarioError(const std::string& field, const std::string& reason);
  const std::vector<FieldError>& errors() const { return errors_; }

 private:
  std::vector<FieldError> errors_;
};

}  // namespace debris
