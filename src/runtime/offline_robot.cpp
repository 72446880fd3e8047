// runtime/offline_robot.cpp
#include "prescient/runtime/offline_robot.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::runtime {
namespace {

core::Trajectory replay_trajectory(const eval::ReplayLog& log, const Eigen::MatrixXd& values, const char* what) {
  core::Trajectory t;
  t.source = std::string("the offline replay's ") + what;
  t.time_s = log.time_s;
  t.values = values;
  t.names = log.signals;
  t.units = log.units;
  return t;
}

// the robot's signals (the log's columns) when it plays `reference` beside the delayed command (n_ticks x N, the
// log's ticks) through the robot's tick
Eigen::MatrixXd played(const eval::ReplayLog& log, const Eigen::MatrixXd& reference, bool anticipate_balance) {
  const core::Trajectory ref = replay_trajectory(log, reference, "references");
  const core::Trajectory delayed = replay_trajectory(log, log.delayed, "delayed commands");
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model());
  wbc::SimulationOptions options;
  options.delayed = &delayed;
  options.tick.anticipate_balance = anticipate_balance;
  const wbc::SimulationReport report = wbc::simulate(ref, plant, controller, options);
  const core::Trajectory& actual = report.actual;
  if (actual.n_samples() != reference.rows())
    throw std::logic_error("robot_in_the_loop: the simulated robot's samples do not match the replay's ticks");
  return actual.values.leftCols(reference.cols());  // the reference's own columns come first
}

}  // namespace

std::function<void(eval::ReplayLog&)> robot_in_the_loop(bool anticipate_balance) {
  return [anticipate_balance](eval::ReplayLog& log) {
    const Eigen::MatrixXd delayed = played(log, log.delayed, anticipate_balance);
    log.compensated = played(log, log.compensated, anticipate_balance);
    log.delayed = delayed;
  };
}

}  // namespace prescient::runtime
