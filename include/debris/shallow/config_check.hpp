#pragma once
// Checks of a shallow::Config that both discretisations need.
#include <string>

#include "debris/shallow/config.hpp"

namespace debris::shallow {

// Throws std::invalid_argument("<solver>: <what>") for a missing surface or initial depth, an
// empty rectangle, and dry depth, CFL, beta, gravity or friction angles out of range.
void check_common(const Config& c, const std::string& solver);

}  // namespace debris::shallow
