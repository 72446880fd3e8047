// wbc/signal_probe.hpp: the robot's own value of each signal of a layout — what the robot actually does for each
// signal the operator commands (CoM, waist height, hands, joints), read off the plant.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "prescient/core/signal_layout.hpp"
#include "prescient/sim/plant.hpp"

namespace prescient::wbc {

// reads a fixed layout's signals off a plant; built once, measure() allocates nothing
class SignalProbe {
 public:
  // layout: with the robot's properties (wbc::robot_layout: each posture signal's joint); throws
  // std::invalid_argument on a posture signal without a joint, or a model without the palm sites
  SignalProbe(const sim::Plant& plant, const core::SignalLayout& layout);
  int size() const { return static_cast<int>(signals_.size()); }
  // [out] values (size()): the plant's current values, in the layout's order
  void measure(const sim::Plant& plant, Eigen::Ref<Eigen::VectorXd> values) const;

 private:
  struct Probe {
    core::SignalKind kind = core::SignalKind::kPosture;
    int index = 0;  // axis of the CoM or a hand, joint of a posture
  };
  std::vector<Probe> signals_;
  int r_hand_site_ = -1, l_hand_site_ = -1;
};

}  // namespace prescient::wbc
