// compensate/allocation_test.cpp: the compensator's tick allocates nothing once make_state/make_output sized
// everything ("step() allocates nothing", compensator.hpp).
// The counters: tests/counting_allocator.hpp (operator new always, malloc outside the sanitizer builds; Eigen's heap
// goes through malloc).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "compensate/compensate_test_util.hpp"
#include "counting_allocator.hpp"
#include "prescient/compensate/compensator.hpp"

namespace prescient::compensate {
namespace {

using namespace testing;
using tests::AllocationCount;
using tests::sink;

TEST(CompensatorAllocation, TheCountersSeeAllocations) {
  // the counting itself works, or the zero deltas below mean nothing
  {
    AllocationCount c;
    auto* p = new double(3.0);
    sink(p);
    std::vector<double> v(100, 1.0);
    sink(v.data());
    delete p;
    EXPECT_EQ(c.news(), 2);
    c.stop();
    EXPECT_GT(v[3], 0.0);
  }
  if (tests::counts_malloc()) {
    AllocationCount c;
    Eigen::VectorXd v = Eigen::VectorXd::Random(64);
    sink(v.data());
    EXPECT_GE(c.mallocs(), 1);  // Eigen's heap goes through malloc
    c.stop();
    EXPECT_EQ(v.size(), 64);
  }
}

// one motion of reach_up after a 1 s hold, then rest until 10,000 ticks are left after the warm-up; packets with
// N(0.5 s, 0.05 s) delays (about one in two overtakes another), every 7th sent twice
struct Scenario {
  Script script{Eigen::VectorXd::Zero(kSignals)};
  Batches batches;
};
Scenario long_rest_scenario(int n_ticks) {
  std::mt19937 rng(21);
  const TaskShape up = shape_named("reach_up");
  const Variant v = random_variant(rng);
  Scenario s{Script(pose_at(up, v, 0.0)), {}};
  s.script.hold(1.0);
  s.script.motion(up, v);
  s.script.hold(kTick * n_ticks - s.script.duration_s() + 1.0);
  s.batches = batches(s.script, gaussian_delays(s.script, 0.5, 0.05, 4), n_ticks);
  for (std::size_t j = 0; j + 1 < s.batches.size(); j += 7)
    if (!s.batches[j].empty()) s.batches[j + 1].push_back(s.batches[j].front());  // a duplicate
  return s;
}

// the measured ticks' numbers
struct Measured {
  long news = 0, mallocs = 0;
  int compensated = 0, refines = 0, alpha_changes = 0, ticks = 0;
  CompensatorState state;
};

// warm-up until the tick after the first kCompensated one, then 10,000 measured ticks
Measured measure_ticks(const CompensatorConfig& config, const Scenario& sc, int n_measured) {
  const Compensator comp(library(), config);
  Measured m;
  m.state = comp.make_state(sc.script.sample(0));
  TickOutput out = comp.make_output();
  int j = 0;
  const int n_ticks = static_cast<int>(sc.batches.size());
  for (; j < n_ticks; ++j) {
    comp.step(m.state, sc.batches[static_cast<std::size_t>(j)], kTick * j, out);
    if (out.mode == Mode::kCompensated) break;
  }
  EXPECT_EQ(out.mode, Mode::kCompensated) << "the warm-up never reached the compensated mode";
  ++j;
  const int end = std::min(n_ticks, j + n_measured);
  {
    AllocationCount count;
    for (; j < end; ++j) {
      const double refine_before = m.state.next_refine_s, alpha_before = m.state.alpha;
      comp.step(m.state, sc.batches[static_cast<std::size_t>(j)], kTick * j, out);
      m.refines += m.state.next_refine_s != refine_before;
      m.alpha_changes += m.state.alpha != alpha_before;
      m.compensated += out.mode == Mode::kCompensated;
      ++m.ticks;
    }
    m.news = count.news();
    m.mallocs = count.mallocs();
  }
  return m;
}

TEST(CompensatorAllocation, TenThousandTicksAfterRecognitionAllocateNothing) {
  const Scenario sc = long_rest_scenario(10000 + 400);
  const Measured m = measure_ticks(config_with(0.5), sc, 10000);
  EXPECT_EQ(m.ticks, 10000);
  EXPECT_EQ(m.news, 0);
  EXPECT_EQ(m.mallocs, 0);
}

TEST(CompensatorAllocation, TenThousandTicksWithPacketsReorderingAndRefinesAllocateNothing) {
  // the same 10,000 ticks with a capacity the rest never fills: the rest of the motion (compensated, with
  // refines of alpha), its end, 95 s of rest, every packet, reordered and duplicated ones included
  CompensatorConfig config = config_with(0.5);
  config.capacity = 12000;
  const Scenario sc = long_rest_scenario(10000 + 400);
  const Measured m = measure_ticks(config, sc, 10000);
  EXPECT_EQ(m.ticks, 10000);
  EXPECT_EQ(m.news, 0);
  EXPECT_EQ(m.mallocs, 0);
  EXPECT_GT(m.compensated, 100);
  EXPECT_GE(m.refines, 4);
  EXPECT_GE(m.alpha_changes, 1);  // a refine moved alpha: the posterior was reset and reconditioned
  EXPECT_GT(m.state.stats.reordered, 1000u);
  EXPECT_GT(m.state.stats.duplicates, 500u);
  EXPECT_EQ(m.state.mode, Mode::kDelayed);  // the motion ended inside the measured ticks
  report("alloc_measured_compensated_ticks", m.compensated);
  report("alloc_measured_refines", m.refines);
  report("alloc_measured_reordered", static_cast<double>(m.state.stats.reordered));
}

TEST(CompensatorAllocation, RecognisingANewMotionAllocatesNothing) {
  // a second motion after the first one ended, recognised inside the measured ticks
  std::mt19937 rng(23);
  const TaskShape up = shape_named("reach_up"), retract = shape_named("retract_up");
  const Variant v = random_variant(rng);
  Scenario sc{Script(pose_at(up, v, 0.0)), {}};
  sc.script.hold(1.0);
  sc.script.motion(up, v);
  sc.script.hold(1.5);
  TaskShape back = retract;
  back.start = sc.script.last().head<3>();
  sc.script.motion(back, Variant{});
  sc.script.hold(2.0);
  const int n_ticks = tick_of(sc.script.duration_s());
  sc.batches = batches(sc.script, constant_delays(sc.script, 0.5), n_ticks);
  const Measured m = measure_ticks(config_with(0.5), sc, n_ticks);
  EXPECT_EQ(m.state.motions, 2u);
  EXPECT_EQ(m.news, 0);
  EXPECT_EQ(m.mallocs, 0);
}

}  // namespace
}  // namespace prescient::compensate
