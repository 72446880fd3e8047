// wbc/bench_controller.hpp: speed of the whole-body controller and of the simulation (run by `prescient bench`).
#pragma once

#include <vector>

#include "prescient/core/bench.hpp"
#include "prescient/core/trajectory.hpp"
#include "prescient/wbc/qp.hpp"

namespace prescient::wbc {

// the controller's QPs of one shipped motion (data/generated/multiple_tasks/test/robot/box_place_container, motion
// 1: 6.3 s, 634 ticks with the lead-in and hold), recorded by playing it through the controller on the plant
std::vector<QpProblem> record_controller_qps(const core::Trajectory& reference);

// the shipped motion the benchmarks play
core::Trajectory benchmark_motion();

// the benchmarks: the controller QP (solve_qp warm along the recorded sequence, and cold), the whole 100 Hz control
// step (kinematics + QP build + solve + integration), and one 10 ms simulated tick (control + 10 physics steps)
// without and with rendering both cameras at 30 fps (the real-time factor in the note). quick: fewer repetitions.
std::vector<core::BenchRecord> run_controller_benchmarks(bool quick);

}  // namespace prescient::wbc
