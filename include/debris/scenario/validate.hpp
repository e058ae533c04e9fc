#pragma once
// Validation of a scenario: every problem, each naming the field path and the reason.
#include <vector>

#include "debris/core/error.hpp"
#include "debris/v1/scenario.pb.h"

namespace debris::scenario {

std::vector<FieldError> validate_scenario(const v1::Scenario& scenario);

// Throws ScenarioError when validate_scenario finds anything.
void require_valid(const v1::Scenario& scenario);

}  // namespace debris::scenario
