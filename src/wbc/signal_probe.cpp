// wbc/signal_probe.cpp: reference signals read off the plant.
#include "prescient/wbc/signal_probe.hpp"

#include <stdexcept>

namespace prescient::wbc {

ColumnSignal column_signal(const std::string& name) {
  if (name == "com_x") return {Signal::kComX, 0};
  if (name == "com_y") return {Signal::kComY, 0};
  if (name == "com_z") return {Signal::kComZ, 0};
  if (name == "waist_z") return {Signal::kWaistZ, 0};
  for (int axis = 0; axis < 3; ++axis) {
    const std::string suffix(1, static_cast<char>('x' + axis));
    if (name == "right_hand_" + suffix) return {Signal::kRightHand, axis};
    if (name == "left_hand_" + suffix) return {Signal::kLeftHand, axis};
  }
  const int joint = sim::joint_index(name);
  if (joint >= 0) return {Signal::kJoint, joint};
  return {};
}

SignalProbe::SignalProbe(const sim::Plant& plant, const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    const ColumnSignal s = column_signal(n);
    if (s.signal == Signal::kUnknown) throw std::invalid_argument("the robot has no signal named '" + n + "'");
    signals_.push_back(s);
  }
  r_hand_site_ = plant.site_id("r_hand_site");
  l_hand_site_ = plant.site_id("l_hand_site");
  if (r_hand_site_ < 0 || l_hand_site_ < 0) throw std::invalid_argument("the robot model lacks r_hand_site/l_hand_site");
}

void SignalProbe::measure(const sim::Plant& plant, Eigen::Ref<Eigen::VectorXd> values) const {
  const Eigen::Vector3d com = plant.com_world_m();
  const Eigen::Vector3d r_hand = plant.site_pose_world(r_hand_site_).position_world_m;
  const Eigen::Vector3d l_hand = plant.site_pose_world(l_hand_site_).position_world_m;
  const sim::JointVector q = plant.joint_positions_rad();
  const double waist = plant.root_pose_world().position_world_m.z();
  for (int c = 0; c < size(); ++c) {
    const ColumnSignal& s = signals_[static_cast<std::size_t>(c)];
    double v = 0.0;
    switch (s.signal) {
      case Signal::kComX: v = com.x(); break;
      case Signal::kComY: v = com.y(); break;
      case Signal::kComZ: v = com.z(); break;
      case Signal::kWaistZ: v = waist; break;
      case Signal::kRightHand: v = r_hand(s.index); break;
      case Signal::kLeftHand: v = l_hand(s.index); break;
      case Signal::kJoint: v = q(s.index); break;
      case Signal::kUnknown: break;
    }
    values(c) = v;
  }
}

}  // namespace prescient::wbc
