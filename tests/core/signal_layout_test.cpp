// core/signal_layout_test.cpp: a signal's meaning read once off its name, and the layouts refused with a reason.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "prescient/core/error.hpp"
#include "prescient/core/signal_layout.hpp"

namespace prescient::core {
namespace {

// the retargeted robot layout: CoM, waist, hands, then postures
const std::vector<std::string> kRetargeted = {"com_x", "com_y", "com_z", "waist_z", "right_hand_x", "right_hand_y",
                                              "right_hand_z", "left_hand_x", "left_hand_y", "left_hand_z",
                                              "torso_pitch", "r_elbow"};

const std::vector<std::string> kRetargetedUnits = {"m", "m", "m", "m", "m", "m", "m", "m", "m", "m", "rad", "rad"};

std::string message_of(const std::vector<std::string>& names, const std::vector<std::string>& units) {
  try {
    SignalLayout layout(names, units, "lib.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SignalLayout, ReadsKindsAxesAndGroupsOffTheNames) {
  const SignalLayout layout(kRetargeted, kRetargetedUnits, "lib.json");
  ASSERT_EQ(layout.size(), 12);
  EXPECT_EQ(layout.com(0), 0);
  EXPECT_EQ(layout.com(2), 2);
  EXPECT_EQ(layout.waist_height(), 3);
  EXPECT_EQ(layout.right_hand(), 4);
  EXPECT_EQ(layout.left_hand(), 7);
  EXPECT_EQ(layout.hand_groups(), (std::vector<int>{4, 7}));
  EXPECT_EQ(layout[5].kind, SignalKind::kRightHand);
  EXPECT_EQ(layout[5].axis, 1);
  EXPECT_EQ(layout[10].kind, SignalKind::kPosture);
  EXPECT_EQ(layout[10].axis, -1);
  EXPECT_EQ(layout[11].unit, "rad");
  EXPECT_EQ(layout.find("r_elbow"), 11);
  EXPECT_EQ(layout.find("l_elbow"), -1);
  // the robot's limits are open until the robot model sets them
  EXPECT_TRUE(std::isinf(layout[0].upper));
  EXPECT_FALSE(layout[0].balance);
}

TEST(SignalLayout, ThePapersOrderAndNoUnitsAreAccepted) {
  const std::vector<std::string> paper = {"waist_z", "right_hand_x", "right_hand_y", "right_hand_z", "com_x"};
  const SignalLayout layout(paper, {}, "paper");
  EXPECT_EQ(layout.right_hand(), 1);
  EXPECT_EQ(layout.left_hand(), -1);
  EXPECT_EQ(layout.hand_groups(), (std::vector<int>{1}));
  EXPECT_EQ(layout.com(1), -1);
  // right first whatever the column order
  const std::vector<std::string> left_first = {"left_hand_x", "left_hand_y", "left_hand_z",
                                               "right_hand_x", "right_hand_y", "right_hand_z"};
  EXPECT_EQ(SignalLayout(left_first, {}, "x").hand_groups(), (std::vector<int>{3, 0}));
  EXPECT_EQ(SignalLayout({"com_x", "com_y", "com_z"}, {}, "x").hand_groups(), std::vector<int>{});
  EXPECT_EQ(SignalLayout({}, {}, "x").size(), 0);
}

TEST(SignalLayout, RefusesWhatNoComponentCouldUse) {
  EXPECT_NE(message_of({"com_x", "com_x"}, {}).find("'com_x' appears twice"), std::string::npos);
  EXPECT_NE(message_of({"com_x", ""}, {}).find("signal 2 has no name"), std::string::npos);
  EXPECT_NE(message_of({"com_x"}, {"mm"}).find("'com_x' is a centre of mass coordinate and must be in metres, not 'mm'"),
            std::string::npos);
  EXPECT_NE(message_of({"com_x", "com_y"}, {"m"}).find("2 signal names but 1 units"), std::string::npos);
  EXPECT_EQ(message_of({"com_x"}, {"m"}), "");
}

TEST(SignalLayout, APartialHandIsNoGroupAndRequireAHandSaysWhy) {
  const std::vector<std::string> x_only = {"right_hand_x", "com_x"};
  const SignalLayout one(x_only, {}, "plot.json");  // a library of single signals (a plot) is fine
  EXPECT_EQ(one.right_hand(), -1);
  EXPECT_TRUE(one.hand_groups().empty());
  EXPECT_EQ(one[0].kind, SignalKind::kRightHand);
  const auto why = [](const SignalLayout& layout) {
    try {
      layout.require_a_hand("the compensator");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(why(one).find("(the right hand is missing right_hand_y, right_hand_z)"), std::string::npos) << why(one);
  const std::vector<std::string> shuffled = {"right_hand_y", "right_hand_x", "right_hand_z", "left_hand_x",
                                             "left_hand_y", "left_hand_z"};
  const SignalLayout left_only(shuffled, {}, "lib.json");
  EXPECT_EQ(left_only.hand_groups(), std::vector<int>{3});  // the left hand is a group, the right one is not
  EXPECT_NO_THROW(left_only.require_a_hand("the compensator"));
  const std::vector<std::string> split = {"right_hand_x", "com_x", "right_hand_y", "right_hand_z"};
  EXPECT_NE(why(SignalLayout(split, {}, "lib.json")).find("the right hand is out of order"), std::string::npos);
}

TEST(SignalLayout, RequireNamesTheMissingSignalAndWhoNeedsIt) {
  const std::vector<std::string> postures = {"torso_pitch", "neck_yaw"};
  const SignalLayout layout(postures, {"rad", "rad"}, "model.json");
  const std::array<std::string_view, 2> needed = {"torso_pitch", "com_x"};
  try {
    layout.require(needed, "the whole-body controller");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "model.json");
    EXPECT_NE(std::string(e.what()).find("the whole-body controller needs the signal 'com_x', which model.json lacks "
                                         "(it has: torso_pitch, neck_yaw)"),
              std::string::npos)
        << e.what();
  }
  try {
    layout.require_a_hand("the compensator");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the compensator needs a hand"), std::string::npos) << e.what();
  }
}

TEST(SignalLayout, RobotLimitsAreCheckedWhenSet) {
  SignalLayout layout(kRetargeted, kRetargetedUnits, "lib.json");
  layout.set_robot_limits(0, -0.05, 0.08, 0.06, true, -1);
  EXPECT_EQ(layout[0].lower, -0.05);
  EXPECT_EQ(layout[0].max_rate, 0.06);
  EXPECT_TRUE(layout[0].balance);
  EXPECT_THROW(layout.set_robot_limits(1, 1.0, 0.0, 1.0, false, -1), std::invalid_argument);
  EXPECT_THROW(layout.set_robot_limits(1, 0.0, 1.0, 0.0, false, -1), std::invalid_argument);
  EXPECT_THROW(layout.set_robot_limits(12, 0.0, 1.0, 1.0, false, -1), std::invalid_argument);
}

}  // namespace
}  // namespace prescient::core
