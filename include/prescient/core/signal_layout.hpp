// core/signal_layout.hpp: what each reference signal is — its kind, axis, unit, and on a robot its limits, rate
// cap and balance role — decided once from a library's signal names, validated, and passed to every component
// (the compensator, the safety supervisor, the controller's reference mapping, the probe, the packets) instead of
// each re-deriving it from the strings.
//
// Names (as `prescient retarget`, the paper's layout and the generator write them):
//   com_x, com_y, com_z                          kCom, axis 0..2, a length
//   waist_z                                      kWaistHeight, a length
//   right_hand_x/y/z, left_hand_x/y/z            kRightHand / kLeftHand, axis 0..2, a length; a hand (a group)
//                                                is all three axes, consecutive, in x, y, z order; a partial one
//                                                is no group (require_a_hand says why)
//   anything else                                kPosture (a joint angle, or another scalar the robot maps)
#pragma once

#include <array>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace prescient::core {

enum class SignalKind { kCom, kWaistHeight, kRightHand, kLeftHand, kPosture };
const char* to_string(SignalKind kind);

// one signal of a layout
struct SignalInfo {
  std::string name;
  std::string unit;                   // "m", "rad", "deg", ... as the library has it ("" when unknown)
  SignalKind kind = SignalKind::kPosture;
  int axis = -1;                      // 0, 1, 2 for x, y, z of kCom and the hands; -1 otherwise
  // what the robot allows (RobotModel fills them; the engine's own defaults leave them open)
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double max_rate = std::numeric_limits<double>::infinity();  // unit/s
  bool balance = false;               // carries the robot's balance (follows the delayed command by default)
  int robot_index = -1;               // the robot's own index of a kPosture signal (a joint), -1 when unmapped
};

// the signals of a library, in its column order; immutable once built
class SignalLayout {
 public:
  SignalLayout() = default;
  // throws core::InputError (naming `source`) on an empty or duplicated name, or a hand or CoM coordinate whose
  // unit is not a length ("m", or "" when the source carries no units)
  SignalLayout(const std::vector<std::string>& names, const std::vector<std::string>& units, const std::string& source);

  int size() const { return static_cast<int>(signals_.size()); }
  const SignalInfo& operator[](int column) const { return signals_[static_cast<std::size_t>(column)]; }
  const std::vector<SignalInfo>& signals() const { return signals_; }
  const std::string& source() const { return source_; }

  // column of a name, -1 when absent
  int find(std::string_view name) const;
  // column of the x axis of each hand group present, right first (the end-effectors whose motion marks an onset)
  const std::vector<int>& hand_groups() const { return hand_groups_; }
  int right_hand() const { return right_hand_; }  // -1 when absent
  int left_hand() const { return left_hand_; }
  int com(int axis) const { return com_[static_cast<std::size_t>(axis)]; }
  int waist_height() const { return waist_; }

  // throws core::InputError "<component> needs the signal '<name>', which <source> lacks (it has: ...)" for the
  // first of `names` the layout does not have
  void require(std::span<const std::string_view> names, std::string_view component) const;
  // the same for at least one hand group
  void require_a_hand(std::string_view component) const;

  // sets one signal's robot properties (the robot model does, once; lower <= upper and max_rate > 0, else throws
  // std::invalid_argument)
  void set_robot_limits(int column, double lower, double upper, double max_rate, bool balance, int robot_index);

 private:
  std::string source_;
  std::vector<SignalInfo> signals_;
  std::vector<int> hand_groups_;
  std::string partial_hands_;  // what makes a hand's signals no group, for require_a_hand's message
  int right_hand_ = -1, left_hand_ = -1, waist_ = -1;
  std::array<int, 3> com_{-1, -1, -1};
};

}  // namespace prescient::core
