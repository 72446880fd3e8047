// wbc/signal_probe.cpp: reference signals read off the plant.
#include "prescient/wbc/signal_probe.hpp"

#include <stdexcept>

namespace prescient::wbc {

SignalProbe::SignalProbe(const sim::Plant& plant, const core::SignalLayout& layout) {
  for (const core::SignalInfo& s : layout.signals()) {
    Probe p{s.kind, s.kind == core::SignalKind::kPosture ? s.robot_index : s.axis};
    if (s.kind == core::SignalKind::kPosture && (p.index < 0 || p.index >= sim::kJointCount))
      throw std::invalid_argument("the robot has no joint for the signal '" + s.name + "'");
    signals_.push_back(p);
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
    const Probe& s = signals_[static_cast<std::size_t>(c)];
    double v = 0.0;
    switch (s.kind) {
      case core::SignalKind::kCom: v = com(s.index); break;
      case core::SignalKind::kWaistHeight: v = waist; break;
      case core::SignalKind::kRightHand: v = r_hand(s.index); break;
      case core::SignalKind::kLeftHand: v = l_hand(s.index); break;
      case core::SignalKind::kPosture: v = q(s.index); break;
    }
    values(c) = v;
  }
}

}  // namespace prescient::wbc
