// sim/plant_test.cpp: the MuJoCo plant: loading errors, joint mapping, targets, standing at home for 5 s, speed.
#include "prescient/sim/plant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "counting_allocator.hpp"
#include "sim/sim_test_util.hpp"

namespace prescient::sim {
namespace {

using testing::kModelPath;

// writes text to a fresh file under the temp directory and returns its path
std::string temp_file(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("prescient_sim_" + name);
  std::ofstream(path) << text;
  return path.string();
}

std::string load_error(const std::string& path) {
  try {
    Plant plant(path);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

TEST(Plant, LoadErrorsCarryMuJoCosMessage) {
  const std::string missing = load_error("/nonexistent/robot.xml");
  EXPECT_NE(missing.find("MuJoCo could not load the model"), std::string::npos) << missing;
  EXPECT_NE(missing.find("/nonexistent/robot.xml"), std::string::npos) << missing;

  const std::string malformed = load_error(temp_file("malformed.xml", "<mujoco><worldbody><body></worldbody>"));
  EXPECT_NE(malformed.find("XML"), std::string::npos) << "MuJoCo's own parser message: " << malformed;
}

TEST(Plant, LoadErrorNamesWhatTheModelLacks) {
  const std::string no_joints =
      load_error(temp_file("no_joints.xml", "<mujoco><worldbody><body><geom size='0.1'/></body></worldbody></mujoco>"));
  EXPECT_NE(no_joints.find("no joint 'torso_pitch'"), std::string::npos) << no_joints;
  const std::string no_actuator = load_error(temp_file(
      "no_actuator.xml", "<mujoco><worldbody><body><joint name='torso_pitch'/><geom size='0.1'/></body></worldbody></mujoco>"));
  EXPECT_NE(no_actuator.find("joint 'torso_pitch' has no position actuator"), std::string::npos) << no_actuator;
}

TEST(Plant, DefaultModelPathIsTheShippedModel) {
  EXPECT_NE(default_model_path().find("robot/icub_like.xml"), std::string::npos);
}

TEST(Plant, StartsAtHomeAndResetRestoresIt) {
  Plant plant(kModelPath);
  EXPECT_DOUBLE_EQ(plant.timestep_s(), 0.001);
  const JointVector home = plant.home_joint_positions_rad();
  EXPECT_EQ(plant.joint_positions_rad(), home);
  EXPECT_EQ(plant.joint_targets_rad(), home);
  EXPECT_NEAR(home(joint_index("l_elbow")), 50.0 * std::numbers::pi / 180.0, 1e-12);

  JointVector target = home;
  target(joint_index("r_elbow")) += 0.5;
  ASSERT_EQ(plant.set_joint_targets_rad(target), PlantStatus::kOk);
  ASSERT_EQ(plant.step(200), PlantStatus::kOk);
  EXPECT_NEAR(plant.time_s(), 0.2, 1e-9);
  EXPECT_GT(plant.joint_positions_rad()(joint_index("r_elbow")), home(joint_index("r_elbow")) + 0.3);

  plant.reset_home();
  EXPECT_EQ(plant.time_s(), 0.0);
  EXPECT_EQ(plant.joint_positions_rad(), home);
  EXPECT_EQ(plant.joint_targets_rad(), home);
  EXPECT_EQ(plant.joint_velocities_rad_s(), JointVector::Zero());
}

TEST(Plant, TargetsAreClampedToTheJointLimits) {
  Plant plant(kModelPath);
  JointVector far = JointVector::Constant(10.0);
  ASSERT_EQ(plant.set_joint_targets_rad(far), PlantStatus::kOk);
  EXPECT_EQ(plant.joint_targets_rad(), plant.joint_upper_limits_rad());
  ASSERT_EQ(plant.set_joint_targets_rad(-far), PlantStatus::kOk);
  EXPECT_EQ(plant.joint_targets_rad(), plant.joint_lower_limits_rad());
  EXPECT_NEAR(plant.joint_lower_limits_rad()(joint_index("l_knee")), -124.0 * std::numbers::pi / 180.0, 1e-12);
}

TEST(Plant, NonFiniteTargetsAreRejectedAndThePreviousOnesKept) {
  Plant plant(kModelPath);
  const JointVector before = plant.joint_targets_rad();
  JointVector bad = before;
  bad(7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(plant.set_joint_targets_rad(bad), PlantStatus::kRejectedNonFinite);
  bad(7) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(plant.set_joint_targets_rad(bad), PlantStatus::kRejectedNonFinite);
  EXPECT_EQ(plant.joint_targets_rad(), before);
}

TEST(Plant, MapsJointsAndBodiesByName) {
  Plant plant(kModelPath);
  for (int i = 0; i < kJointCount; ++i) EXPECT_EQ(joint_index(kJointNames[i]), i);
  for (const char* body : {"root_link", "chest", "head", "l_hand", "r_hand", "l_foot", "r_foot"}) {
    EXPECT_GE(plant.body_id(body), 0) << body;
  }
  for (const char* site : {"l_sole", "r_sole", "l_hand_site", "r_hand_site"}) {
    EXPECT_GE(plant.site_id(site), 0) << site;
  }
  EXPECT_EQ(plant.body_id("tail"), -1);
  // the left hand is on the left (+y), the head above the chest
  EXPECT_GT(plant.site_pose_world(plant.site_id("l_hand_site")).position_world_m.y(), 0.1);
  EXPECT_GT(plant.body_pose_world(plant.body_id("head")).position_world_m.z(),
            plant.body_pose_world(plant.body_id("chest")).position_world_m.z());
  EXPECT_NEAR(plant.foot_pose_world(Side::kLeft).position_world_m.z(), 0.0105, 1e-6);
}

TEST(Plant, IsMovable) {
  Plant first(kModelPath);
  Plant second(std::move(first));
  EXPECT_EQ(second.step(10), PlantStatus::kOk);
  EXPECT_NEAR(second.time_s(), 0.01, 1e-12);
}

// bottom corners of a box geom, projected on the floor
std::vector<Eigen::Vector2d> footprint(const mjModel& m, const mjData& d, int geom) {
  std::vector<Eigen::Vector2d> corners;
  const Eigen::Vector3d centre(d.geom_xpos[3 * geom], d.geom_xpos[3 * geom + 1], d.geom_xpos[3 * geom + 2]);
  Eigen::Matrix3d rotation;
  for (int k = 0; k < 9; ++k) rotation(k / 3, k % 3) = d.geom_xmat[9 * geom + k];
  const mjtNum* half = m.geom_size + 3 * geom;
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d corner = centre + rotation * Eigen::Vector3d(sx * half[0], sy * half[1], -half[2]);
      corners.emplace_back(corner.x(), corner.y());
    }
  }
  return corners;
}

// convex hull, counter-clockwise (Andrew's monotone chain)
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(),
            [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const Eigen::Vector2d& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// signed distance from a point to the edges of a counter-clockwise convex polygon (positive inside)
double inside_margin_m(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point) {
  double margin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    const Eigen::Vector2d edge = (b - a).normalized();
    const double distance = edge.x() * (point.y() - a.y()) - edge.y() * (point.x() - a.x());
    margin = std::min(margin, distance);
  }
  return margin;
}

TEST(Plant, HoldsTheHomePoseStandingFor5Seconds) {
  Plant plant(kModelPath);
  const mjModel& m = plant.model();
  const int feet[2] = {mj_name2id(&m, mjOBJ_GEOM, "l_foot_contact"), mj_name2id(&m, mjOBJ_GEOM, "r_foot_contact")};
  const double pelvis_start_m = plant.root_pose_world().position_world_m.z();
  Eigen::Vector2d foot_start[2];
  for (int f = 0; f < 2; ++f) foot_start[f] = {plant.data().geom_xpos[3 * feet[f]], plant.data().geom_xpos[3 * feet[f] + 1]};

  double worst_pelvis_dz_m = 0.0;
  double worst_com_margin_m = std::numeric_limits<double>::infinity();
  double worst_slide_m = 0.0;
  for (int tick = 0; tick < 500; ++tick) {  // 5 s in 10 ms ticks
    ASSERT_EQ(plant.step(10), PlantStatus::kOk) << "at t = " << plant.time_s();
    worst_pelvis_dz_m = std::max(worst_pelvis_dz_m, std::abs(plant.root_pose_world().position_world_m.z() - pelvis_start_m));
    std::vector<Eigen::Vector2d> support = footprint(m, plant.data(), feet[0]);
    const std::vector<Eigen::Vector2d> right = footprint(m, plant.data(), feet[1]);
    support.insert(support.end(), right.begin(), right.end());
    const Eigen::Vector3d com = plant.com_world_m();
    worst_com_margin_m = std::min(worst_com_margin_m, inside_margin_m(convex_hull(support), {com.x(), com.y()}));
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector2d now(plant.data().geom_xpos[3 * feet[f]], plant.data().geom_xpos[3 * feet[f] + 1]);
      worst_slide_m = std::max(worst_slide_m, (now - foot_start[f]).norm());
    }
  }
  EXPECT_LT(worst_pelvis_dz_m, 0.02);
  EXPECT_GT(worst_com_margin_m, 0.0) << "the CoM left the support polygon";
  EXPECT_LT(worst_slide_m, 0.001);
  const double tracking_rad = (plant.joint_positions_rad() - plant.home_joint_positions_rad()).cwiseAbs().maxCoeff();
  EXPECT_LT(tracking_rad, 0.05);
  std::printf("[ plant    ] 5 s at home: pelvis moved %.2f mm vertically, CoM %.1f mm inside the support polygon, "
              "feet slid %.3f mm, worst joint error %.4f rad\n",
              1e3 * worst_pelvis_dz_m, 1e3 * worst_com_margin_m, 1e3 * worst_slide_m, tracking_rad);
}

TEST(Plant, FeetCarryTheRobotsWeightAtHome) {
  Plant plant(kModelPath);
  ASSERT_EQ(plant.step(1000), PlantStatus::kOk);
  const FootContact left = plant.foot_contact(Side::kLeft);
  const FootContact right = plant.foot_contact(Side::kRight);
  EXPECT_GE(left.contact_count, 1);
  EXPECT_GE(right.contact_count, 1);
  const double weight_n = 22.0 * 9.81;
  EXPECT_NEAR(left.force_world_n.z() + right.force_world_n.z(), weight_n, 0.02 * weight_n);
  EXPECT_NEAR(left.normal_force_n, left.force_world_n.z(), 1e-6 * weight_n);  // flat floor: normal = vertical
  EXPECT_NEAR(left.force_world_n.z(), right.force_world_n.z(), 0.1 * weight_n);
  // the centre of pressure lies on the floor under the foot
  EXPECT_NEAR(left.cop_world_m.z(), 0.0, 0.005);
  EXPECT_NEAR(left.cop_world_m.y(), plant.foot_pose_world(Side::kLeft).position_world_m.y(), 0.04);
  std::printf("[ plant    ] foot forces at home: left %.1f N, right %.1f N (weight %.1f N)\n", left.force_world_n.z(),
              right.force_world_n.z(), weight_n);
}

// the counters: tests/counting_allocator.hpp (operator new always, malloc outside the sanitizer builds)
TEST(Plant, ControlLoopCallsDoNotAllocate) {
  Plant plant(kModelPath);
  JointVector target = plant.home_joint_positions_rad();
  double sink = 0.0;
  const tests::AllocationCount count;
  for (int tick = 0; tick < 1000; ++tick) {  // 10 s of 10 ms ticks
    target(joint_index("l_elbow")) = 0.9 + 0.2 * std::sin(0.01 * tick);
    plant.set_joint_targets_rad(target);
    plant.step(10);
    sink += plant.joint_positions_rad().sum() + plant.joint_velocities_rad_s().sum() + plant.actuator_torques_nm().sum();
    sink += plant.com_world_m().z() + plant.root_pose_world().position_world_m.z();
    sink += plant.foot_pose_world(Side::kLeft).rotation_world(2, 2) + plant.foot_contact(Side::kRight).normal_force_n;
  }
  EXPECT_EQ(count.news(), 0);
  EXPECT_EQ(count.mallocs(), 0);  // MuJoCo's step works in its preallocated arena
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace prescient::sim
