// sim/model_test.cpp: data/robot/icub_like.xml against the facts file, and data/robot/home_pose.json against the model.
//
// Regenerate home_pose.json after changing the model's home pose: PRESCIENT_WRITE_HOME_POSE=1 ./test_sim
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "prescient/sim/plant.hpp"
#include "sim/sim_test_util.hpp"

namespace prescient::sim {
namespace {

using testing::kModelPath;
using testing::kRobotDir;
const std::string kHomePosePath = kRobotDir + "/home_pose.json";

constexpr double kPi = 3.14159265358979323846;
double deg(double degrees) { return degrees * kPi / 180.0; }

// one row of the facts file's joint table (icub-model-facts.md): axis in the URDF root frame (x back, y right, z up)
struct FactsJoint {
  const char* name;
  double axis_root[3];
  double lower_deg;
  double upper_deg;
};

// transcribed from /work/shared/notes/icub-model-facts.md (robotology/icub-models dca8c618, CC BY-SA 4.0)
constexpr FactsJoint kFacts[kJointCount] = {
    {"torso_pitch", {0, -1, 0}, -20.0, 70.0},
    {"torso_roll", {1, 0, 0}, -30.0, 30.0},
    {"torso_yaw", {0, 0, -1}, -50.0, 50.0},
    {"neck_pitch", {0, 1, 0}, -40.0, 22.0},
    {"neck_roll", {-1, 0, 0}, -20.0, 20.0},
    {"neck_yaw", {0, 0, 1}, -50.0, 50.0},
    {"l_shoulder_pitch", {-0.259, -0.966, 0}, -95.5, 10.0},
    {"l_shoulder_roll", {-0.966, 0.259, 0}, 0.0, 160.8},
    {"l_shoulder_yaw", {0, 0, -1}, -37.0, 80.0},
    {"l_elbow", {0, 1, 0}, 15.0, 106.0},
    {"l_wrist_prosup", {0, 0, -1}, -60.0, 60.0},
    {"l_wrist_pitch", {1, 0, 0}, -80.0, 25.0},
    {"l_wrist_yaw", {0, -1, 0}, -20.0, 25.0},
    {"r_shoulder_pitch", {0.259, -0.966, 0}, -95.5, 10.0},
    {"r_shoulder_roll", {0.966, 0.259, 0}, 0.0, 160.8},
    {"r_shoulder_yaw", {0, 0, 1}, -37.0, 80.0},
    {"r_elbow", {0, 1, 0}, 15.0, 106.0},
    {"r_wrist_prosup", {0, 0, 1}, -60.0, 60.0},
    {"r_wrist_pitch", {-1, 0, 0}, -80.0, 25.0},
    {"r_wrist_yaw", {0, -1, 0}, -20.0, 25.0},
    {"l_hip_pitch", {0, 1, 0}, -45.0, 134.0},
    {"l_hip_roll", {-1, 0, 0}, -20.0, 120.0},
    {"l_hip_yaw", {0, 0, 1}, -80.0, 80.0},
    {"l_knee", {0, 1, 0}, -124.0, 4.0},
    {"l_ankle_pitch", {0, -1, 0}, -35.0, 35.0},
    {"l_ankle_roll", {-1, 0, 0}, -25.0, 25.0},
    {"r_hip_pitch", {0, 1, 0}, -45.0, 134.0},
    {"r_hip_roll", {1, 0, 0}, -20.0, 120.0},
    {"r_hip_yaw", {0, 0, -1}, -80.0, 80.0},
    {"r_knee", {0, 1, 0}, -124.0, 4.0},
    {"r_ankle_pitch", {0, -1, 0}, -35.0, 35.0},
    {"r_ankle_roll", {1, 0, 0}, -25.0, 25.0},
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

ModelPtr load_model() {
  char error[1024] = "";
  ModelPtr model(mj_loadXML(kModelPath.c_str(), nullptr, error, sizeof error));
  EXPECT_TRUE(model) << error;
  return model;
}

int id_of(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  EXPECT_GE(id, 0) << "missing " << name;
  return id;
}

// world position of a body's origin after mj_kinematics at the zero pose (legs straight, arms hanging; root at the
// model's default) with one joint set to angle_rad
Eigen::Vector3d position_with(const mjModel* m, const char* body, const char* joint, double angle_rad) {
  DataPtr d(mj_makeData(m));
  mj_resetData(m, d.get());
  d->qpos[m->jnt_qposadr[id_of(m, mjOBJ_JOINT, joint)]] = angle_rad;
  mj_kinematics(m, d.get());
  const int b = id_of(m, mjOBJ_BODY, body);
  return {d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]};
}

TEST(IcubLikeModel, HasExactlyThe32HingeJointsOfThePaperOnAFloatingBase) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  const mjModel* m = model.get();
  ASSERT_EQ(m->njnt, 1 + kJointCount);
  EXPECT_EQ(m->jnt_type[0], mjJNT_FREE);
  EXPECT_EQ(m->jnt_bodyid[0], id_of(m, mjOBJ_BODY, "root_link"));
  EXPECT_EQ(m->nu, kJointCount);
  for (int i = 0; i < kJointCount; ++i) {
    const int j = 1 + i;  // the MJCF lists the joints in the paper's order
    EXPECT_STREQ(mj_id2name(m, mjOBJ_JOINT, j), kFacts[i].name);
    EXPECT_EQ(std::string(kJointNames[i]), kFacts[i].name);
    EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE) << kFacts[i].name;
    EXPECT_EQ(joint_index(kFacts[i].name), i);
  }
  EXPECT_EQ(joint_index("l_finger"), -1);
}

