// wbc/tick_test.cpp: the robot's tick — its layout's robot properties, the stages in order, the balance signals
// from the delayed command, determinism, no allocation, the fall rule.
#include "prescient/wbc/tick.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "counting_allocator.hpp"
#include "prescient/core/error.hpp"
#include "wbc/wbc_test_util.hpp"

namespace prescient::wbc {
namespace {

using testing::untimed;

// the retargeted layout: CoM, waist, hands and a few postures
core::SignalLayout retargeted_layout() {
  const std::vector<std::string> names = {"com_x", "com_y", "com_z", "waist_z", "right_hand_x", "right_hand_y",
                                          "right_hand_z", "left_hand_x", "left_hand_y", "left_hand_z",
                                          "torso_pitch", "r_elbow", "l_knee"};
  std::vector<std::string> units(names.size(), "m");
  units[10] = units[11] = units[12] = "rad";
  return core::SignalLayout(names, units, "test library");
}

TEST(RobotLayout, TheRobotSaysWhatEachSignalMayDoAndWhichCarryItsBalance) {
  sim::Plant plant;
  const WholeBodyController controller(plant.model(), untimed());
  const core::SignalLayout layout = robot_layout(plant, controller, retargeted_layout());
  // balance: the CoM, the waist and the legs; not the hands, arms, head or torso
  for (const char* n : {"com_x", "com_y", "com_z", "waist_z", "l_knee"}) EXPECT_TRUE(layout[layout.find(n)].balance) << n;
  for (const char* n : {"right_hand_x", "left_hand_z", "r_elbow", "torso_pitch"})
    EXPECT_FALSE(layout[layout.find(n)].balance) << n;
  // rates: the controller's caps; bounds: the support polygon shrunk by its margin, the joint limits, the fall line
  const ControllerConfig& cc = controller.config();
  EXPECT_EQ(layout[0].max_rate, cc.max_com_speed_m_s);
  EXPECT_EQ(layout[4].max_rate, cc.max_hand_speed_m_s);
  EXPECT_EQ(layout[3].max_rate, cc.max_waist_speed_m_s);
  EXPECT_EQ(layout[11].max_rate, 1.5);
  EXPECT_NEAR(layout[0].upper - layout[0].lower,
              controller.support_polygon().max_xy_m.x() - controller.support_polygon().min_xy_m.x() -
                  2 * cc.support_margin_m, 1e-12);
  EXPECT_EQ(layout[3].lower, kFallPelvisZ_m);
  const int elbow = sim::joint_index("r_elbow");
  EXPECT_EQ(layout[11].robot_index, elbow);
  EXPECT_EQ(layout[11].lower, plant.joint_lower_limits_rad()(elbow));
  // a posture signal that is no joint of the robot is refused, naming it and the library
  const std::vector<std::string> names = {"com_x", "r_elbow", "r_elbw"};
  try {
    robot_layout(plant, controller, core::SignalLayout(names, {}, "lib.json"));
    FAIL() << "accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lib.json: the robot has no joint 'r_elbw'"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, ALayoutWithoutWhatTheControllerNeedsIsRefusedNamingTheSignal) {
  sim::Plant plant;
  const WholeBodyController controller(plant.model(), untimed());
  const std::vector<std::string> names = {"com_x", "com_y", "right_hand_x", "right_hand_y", "right_hand_z",
                                          "left_hand_x", "left_hand_y", "left_hand_z"};
  try {
    const RobotModel model(plant, controller, core::SignalLayout(names, {}, "lib.json"));
    FAIL() << "accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the whole-body controller needs the signal 'waist_z', which lib.json lacks"),
              std::string::npos)
        << e.what();
  }
}

// a run: the supervisor engages from home towards a reference 5 cm ahead of the right hand, whose balance signals
// (the CoM) are to be taken from a delayed command that stays at home
std::vector<sim::JointVector> play(const RobotModel& model, sim::Plant& plant, WholeBodyController& controller,
                                   int ticks, std::vector<double>* com_ref = nullptr, long* allocs = nullptr) {
  RobotData data(model, plant, controller);
  TickOutput out = make_tick_output(model);
  const Eigen::VectorXd home = model.safety().safe;
  Eigen::VectorXd desired = home, delayed = home;
  desired(model.layout().right_hand()) += 0.05;
  desired(model.layout().com(0)) += 0.02;  // a predicted CoM: must not reach the robot (balance from delayed)
  std::vector<sim::JointVector> commands;
  commands.reserve(static_cast<std::size_t>(ticks));
  if (com_ref) com_ref->reserve(static_cast<std::size_t>(ticks));
  for (int k = 0; k < ticks; ++k) {
    TickInput in;
    in.now_s = 100.0 + k * model.period_s();
    in.commands_alive = k >= 10;
    in.since_last_command_s = in.commands_alive ? 0.0 : 1e9;
    in.desired = &desired;
    in.delayed = &delayed;
    const long before = tests::new_calls() + tests::malloc_calls();
    tick(model, data, in, out);
    if (allocs) *allocs += tests::new_calls() + tests::malloc_calls() - before;
    commands.push_back(controller.joint_command_rad());
    if (com_ref) com_ref->push_back(out.reference(model.layout().com(0)) - home(model.layout().com(0)));
  }
  EXPECT_EQ(data.falls, 0U);
  EXPECT_EQ(out.safety, SafetyState::kTracking);
  // the hand went most of the way (the arm's posture terms, held at home here, keep it 1-3 cm off: S1's trade)
  const int hand = model.layout().right_hand();
  EXPECT_GT(out.actual(hand) - home(hand), 0.015);
  EXPECT_LT(out.actual(hand), desired(hand) + 0.005);
  return commands;
}

TEST(RobotTick, EngagesTakesTheBalanceSignalsFromTheDelayedCommandIsDeterministicAndAllocatesNothing) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const RobotModel model(plant, controller, retargeted_layout());
  std::vector<double> com_ref;
  long allocations = 0;
  const std::vector<sim::JointVector> first = play(model, plant, controller, 260, &com_ref, &allocations);
  for (double d : com_ref) EXPECT_EQ(d, 0.0);  // the predicted CoM never reached the controller
  EXPECT_EQ(allocations, 0);
  // the same inputs on a fresh run: the same joint commands, bit for bit
  const std::vector<sim::JointVector> second = play(model, plant, controller, 260);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k) ASSERT_EQ(first[k], second[k]) << "tick " << k;
}

