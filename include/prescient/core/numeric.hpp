// core/numeric.hpp: numeric constants shared by the modules.
#pragma once

#include <limits>

namespace prescient::core {

// "no value": a tick without a sample, a statistic of nothing, a cell left empty
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace prescient::core