TEST(IcubLikeModel, JointLimitsAreTheFactsFileDegreesInRadians) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  for (int i = 0; i < kJointCount; ++i) {
    const int j = id_of(model.get(), mjOBJ_JOINT, kFacts[i].name);
    EXPECT_TRUE(model->jnt_limited[j]) << kFacts[i].name;
    EXPECT_NEAR(model->jnt_range[2 * j], deg(kFacts[i].lower_deg), 1e-6) << kFacts[i].name;
    EXPECT_NEAR(model->jnt_range[2 * j + 1], deg(kFacts[i].upper_deg), 1e-6) << kFacts[i].name;
  }
}

TEST(IcubLikeModel, JointAxesAreTheFactsFileAxesTurnedHalfAboutZ) {
  // facts frame (x back, y right) to MJCF frame (x forward, y left): (ax, ay, az) -> (-ax, -ay, az); every body
  // frame is parallel to the world at the zero pose, so jnt_axis is the world axis
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  for (const FactsJoint& facts : kFacts) {
    const int j = id_of(model.get(), mjOBJ_JOINT, facts.name);
    const Eigen::Vector3d expected =
        Eigen::Vector3d(-facts.axis_root[0], -facts.axis_root[1], facts.axis_root[2]).normalized();
    const Eigen::Vector3d axis(model->jnt_axis[3 * j], model->jnt_axis[3 * j + 1], model->jnt_axis[3 * j + 2]);
    EXPECT_LT((axis - expected).norm(), 1e-6) << facts.name;
  }
}

TEST(IcubLikeModel, KeepsIcubJointSignConventions) {
  // the facts file's conventions, read from the zero pose
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  const mjModel* m = model.get();
  // positive torso_pitch leans forward
  EXPECT_GT(position_with(m, "head", "torso_pitch", deg(20)).x(), position_with(m, "head", "torso_pitch", 0).x() + 0.05);
  // negative shoulder_pitch raises the arm forward (and up)
  const Eigen::Vector3d hand_down = position_with(m, "l_hand", "l_shoulder_pitch", 0);
  const Eigen::Vector3d hand_raised = position_with(m, "l_hand", "l_shoulder_pitch", deg(-90));
  EXPECT_GT(hand_raised.z(), hand_down.z() + 0.1);
  EXPECT_GT(hand_raised.x(), 0.1);
  // positive shoulder_roll takes the arm away from the body
  EXPECT_LT(position_with(m, "r_hand", "r_shoulder_roll", deg(60)).y(), position_with(m, "r_hand", "r_shoulder_roll", 0).y() - 0.05);
  EXPECT_GT(position_with(m, "l_hand", "l_shoulder_roll", deg(60)).y(), position_with(m, "l_hand", "l_shoulder_roll", 0).y() + 0.05);
  // positive elbow bends the forearm forward
  EXPECT_GT(position_with(m, "r_hand", "r_elbow", deg(90)).x(), position_with(m, "r_hand", "r_elbow", deg(15)).x() + 0.05);
  // positive hip_pitch swings the leg forward; negative knee takes the foot backward
  EXPECT_GT(position_with(m, "l_foot", "l_hip_pitch", deg(40)).x(), position_with(m, "l_foot", "l_hip_pitch", 0).x() + 0.1);
  EXPECT_LT(position_with(m, "r_foot", "r_knee", deg(-60)).x(), position_with(m, "r_foot", "r_knee", 0).x() - 0.1);
  // positive hip_roll takes each leg outwards
  EXPECT_GT(position_with(m, "l_foot", "l_hip_roll", deg(20)).y(), position_with(m, "l_foot", "l_hip_roll", 0).y() + 0.05);
  EXPECT_LT(position_with(m, "r_foot", "r_hip_roll", deg(20)).y(), position_with(m, "r_foot", "r_hip_roll", 0).y() - 0.05);
  // negative neck_pitch looks down: the head's forward camera axis points below the horizon
  DataPtr d(mj_makeData(m));
  mj_resetDataKeyframe(m, d.get(), id_of(m, mjOBJ_KEY, "home"));
  d->qpos[m->jnt_qposadr[id_of(m, mjOBJ_JOINT, "neck_pitch")]] = deg(-30);
  mj_kinematics(m, d.get());
  mj_camlight(m, d.get());
  const int cam = id_of(m, mjOBJ_CAMERA, "head_camera");
  const double view_z = -d->cam_xmat[9 * cam + 8];  // the camera looks along its -z axis
  EXPECT_LT(view_z, -0.3);
}

