#pragma once
// From a valid scenario to a Simulation, with the defaults filled in.
#include <memory>
#include <string>

#include "debris/runtime/simulation.hpp"
#include "debris/shallow/config.hpp"
#include "debris/v1/scenario.pb.h"

namespace debris::scenario {

// The terrain surface of a shallow model (throws ScenarioError for a bad raster).
std::shared_ptr<const terrain::Surface> build_surface(const v1::Terrain& terrain);

// The solver configuration with every default applied (angles in radians).
shallow::Config shallow_config(const v1::ShallowModel& model);

// Validates, then builds; throws ScenarioError.
std::unique_ptr<runtime::Simulation> build_simulation(const v1::Scenario& scenario);

// "shallow/finite_volume 432 x 72 cells" without building the state.
std::string describe_scenario(const v1::Scenario& scenario);

}  // namespace debris::scenario
