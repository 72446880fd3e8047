// retarget/robot_home.cpp: reading the robot's home pose (JSON) and joint limits (the MJCF's joint ranges).
#include "prescient/retarget/robot_home.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <regex>
#include <sstream>

#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"

namespace prescient::retarget {

namespace fs = std::filesystem;

int RobotHome::joint_index(std::string_view name) const {
  for (std::size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i] == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw core::InputError(path.string(), "cannot open the file");
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// a 3-vector field of the home file
Eigen::Vector3d vector3(const nlohmann::json& doc, const char* key, const std::string& file) {
  const auto it = doc.find(key);
  if (it == doc.end() || !it->is_array() || it->size() != 3) {
    throw core::InputError(file, std::string("field '") + key + "' must be an array of 3 numbers");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& x = (*it)[static_cast<std::size_t>(i)];
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      throw core::InputError(file, std::string("field '") + key + "' must hold finite numbers");
    }
    v(i) = x.get<double>();
  }
  return v;
}

double number(const nlohmann::json& doc, const char* key, const std::string& file) {
  const auto it = doc.find(key);
  if (it == doc.end() || !it->is_number() || !std::isfinite(it->get<double>())) {
    throw core::InputError(file, std::string("field '") + key + "' must be a finite number");
  }
  return it->get<double>();
}

// the value of attribute `name` inside one XML start tag, or empty
std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\s" + name + "\\s*=\\s*\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : std::string();
}

// joint name -> (lower, upper) [rad] of every <joint> with a range, and the line of each
std::map<std::string, std::pair<double, double>> mjcf_ranges(const fs::path& path) {
  const std::string file = path.string();
  std::string text = read_text(path);
  // drop comments so that commented-out joints do not count
  text = std::regex_replace(text, std::regex("<!--[\\s\\S]*?-->"), " ");
  double to_rad = std::numbers::pi / 180.0;  // MJCF's default angle unit is the degree
  std::smatch m;
  if (std::regex_search(text, m, std::regex("<compiler[^>]*>"))) {
    const std::string angle = attribute(m[0].str(), "angle");
    if (angle == "radian") {
      to_rad = 1.0;
    } else if (!angle.empty() && angle != "degree") {
      throw core::InputError(file, "unknown <compiler angle=\"" + angle + "\">");
    }
  }
  std::map<std::string, std::pair<double, double>> ranges;
  const std::regex joint_re("<joint\\s[^>]*>");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), joint_re); it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    const std::string name = attribute(tag, "name");
    const std::string range = attribute(tag, "range");
    if (name.empty() || range.empty()) {
      continue;  // defaults classes and free joints carry no range
    }
    std::istringstream in(range);
    double lo = 0.0, hi = 0.0;
    if (!(in >> lo >> hi) || !(lo < hi)) {
      throw core::InputError(file, "joint '" + name + "': range \"" + range + "\" is not two increasing numbers");
    }
    ranges[name] = {lo * to_rad, hi * to_rad};
  }
  return ranges;
}

}  // namespace

RobotHome load_robot_home(const fs::path& home_json, const fs::path& mjcf) {
  const std::string file = home_json.string();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(read_text(home_json));
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(file, std::string("not valid JSON: ") + e.what());
  }
  if (!doc.is_object()) {
    throw core::InputError(file, "expected a JSON object");
  }
  RobotHome robot;
  robot.source = file + " + " + mjcf.string();
  robot.joint_names = io::paper_joint_names();
  const auto n = static_cast<Eigen::Index>(robot.joint_names.size());
  robot.q_home_rad.resize(n);
  robot.q_min_rad.resize(n);
  robot.q_max_rad.resize(n);
  const auto q = doc.find("q_rad");
  if (q == doc.end() || !q->is_object()) {
    throw core::InputError(file, "field 'q_rad' must be an object of joint angles keyed by joint name");
  }
  const auto ranges = mjcf_ranges(mjcf);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string& name = robot.joint_names[static_cast<std::size_t>(i)];
    const auto angle = q->find(name);
    if (angle == q->end() || !angle->is_number() || !std::isfinite(angle->get<double>())) {
      throw core::InputError(file, "q_rad has no finite angle for joint '" + name + "'");
    }
    const auto range = ranges.find(name);
    if (range == ranges.end()) {
      throw core::InputError(mjcf.string(), "no <joint name=\"" + name + "\" range=...>");
    }
    robot.q_home_rad(i) = angle->get<double>();
    robot.q_min_rad(i) = range->second.first;
    robot.q_max_rad(i) = range->second.second;
    if (robot.q_home_rad(i) < robot.q_min_rad(i) || robot.q_home_rad(i) > robot.q_max_rad(i)) {
      throw core::InputError(file, "home angle of '" + name + "' lies outside its joint range in " + mjcf.string());
    }
  }
  robot.r_hand_home_m = vector3(doc, "r_hand_pos_m", file);
  robot.l_hand_home_m = vector3(doc, "l_hand_pos_m", file);
  robot.com_home_m = vector3(doc, "com_m", file);
  robot.r_sole_m = vector3(doc, "r_sole_pos_m", file);
  robot.l_sole_m = vector3(doc, "l_sole_pos_m", file);
  robot.waist_home_m = number(doc, "waist_height_m", file);
  robot.waist_min_m = robot.waist_home_m - kWaistDropMax_m;
  robot.waist_max_m = robot.waist_home_m + kWaistRiseMax_m;
  robot.com_forward_m = kComSupportShare * kFootFrontOfAnkle_m;
  robot.com_backward_m = kComSupportShare * kFootBehindAnkle_m;
  if ((robot.l_sole_m - robot.r_sole_m).head<2>().norm() < 1e-3) {
    throw core::InputError(file, "the two soles coincide: no line between the feet");
  }
  return robot;
}

RobotHome load_default_robot_home() {
  const fs::path robot = fs::path(PRESCIENT_DATA_DIR) / "robot";
  return load_robot_home(robot / "home_pose.json", robot / "icub_like.xml");
}

}  // namespace prescient::retarget
