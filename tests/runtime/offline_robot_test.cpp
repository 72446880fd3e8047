// runtime/offline_robot_test.cpp: the offline evaluation with the robot in the loop (eval compensation --on-robot):
// a generated bottle_table motion (a library of bottle_table only) replayed through the 1.5 s link, its references played by the whole-body
// controller on the MuJoCo robot, against the same replay measured on the references.
#include "prescient/runtime/offline_robot.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/eval/compensation.hpp"

namespace prescient::runtime {
namespace {

// right hand after the transition: compensated, delayed
std::array<double, 2> right_hand_after(const eval::CompensationReport& report) {
  for (const eval::CompensationRecord& r : report.records)
    if (r.signal == "right_hand" && !r.with_transition) return {r.compensated_error, r.delayed_error};
  return {-1.0, -1.0};
}

TEST(RobotInTheLoop, AddsTheRobotsTrackingToTheReferenceErrors) {
  const std::string base = std::string(PRESCIENT_DATA_DIR) + "/generated/multiple_tasks/";
  const std::vector<core::Motion> train = io::load_dataset(base + "train/robot/bottle_table");
  std::vector<core::Motion> test = io::load_dataset(base + "test/robot/bottle_table");
  ASSERT_GE(test.size(), 3u);
  test = {test[2]};  // bottle_table/3: recognised, compensated without a fallback
  ASSERT_EQ(test.front().id, "3");
  eval::CompensationOptions options;  // Table S2: 1.5 s round trip, sigma 0.1 s
  const std::array<double, 2> reference = right_hand_after(eval::evaluate_compensation(train, test, options));
  options.on_robot = robot_in_the_loop();
  const std::array<double, 2> robot = right_hand_after(eval::evaluate_compensation(train, test, options));
  std::printf("[ measured ] right hand after transition, references: %.2f / %.2f cm = %.2f; on the robot: "
              "%.2f / %.2f cm = %.2f\n",
              100 * reference[0], 100 * reference[1], reference[0] / reference[1], 100 * robot[0], 100 * robot[1],
              robot[0] / robot[1]);
  ASSERT_GT(reference[1], 0.0);
  ASSERT_GT(robot[1], 0.0);
  // the robot's own tracking (about 1 cm on these motions, `prescient sim --all`) adds to the compensated error
  EXPECT_GT(robot[0], reference[0]);
  EXPECT_LT(robot[0], reference[0] + 0.025);
  // the delayed error is large against the tracking: the robot changes it by little
  EXPECT_NEAR(robot[1] / reference[1], 1.0, 0.2);
  // and the compensation still pays on the robot
  EXPECT_LT(robot[0] / robot[1], 0.6);
}

}  // namespace
}  // namespace prescient::runtime
