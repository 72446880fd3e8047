// sim/sim_test_util.hpp: where the sim tests find the shipped robot model.
#pragma once

#include <string>

namespace prescient::sim::testing {

inline const std::string kRobotDir = std::string(PRESCIENT_SOURCE_DIR) + "/data/robot";
inline const std::string kModelPath = kRobotDir + "/icub_like.xml";  // the MJCF of the iCub-like robot

}  // namespace prescient::sim::testing