TEST(IcubLikeModel, WeighsThePapers22Kilograms) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  double total_kg = 0.0;
  for (int b = 0; b < model->nbody; ++b) total_kg += model->body_mass[b];
  EXPECT_NEAR(total_kg, 22.0, 0.1);
  // uniform scaling keeps the facts file's proportions: chest 7.638 of 33.06 kg
  EXPECT_NEAR(model->body_mass[id_of(model.get(), mjOBJ_BODY, "chest")] / total_kg, 7.638 / 33.061, 1e-4);
  std::printf("[ model    ] total mass %.4f kg\n", total_kg);
}

TEST(IcubLikeModel, StandsBetweenOneAndOnePointOneMetresTall) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  const mjModel* m = model.get();
  DataPtr d(mj_makeData(m));
  for (const bool at_home : {false, true}) {
    if (at_home) {
      mj_resetDataKeyframe(m, d.get(), id_of(m, mjOBJ_KEY, "home"));
    } else {
      mj_resetData(m, d.get());  // zero pose: legs straight
    }
    mj_kinematics(m, d.get());
    const int head = id_of(m, mjOBJ_GEOM, "head");
    const int foot = id_of(m, mjOBJ_GEOM, "l_foot_contact");
    const double top_m = d->geom_xpos[3 * head + 2] + m->geom_size[3 * head];
    const double bottom_m = d->geom_xpos[3 * foot + 2] - m->geom_size[3 * foot + 2];
    EXPECT_GT(top_m - bottom_m, 1.0);
    EXPECT_LT(top_m - bottom_m, 1.1);
    std::printf("[ model    ] standing height (%s) %.4f m\n", at_home ? "home" : "zero pose", top_m - bottom_m);
  }
}

TEST(IcubLikeModel, HomeKeyframeStandsFlatOnBothFeetWithinTheLimits) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  const mjModel* m = model.get();
  DataPtr d(mj_makeData(m));
  const int key = id_of(m, mjOBJ_KEY, "home");
  mj_resetDataKeyframe(m, d.get(), key);
  mj_kinematics(m, d.get());
  for (const char* name : {"l_foot_contact", "r_foot_contact"}) {
    const int g = id_of(m, mjOBJ_GEOM, name);
    EXPECT_NEAR(d->geom_xpos[3 * g + 2] - m->geom_size[3 * g + 2], 0.0, 1e-6) << name;  // bottom on the floor
    EXPECT_NEAR(d->geom_xmat[9 * g + 8], 1.0, 1e-9) << name;                             // flat
  }
  for (int i = 0; i < kJointCount; ++i) {
    const int j = 1 + i;
    const double q = d->qpos[m->jnt_qposadr[j]];
    EXPECT_GE(q, m->jnt_range[2 * j]) << kJointNames[i];
    EXPECT_LE(q, m->jnt_range[2 * j + 1]) << kJointNames[i];
    EXPECT_DOUBLE_EQ(d->ctrl[i], q) << "the home targets are the home angles: " << kJointNames[i];
  }
  EXPECT_GE(d->qpos[m->jnt_qposadr[id_of(m, mjOBJ_JOINT, "l_elbow")]], deg(15));
  // arms forward: both hands in front of the chest
  const int chest = id_of(m, mjOBJ_BODY, "chest");
  for (const char* hand : {"l_hand_site", "r_hand_site"}) {
    EXPECT_GT(d->site_xpos[3 * id_of(m, mjOBJ_SITE, hand)], d->xpos[3 * chest] + 0.15) << hand;
  }
}

