// wbc/controller_test.cpp: the whole-body controller on the MuJoCo plant: holding home, a hand step, bad references.
#include "prescient/wbc/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "prescient/sim/plant.hpp"
#include "counting_allocator.hpp"
#include "prescient/wbc/simulate.hpp"
#include "wbc/wbc_test_util.hpp"

namespace prescient::wbc {
namespace {

constexpr int kStepsPerTick = 10;  // 1 kHz physics, 100 Hz control

// one control tick on the plant, with the low-level joint control `prescient sim` runs
ControlStatus tick(WholeBodyController& controller, sim::Plant& plant, const ControlReference& reference,
                   const UpperBodyGravityCompensation& assist) {
  const ControlStatus status = controller.step(reference);
  plant.set_joint_targets_rad(controller.joint_command_rad());
  for (int k = 0; k < kStepsPerTick; ++k) {
    assist.apply(plant.data());
    plant.step(1);
  }
  return status;
}

using testing::untimed;

double horizontal_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).head<2>().norm(); }

TEST(WholeBodyController, HoldsHomeForThreeSeconds) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const UpperBodyGravityCompensation assist(plant.model());
  controller.reset(plant.data());
  const ControlReference hold = controller.hold_reference();
  const sim::JointVector home = plant.home_joint_positions_rad();
  const Eigen::Vector3d l_foot = plant.foot_pose_world(sim::Side::kLeft).position_world_m;
  const Eigen::Vector3d r_foot = plant.foot_pose_world(sim::Side::kRight).position_world_m;
  const Eigen::Vector3d r_hand = controller.hand_m(sim::Side::kRight);
  for (int i = 0; i < 300; ++i) ASSERT_EQ(tick(controller, plant, hold, assist), ControlStatus::kOk) << "tick " << i;
  // the command stays at home (the QP's optimum is q̇ = 0 up to the feet corrections)
  EXPECT_LT((controller.joint_command_rad() - home).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((controller.hand_m(sim::Side::kRight) - r_hand).norm(), 1e-6);
  // the robot stands still: feet where they were, CoM well inside the polygon
  // (0.15 mm: the contacts settling under the robot's weight)
  EXPECT_LT(horizontal_distance(plant.foot_pose_world(sim::Side::kLeft).position_world_m, l_foot), 3e-4);
  EXPECT_LT(horizontal_distance(plant.foot_pose_world(sim::Side::kRight).position_world_m, r_foot), 3e-4);
  EXPECT_GT(controller.support_polygon().margin_m(plant.com_world_m().head<2>()), 0.03);
  EXPECT_EQ(controller.counters().ok, 300);
}

TEST(WholeBodyController, SupportPolygonSpansBothFeet) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const SupportPolygon& p = controller.support_polygon();
  // foot boxes 0.16 x 0.072 m centred 0.026 m in front of the ankles, soles at y = ±0.07 (data/robot)
  EXPECT_NEAR(p.max_xy_m.x() - p.min_xy_m.x(), 0.16, 1e-3);
  EXPECT_NEAR(p.max_xy_m.y(), 0.0702 + 0.005 + 0.036, 2e-3);
  EXPECT_NEAR(p.min_xy_m.y(), -(0.0701 + 0.005 + 0.036), 2e-3);
  EXPECT_GT(p.margin_m(plant.com_world_m().head<2>()), 0.05);
}

// a 10 cm step of the right hand with the arm posture references held at home; returns the commanded and the
// robot's remaining errors after 2 s
struct StepErrors {
  double model_m, robot_m, moved_m, other_hand_m, sole_m;
};
StepErrors right_hand_step(const ControllerConfig& config) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed(config));
  const UpperBodyGravityCompensation assist(plant.model());
  controller.reset(plant.data());
  ControlReference reference = controller.hold_reference();
  const Eigen::Vector3d start = reference.right_hand_m;
  const Eigen::Vector3d r_sole = controller.sole_pose(sim::Side::kRight).position_world_m;
  reference.right_hand_m += Eigen::Vector3d(0.05, -0.03, 0.08);  // 10 cm forward, out and up
  for (int i = 0; i < 200; ++i) EXPECT_EQ(tick(controller, plant, reference, assist), ControlStatus::kOk) << "tick " << i;
  const Eigen::Vector3d robot_hand = plant.site_pose_world(plant.site_id("r_hand_site")).position_world_m;
  return {(controller.hand_m(sim::Side::kRight) - reference.right_hand_m).norm(),
          (robot_hand - reference.right_hand_m).norm(), (robot_hand - start).norm(),
          (controller.hand_m(sim::Side::kLeft) - reference.left_hand_m).norm(),
          (controller.sole_pose(sim::Side::kRight).position_world_m - r_sole).norm()};
}

TEST(WholeBodyController, TracksARightHandStepWithin5mmWithoutArmPostures) {
  ControllerConfig config;
  config.w_arms = 0.0;  // the hand task alone decides the arm
  const StepErrors e = right_hand_step(config);
  EXPECT_LT(e.model_m, 0.003);  // the waist height and pelvis terms pull a little
  EXPECT_LT(e.robot_m, 0.005);
  EXPECT_GT(e.moved_m, 0.095);
  EXPECT_LT(e.other_hand_m, 0.005);
  EXPECT_LT(e.sole_m, 1e-5);
}

