#include "debris/core/error.hpp"

namespace debris {

std::string describe(const std::vector<FieldError>& errors) {
  std::string text;
  for (const auto& e : errors) {
    if (!text.empty()) text += "; ";
    text += e.field.empty() ? e.reason : e.field + ": " + e.reason;
  }
  return text;
}

ScenarioError::ScenarioError(std::vector<FieldError> errors)
    : std::runtime_error(describe(errors)), errors_(std::move(errors)) {}

ScenarioError::ScenarioError(const std::string& field, const std::string& reason)
    : ScenarioError(std::vector<FieldError>{{field, reason}}) {}

}  // namespace debris
