// retarget/robot_home_test.cpp: the robot's home pose and joint limits as read from data/robot.
#include "prescient/retarget/robot_home.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>

#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "retarget/retarget_test_util.hpp"

namespace prescient::retarget {
namespace {

namespace fs = std::filesystem;
using testing::kDeg;

fs::path robot_dir() { return fs::path(PRESCIENT_SOURCE_DIR) / "data" / "robot"; }

std::string read(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// a file in the temporary folder, removed at the end
struct TempFile {
  fs::path path;
  TempFile(const std::string& name, const std::string& text)
      : path(fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    std::ofstream(path) << text;
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

TEST(RobotHome, ShippedModelHasEveryPaperJointWithItsIcubLimits) {
  const RobotHome robot = load_default_robot_home();
  ASSERT_EQ(robot.joint_names, io::paper_joint_names());
  ASSERT_EQ(robot.q_home_rad.size(), 32);
  for (Eigen::Index j = 0; j < 32; ++j) {
    EXPECT_LE(robot.q_min_rad(j), robot.q_home_rad(j)) << robot.joint_names[static_cast<std::size_t>(j)];
    EXPECT_GE(robot.q_max_rad(j), robot.q_home_rad(j)) << robot.joint_names[static_cast<std::size_t>(j)];
  }
  // a few limits of the iCub model facts table, in degrees
  EXPECT_NEAR(robot.q_min_rad(robot.joint_index("torso_pitch")), -20.0 * kDeg, 1e-12);
  EXPECT_NEAR(robot.q_max_rad(robot.joint_index("torso_pitch")), 70.0 * kDeg, 1e-12);
  EXPECT_NEAR(robot.q_min_rad(robot.joint_index("r_elbow")), 15.0 * kDeg, 1e-12);
  EXPECT_NEAR(robot.q_max_rad(robot.joint_index("neck_pitch")), 22.0 * kDeg, 1e-12);
  EXPECT_NEAR(robot.q_min_rad(robot.joint_index("l_shoulder_yaw")), -37.0 * kDeg, 1e-12);
  EXPECT_NEAR(robot.q_home_rad(robot.joint_index("r_elbow")), 50.0 * kDeg, 1e-12);
  // home references: hands in front of the body, symmetric, soles on both sides
  EXPECT_GT(robot.r_hand_home_m.x(), 0.2);
  EXPECT_NEAR(robot.r_hand_home_m.y(), -robot.l_hand_home_m.y(), 1e-9);
  EXPECT_LT(robot.r_sole_m.y(), 0.0);
  EXPECT_GT(robot.l_sole_m.y(), 0.0);
  EXPECT_NEAR(robot.waist_home_m, 0.6233, 1e-3);
  EXPECT_LT(robot.waist_min_m, robot.waist_home_m);
  EXPECT_GT(robot.waist_max_m, robot.waist_home_m);
  EXPECT_NEAR(robot.com_forward_m, kComSupportShare * kFootFrontOfAnkle_m, 1e-15);
  EXPECT_EQ(robot.joint_index("no_such_joint"), -1);
}

TEST(RobotHome, RefusesAHomeAngleOutsideItsRange) {
  std::string home = read(robot_dir() / "home_pose.json");
  home = std::regex_replace(home, std::regex("\"r_elbow\": [0-9.eE+-]+"), "\"r_elbow\": 0.0");
  const TempFile file("prescient-home-out-of-range.json", home);
  try {
    load_robot_home(file.path, robot_dir() / "icub_like.xml");
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r_elbow"), std::string::npos) << e.what();
  }
}

TEST(RobotHome, RefusesAMissingJointRange) {
  std::string mjcf = read(robot_dir() / "icub_like.xml");
  mjcf = std::regex_replace(mjcf, std::regex("name=\"neck_yaw\"([^>]*) range=\"[^\"]*\""), "name=\"neck_yaw\"$1");
  const TempFile file("prescient-mjcf-no-range.xml", mjcf);
  try {
    load_robot_home(robot_dir() / "home_pose.json", file.path);
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("neck_yaw"), std::string::npos) << e.what();
  }
}

TEST(RobotHome, RefusesAMissingFile) {
  EXPECT_THROW(load_robot_home(robot_dir() / "absent.json", robot_dir() / "icub_like.xml"), core::InputError);
}

}  // namespace
}  // namespace prescient::retarget
