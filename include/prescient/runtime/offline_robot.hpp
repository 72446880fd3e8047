// runtime/offline_robot.hpp: the robot in the loop of the offline evaluation — `prescient eval compensation
// --on-robot` and the demo's offline figures play each replay's references through the whole-body controller and
// the MuJoCo robot through the robot's own tick (wbc/tick.hpp, the one `prescient robot` runs: the balance signals
// from the delayed command unless anticipate_balance, the supervisor's bounds and slew limits, no feed-forward), so
// that the offline errors are those of the robot the operator sees and compare with the live system's like for like.
#pragma once

#include <functional>

#include "prescient/eval/compensation.hpp"

namespace prescient::runtime {

// an eval::CompensationOptions::on_robot hook: replaces the log's compensated and delayed references by the
// simulated robot's signals under each (one fresh plant and controller per call: safe to call from several
// threads). Throws core::InputError when the log lacks a signal the controller needs (com_x, com_y, waist_z, hands).
std::function<void(eval::ReplayLog&)> robot_in_the_loop(bool anticipate_balance = false);

}  // namespace prescient::runtime
