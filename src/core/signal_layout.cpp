// core/signal_layout.cpp: the one place that reads a signal's meaning off its name.
#include "prescient/core/signal_layout.hpp"

#include <stdexcept>

#include "prescient/core/error.hpp"

namespace prescient::core {

namespace {

// kind and axis of a name (see the header's table)
void classify(SignalInfo& s) {
  const std::string_view n = s.name;
  const auto axis_of = [](char c) { return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1; };
  const auto grouped = [&](std::string_view stem, SignalKind kind) {
    if (n.size() != stem.size() + 2 || !n.starts_with(stem) || n[stem.size()] != '_') return false;
    const int axis = axis_of(n.back());
    if (axis < 0) return false;
    s.kind = kind;
    s.axis = axis;
    return true;
  };
  if (grouped("com", SignalKind::kCom) || grouped("right_hand", SignalKind::kRightHand) ||
      grouped("left_hand", SignalKind::kLeftHand)) {
    return;
  }
  s.kind = n == "waist_z" ? SignalKind::kWaistHeight : SignalKind::kPosture;
  s.axis = -1;
}

}  // namespace

const char* to_string(SignalKind kind) {
  switch (kind) {
    case SignalKind::kCom: return "centre of mass";
    case SignalKind::kWaistHeight: return "waist height";
    case SignalKind::kRightHand: return "right hand";
    case SignalKind::kLeftHand: return "left hand";
    case SignalKind::kPosture: return "posture";
  }
  return "?";
}

SignalLayout::SignalLayout(const std::vector<std::string>& names, const std::vector<std::string>& units,
                           const std::string& source)
    : source_(source) {
  if (!units.empty() && units.size() != names.size()) {
    throw InputError(source, std::to_string(names.size()) + " signal names but " + std::to_string(units.size()) +
                                 " units");
  }
  signals_.reserve(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    SignalInfo s;
    s.name = names[c];
    s.unit = units.empty() ? "" : units[c];
    if (s.name.empty()) throw InputError(source, "signal " + std::to_string(c + 1) + " has no name");
    if (find(s.name) >= 0) throw InputError(source, "the signal '" + s.name + "' appears twice");
    classify(s);
    if (s.kind != SignalKind::kPosture && !s.unit.empty() && s.unit != "m") {
      throw InputError(source, "the signal '" + s.name + "' is a " + to_string(s.kind) +
                                   " coordinate and must be in metres, not '" + s.unit + "'");
    }
    const int column = static_cast<int>(c);
    if (s.kind == SignalKind::kCom) com_[static_cast<std::size_t>(s.axis)] = column;
    if (s.kind == SignalKind::kWaistHeight) waist_ = column;
    if ((s.kind == SignalKind::kRightHand || s.kind == SignalKind::kLeftHand) && s.axis == 0) {
      (s.kind == SignalKind::kRightHand ? right_hand_ : left_hand_) = column;
    }
    signals_.push_back(std::move(s));
  }
  // a hand is its x, y, z in consecutive columns, or absent
  for (const SignalKind hand : {SignalKind::kRightHand, SignalKind::kLeftHand}) {
    const int x = hand == SignalKind::kRightHand ? right_hand_ : left_hand_;
    int axes = 0;
    for (const SignalInfo& s : signals_) axes += s.kind == hand ? 1 : 0;
    if (axes == 0) continue;
    const bool complete = x >= 0 && x + 2 < size() && signals_[static_cast<std::size_t>(x + 1)].kind == hand &&
                          signals_[static_cast<std::size_t>(x + 1)].axis == 1 &&
                          signals_[static_cast<std::size_t>(x + 2)].kind == hand &&
                          signals_[static_cast<std::size_t>(x + 2)].axis == 2;
    if (!complete || axes != 3) {
      // not a hand the components can use (a library of single signals, e.g. for a plot, is fine): said by
      // require_a_hand when a component needs one
      const std::string stem = hand == SignalKind::kRightHand ? "right_hand_" : "left_hand_";
      std::string missing;
      for (const char* axis : {"x", "y", "z"})
        if (find(stem + axis) < 0) missing += (missing.empty() ? "" : ", ") + stem + axis;
      partial_hands_ += std::string(partial_hands_.empty() ? "" : "; ") + "the " + to_string(hand) + " is " +
                        (missing.empty() ? "out of order" : "missing " + missing);
      (hand == SignalKind::kRightHand ? right_hand_ : left_hand_) = -1;
      continue;
    }
    hand_groups_.push_back(x);
  }
}

int SignalLayout::find(std::string_view name) const {
  for (std::size_t c = 0; c < signals_.size(); ++c)
    if (signals_[c].name == name) return static_cast<int>(c);
  return -1;
}

void SignalLayout::require(std::span<const std::string_view> names, std::string_view component) const {
  for (const std::string_view name : names) {
    if (find(name) >= 0) continue;
    std::string have;
    for (const SignalInfo& s : signals_) have += (have.empty() ? "" : ", ") + s.name;
    throw InputError(source_, std::string(component) + " needs the signal '" + std::string(name) + "', which " +
                                  source_ + " lacks (it has: " + (have.empty() ? "no signal" : have) + ")");
  }
}

void SignalLayout::require_a_hand(std::string_view component) const {
  if (!hand_groups_.empty()) return;
  throw InputError(source_, std::string(component) + " needs a hand (right_hand_x/y/z or left_hand_x/y/z, three " +
                                "consecutive signals), which " + source_ + " lacks" +
                                (partial_hands_.empty() ? "" : " (" + partial_hands_ + ")") +
                                ": without one no motion onset is ever seen");
}

void SignalLayout::set_robot_limits(int column, double lower, double upper, double max_rate, bool balance,
                                    int robot_index) {
  if (column < 0 || column >= size()) throw std::invalid_argument("SignalLayout: no column " + std::to_string(column));
  if (!(lower <= upper) || !(max_rate > 0.0)) {
    throw std::invalid_argument("SignalLayout: bad limits for '" + signals_[static_cast<std::size_t>(column)].name + "'");
  }
  SignalInfo& s = signals_[static_cast<std::size_t>(column)];
  s.lower = lower;
  s.upper = upper;
  s.max_rate = max_rate;
  s.balance = balance;
  s.robot_index = robot_index;
}

}  // namespace prescient::core