// what home_pose.json records, computed from the model
nlohmann::ordered_json home_pose_from_model(const mjModel* m) {
  DataPtr d(mj_makeData(m));
  mj_resetDataKeyframe(m, d.get(), id_of(m, mjOBJ_KEY, "home"));
  mj_forward(m, d.get());
  auto vec3 = [](const mjtNum* p) { return nlohmann::ordered_json::array({p[0], p[1], p[2]}); };
  auto site = [&](const char* name) { return vec3(d->site_xpos + 3 * id_of(m, mjOBJ_SITE, name)); };
  auto body = [&](const char* name) { return vec3(d->xpos + 3 * id_of(m, mjOBJ_BODY, name)); };
  nlohmann::ordered_json out;
  out["comment"] =
      "Home pose of data/robot/icub_like.xml (keyframe 'home'), computed by MuJoCo 2.2.2 with mj_forward. "
      "World frame: x forward, y left, z up, floor at z = 0. Joint angles in rad with iCub's sign conventions. "
      "Positions in m: hands at the palm sites l_hand_site/r_hand_site, soles at iCub's sole frames l_sole/r_sole "
      "(0.0105 m above the bottom of the foot contact boxes), waist = origin of root_link (the pelvis). "
      "Regenerate with PRESCIENT_WRITE_HOME_POSE=1 ./test_sim (tests/sim/model_test.cpp checks it within 1e-6).";
  out["model"] = "data/robot/icub_like.xml";
  out["joint_order"] = nlohmann::ordered_json::array();
  for (const std::string_view name : kJointNames) out["joint_order"].push_back(std::string(name));
  out["q_rad"] = nlohmann::ordered_json::object();
  for (int i = 0; i < kJointCount; ++i) {
    const int j = id_of(m, mjOBJ_JOINT, std::string(kJointNames[i]).c_str());
    out["q_rad"][std::string(kJointNames[i])] = d->qpos[m->jnt_qposadr[j]];
  }
  out["root_pos_m"] = vec3(d->qpos);
  out["root_quat_wxyz"] = nlohmann::ordered_json::array({d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]});
  out["waist_height_m"] = d->xpos[3 * id_of(m, mjOBJ_BODY, "root_link") + 2];
  out["com_m"] = vec3(d->subtree_com);
  out["l_hand_pos_m"] = site("l_hand_site");
  out["r_hand_pos_m"] = site("r_hand_site");
  out["l_sole_pos_m"] = site("l_sole");
  out["r_sole_pos_m"] = site("r_sole");
  out["chest_pos_m"] = body("chest");
  out["head_pos_m"] = body("head");
  out["total_mass_kg"] = [&] {
    double total = 0.0;
    for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
    return total;
  }();
  return out;
}

// compares every number of two JSON values of the same shape
void expect_numbers_near(const nlohmann::ordered_json& file, const nlohmann::ordered_json& model,
                         const std::string& where) {
  if (model.is_number()) {
    ASSERT_TRUE(file.is_number()) << where;
    EXPECT_NEAR(file.get<double>(), model.get<double>(), 1e-6) << where;
  } else if (model.is_array()) {
    ASSERT_TRUE(file.is_array()) << where;
    ASSERT_EQ(file.size(), model.size()) << where;
    for (std::size_t i = 0; i < model.size(); ++i) expect_numbers_near(file[i], model[i], where + "[" + std::to_string(i) + "]");
  } else if (model.is_object()) {
    ASSERT_TRUE(file.is_object()) << where;
    for (const auto& [key, value] : model.items()) {
      ASSERT_TRUE(file.contains(key)) << where << "." << key << " is missing";
      expect_numbers_near(file[key], value, where + "." + key);
    }
  } else if (where != ".comment") {
    EXPECT_EQ(file, model) << where;
  }
}

TEST(HomePoseFile, AgreesWithTheModelWithin1e6) {
  const ModelPtr model = load_model();
  ASSERT_TRUE(model);
  const nlohmann::ordered_json computed = home_pose_from_model(model.get());
  if (const char* write = std::getenv("PRESCIENT_WRITE_HOME_POSE"); write != nullptr && std::string(write) == "1") {
    std::ofstream(kHomePosePath) << computed.dump(2) << "\n";
    std::printf("[ model    ] wrote %s\n", kHomePosePath.c_str());
  }
  std::ifstream in(kHomePosePath);
  ASSERT_TRUE(in) << kHomePosePath;
  const nlohmann::ordered_json file = nlohmann::ordered_json::parse(in);
  expect_numbers_near(file, computed, "");
}

}  // namespace
}  // namespace prescient::sim
