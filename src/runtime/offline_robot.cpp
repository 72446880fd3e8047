// runtime/offline_robot.cpp
#include "prescient/runtime/offline_robot.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"
#include "prescient/runtime/robot_node.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::runtime {
namespace {

// the robot's signals (the log's columns) when it plays `reference` (n_ticks x N, the log's ticks)
Eigen::MatrixXd played(const eval::ReplayLog& log, const Eigen::MatrixXd& reference) {
  core::Trajectory ref;
  ref.source = "the offline replay's references";
  ref.time_s = log.time_s;
  ref.values = reference;
  ref.names = log.signals;
  ref.units = log.units;
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model());
  wbc::SimulationOptions options;
  options.feed_forward = false;  // as RobotNode
  const wbc::SimulationReport report = wbc::simulate(ref, plant, controller, options);
  const core::Trajectory& actual = report.actual;
  if (actual.n_samples() != reference.rows())
    throw std::logic_error("robot_in_the_loop: the simulated robot's samples do not match the replay's ticks");
  Eigen::MatrixXd out(reference.rows(), reference.cols());
  for (std::size_t c = 0; c < log.signals.size(); ++c)
    out.col(static_cast<Eigen::Index>(c)) = actual.values.col(actual.index(log.signals[c]));
  return out;
}

}  // namespace

std::function<void(eval::ReplayLog&)> robot_in_the_loop(bool anticipate_balance) {
  return [anticipate_balance](eval::ReplayLog& log) {
    Eigen::MatrixXd compensated = log.compensated;
    if (!anticipate_balance)
      for (std::size_t c = 0; c < log.signals.size(); ++c)
        if (balance_signal(log.signals[c]))
          compensated.col(static_cast<Eigen::Index>(c)) = log.delayed.col(static_cast<Eigen::Index>(c));
    const Eigen::MatrixXd delayed = played(log, log.delayed);
    log.compensated = played(log, compensated);
    log.delayed = delayed;
  };
}

}  // namespace prescient::runtime
