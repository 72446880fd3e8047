// generate/min_jerk.cpp: the minimum-jerk profile, submovement tracks and the time warp.
#include "prescient/generate/min_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace prescient::generate {

double min_jerk(double tau) {
  const double s = std::clamp(tau, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

double min_jerk_rate(double tau) {
  if (tau <= 0.0 || tau >= 1.0) {
    return 0.0;
  }
  return 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
}

Eigen::Vector3d Track::at(double t_s) const {
  Eigen::Vector3d x = initial;
  for (const Submovement& m : moves) {
    x += m.delta * min_jerk((t_s - m.start_s) / m.duration_s);
  }
  return x;
}

Eigen::Vector3d Track::final_value() const {
  Eigen::Vector3d x = initial;
  for (const Submovement& m : moves) {
    x += m.delta;
  }
  return x;
}

void Track::move_to(const Eigen::Vector3d& target, double start_s, double duration_s) {
  moves.push_back({start_s, std::max(duration_s, 1e-3), target - final_value()});
}

double Track::end_s() const {
  double end = 0.0;
  for (const Submovement& m : moves) {
    end = std::max(end, m.start_s + m.duration_s);
  }
  return end;
}

Track scalar_track(double initial) {
  Track t;
  t.initial = Eigen::Vector3d(initial, 0.0, 0.0);
  return t;
}

void move_to(Track& track, double target, double start_s, double duration_s) {
  track.move_to(Eigen::Vector3d(target, 0.0, 0.0), start_s, duration_s);
}

double TimeWarp::operator()(double s) const {
  const double x = std::clamp(s, 0.0, 1.0);
  const double pi = std::numbers::pi;
  return x + a1 * std::sin(pi * x) / pi + a2 * std::sin(2.0 * pi * x) / (2.0 * pi);
}

}  // namespace prescient::generate