TEST(RobotTick, AnInputOfTheWrongSizeIsNoCommand) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  const RobotModel model(plant, controller, retargeted_layout());
  RobotData data(model, plant, controller);
  TickOutput out = make_tick_output(model);
  Eigen::VectorXd good = model.safety().safe, short_one = Eigen::VectorXd::Zero(3);
  good(model.layout().right_hand()) += 0.05;
  TickInput in;
  in.commands_alive = true;
  in.since_last_command_s = 0.0;
  for (int k = 0; k < 200; ++k) {  // engaged and tracking
    in.now_s = k * model.period_s();
    in.desired = &good;
    tick(model, data, in, out);
  }
  ASSERT_EQ(out.safety, SafetyState::kTracking);
  const Eigen::VectorXd held = out.reference;
  const std::array<const Eigen::VectorXd*, 2> bad_inputs = {nullptr, &short_one};
  for (const Eigen::VectorXd* bad : bad_inputs) {
    in.now_s += model.period_s();
    in.desired = bad;
    tick(model, data, in, out);
    EXPECT_EQ(out.safety, SafetyState::kHolding);
    EXPECT_EQ(out.reference, held);
  }
  in.desired = &good;
  in.delayed = &short_one;
  in.now_s += model.period_s();
  tick(model, data, in, out);
  EXPECT_EQ(out.safety, SafetyState::kHolding);
}

TEST(RobotTick, AnticipatedBalanceSignalsReachTheRobotSlewLimited) {
  sim::Plant plant;
  WholeBodyController controller(plant.model(), untimed());
  TickConfig config;
  config.anticipate_balance = true;
  const RobotModel model(plant, controller, retargeted_layout(), config);
  RobotData data(model, plant, controller);
  TickOutput out = make_tick_output(model);
  Eigen::VectorXd desired = model.safety().safe;
  const int com_x = model.layout().com(0);
  desired(com_x) += 0.02;
  double previous = model.safety().safe(com_x), largest_step = 0.0;
  for (int k = 0; k < 250; ++k) {
    TickInput in;
    in.now_s = k * model.period_s();
    in.commands_alive = true;
    in.since_last_command_s = 0.0;
    in.desired = &desired;
    tick(model, data, in, out);
    largest_step = std::max(largest_step, std::abs(out.reference(com_x) - previous));
    previous = out.reference(com_x);
  }
  EXPECT_NEAR(out.reference(com_x), desired(com_x), 1e-12);  // reached after the engage ramp
  EXPECT_LE(largest_step, model.layout()[com_x].max_rate * model.period_s() + 1e-12);
  EXPECT_EQ(data.falls, 0U);
}

}  // namespace
}  // namespace prescient::wbc
