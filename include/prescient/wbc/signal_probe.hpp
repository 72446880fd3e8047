// wbc/signal_probe.hpp: the robot's own value of a reference signal, by column name — what the robot actually does
// for each signal the operator commands (CoM, waist height, hands, joints), read off the plant.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "prescient/sim/plant.hpp"

namespace prescient::wbc {

// the quantity a reference column names
enum class Signal { kComX, kComY, kComZ, kWaistZ, kRightHand, kLeftHand, kJoint, kUnknown };

struct ColumnSignal {
  Signal signal = Signal::kUnknown;
  int index = 0;  // axis of a hand, joint index
};

// com_x/y/z, waist_z, right_hand_x/y/z, left_hand_x/y/z (palm sites), or a sim::kJointNames joint; else kUnknown
ColumnSignal column_signal(const std::string& name);

// reads a fixed list of signals off a plant; built once, measure() allocates nothing
class SignalProbe {
 public:
  // every name must be known (throws std::invalid_argument naming the first unknown one)
  SignalProbe(const sim::Plant& plant, const std::vector<std::string>& names);
  int size() const { return static_cast<int>(signals_.size()); }
  // [out] values (size()): the plant's current values, in the names' order
  void measure(const sim::Plant& plant, Eigen::Ref<Eigen::VectorXd> values) const;

 private:
  std::vector<ColumnSignal> signals_;
  int r_hand_site_ = -1, l_hand_site_ = -1;
};

}  // namespace prescient::wbc
