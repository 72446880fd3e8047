// generate/min_jerk.hpp: minimum-jerk submovements, tracks built from overlapping submovements, and time warps.
//
// A point-to-point movement of duration D minimises the integrated squared jerk with the profile
// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / D (Flash & Hogan 1985): straight path, bell-shaped speed
// peaking at tau = 1/2. Curved movements through via-points are built as overlapping submovements (Flash & Henis
// 1991): x(t) = x0 + sum_k delta_k s((t - t_k) / D_k); the next submovement starts before the previous one ends,
// so the hand passes near the via-point without stopping.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace prescient::generate {

// s(tau), tau clamped to [0, 1]
double min_jerk(double tau);
// ds/dtau (0 outside (0, 1))
double min_jerk_rate(double tau);

// one submovement of a track: starts at start_s, lasts duration_s, moves by delta
struct Submovement {
  double start_s = 0.0;
  double duration_s = 1.0;
  Eigen::Vector3d delta = Eigen::Vector3d::Zero();
};

// a 3-D (or, using x only, scalar) signal made of submovements
struct Track {
  Eigen::Vector3d initial = Eigen::Vector3d::Zero();
  std::vector<Submovement> moves;

  // the value at time t
  Eigen::Vector3d at(double t_s) const;
  // the value once every submovement has ended
  Eigen::Vector3d final_value() const;
  // adds a submovement from the current final value to `target`
  void move_to(const Eigen::Vector3d& target, double start_s, double duration_s);
  // the end of the last submovement (0 without any)
  double end_s() const;
};

// a track of a scalar
Track scalar_track(double initial);
// adds a scalar submovement to `target`
void move_to(Track& track, double target, double start_s, double duration_s);

// a smooth monotone time warp of [0, 1]: u(s) = s + a1 sin(pi s) / pi + a2 sin(2 pi s) / (2 pi), with
// |a1| + |a2| < 1 so that du/ds = 1 + a1 cos(pi s) + a2 cos(2 pi s) > 0; u(0) = 0, u(1) = 1
struct TimeWarp {
  double a1 = 0.0;
  double a2 = 0.0;

  // u(s), s clamped to [0, 1]
  double operator()(double s) const;
};

}  // namespace prescient::generate