TEST(WholeBodyController, HandStepAgainstHomeArmPosturesStopsWithin2_7cm) {
  // S1's weights: the elbow and wrist postures held at home (w = 0.11) trade against the hand (w = 1); with postures
  // retargeted from the same operator the two agree, here they do not and the hand stops short (under 2.5 cm without the
  // hands' acceleration shaping, 2.56 cm with it: above 2a/k² = 2 cm of error the shaping pulls less than k e)
  const StepErrors e = right_hand_step(ControllerConfig{});
  std::printf("hand step against home arm postures: model %.2f cm, robot %.2f cm\n", 100 * e.model_m, 100 * e.robot_m);
  EXPECT_LT(e.model_m, 0.027);
  EXPECT_LT(e.robot_m, 0.027);
  EXPECT_GT(e.moved_m, 0.075);
  EXPECT_LT(e.sole_m, 1e-5);
}

TEST(WholeBodyController, LowersTheWaistWithTheFeetFixed) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const UpperBodyGravityCompensation assist(plant.model());
  controller.reset(plant.data());
  ControlReference reference = controller.hold_reference();
  const Eigen::Vector3d l_sole = controller.sole_pose(sim::Side::kLeft).position_world_m;
  reference.waist_z_m -= 0.08;
  for (int i = 0; i < 300; ++i) ASSERT_EQ(tick(controller, plant, reference, assist), ControlStatus::kOk) << "tick " << i;
  EXPECT_NEAR(controller.waist_z_m(), reference.waist_z_m, 0.01);  // the hands, held in place, pull up a little
  EXPECT_LT((controller.sole_pose(sim::Side::kLeft).position_world_m - l_sole).norm(), 1e-5);
  EXPECT_NEAR(controller.com_m().x(), reference.com_xy_m.x(), 1e-4);  // the CoM x equality
}

TEST(WholeBodyController, RefusesANonFiniteReferenceAndKeepsTheLastCommand) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  controller.reset(plant.data());
  ControlReference reference = controller.hold_reference();
  reference.right_hand_m.x() += 0.05;
  for (int i = 0; i < 20; ++i) ASSERT_EQ(controller.step(reference), ControlStatus::kOk);
  const sim::JointVector last = controller.joint_command_rad();
  ControlReference bad = reference;
  bad.left_hand_m.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(controller.step(bad), ControlStatus::kRejectedNonFinite);
  bad = reference;
  bad.posture_rad_s(3) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(controller.step(bad), ControlStatus::kRejectedNonFinite);
  EXPECT_EQ(controller.joint_command_rad(), last);
  EXPECT_EQ(controller.counters().rejected_references, 2);
  EXPECT_EQ(controller.step(reference), ControlStatus::kOk);  // and it goes on with good ones
}

TEST(WholeBodyController, AFailedQpKeepsTheLastCommandAndIsCounted) {
  sim::Plant plant;
  ControllerConfig config;
  config.velocity_limit_rad_s.setConstant(1e-6);  // the joints can hardly move: the CoM x equality cannot hold
  WholeBodyController controller(plant.model(), untimed(config));
  controller.reset(plant.data());
  ControlReference reference = controller.hold_reference();
  const sim::JointVector last = controller.joint_command_rad();
  reference.com_xy_m.x() += 0.03;
  EXPECT_EQ(controller.step(reference), ControlStatus::kQpFailed);
  EXPECT_EQ(controller.joint_command_rad(), last);
  EXPECT_EQ(controller.counters().qp_failures, 1);
  EXPECT_EQ(controller.counters().last_qp_failure, QpStatus::kInfeasible);
}

TEST(WholeBodyController, ResetMovesTheFeetTargetsToTheNewPose) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  plant.reset_home();
  plant.data().qpos[0] += 0.2;  // the whole robot 20 cm forward
  mj_forward(&plant.model(), &plant.data());
  controller.reset(plant.data());
  EXPECT_NEAR(controller.sole_pose(sim::Side::kLeft).position_world_m.x(),
              plant.foot_pose_world(sim::Side::kLeft).position_world_m.x(), 1e-9);
  EXPECT_EQ(controller.step(controller.hold_reference()), ControlStatus::kOk);
}

TEST(WholeBodyController, TicksAllocateNothing) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  controller.reset(plant.data());
  ControlReference reference = controller.hold_reference();
  const ControlReference hold = reference;
  ControlReference bad = reference;
  bad.waist_z_m = std::numeric_limits<double>::quiet_NaN();
  ASSERT_EQ(controller.step(reference), ControlStatus::kOk);
  const tests::AllocationCount count;
  int ok = 0;
  for (int i = 0; i < 1000; ++i) {
    // a moving reference: the hands circle, the waist bobs, so bounds and rows enter and leave the working set
    const double phase = 0.02 * i;
    reference.right_hand_m = hold.right_hand_m + 0.06 * Eigen::Vector3d(std::cos(phase) - 1.0, 0.0, std::sin(phase));
    reference.left_hand_m = hold.left_hand_m + 0.06 * Eigen::Vector3d(std::sin(phase), 0.0, 1.0 - std::cos(phase));
    reference.waist_z_m = hold.waist_z_m - 0.03 * (1.0 - std::cos(phase));
    ok += controller.step(reference) == ControlStatus::kOk ? 1 : 0;
  }
  controller.step(bad);
  const long new_calls = count.news(), malloc_calls = count.mallocs();
  EXPECT_EQ(ok, 1000);
  EXPECT_EQ(new_calls, 0);
  if (tests::counts_malloc()) {
    EXPECT_EQ(malloc_calls, 0);  // Eigen allocates with malloc
  }
}

}  // namespace
}  // namespace prescient::wbc
