// wbc/wbc_test_util.hpp: shared helpers of the whole-body controller tests.
#pragma once

#include "prescient/wbc/controller.hpp"

namespace prescient::wbc::testing {

// the controller without its wall-time budget: a loaded machine or a sanitizer build must not turn a slow solve
// into a held command in these tests of what the controller computes (the budget itself: qp_solver_test.cpp)
inline ControllerConfig untimed(ControllerConfig config = {}) {
  config.qp.time_budget_us = 0.0;
  return config;
}

}  // namespace prescient::wbc::testing
