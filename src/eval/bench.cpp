// eval/bench.cpp: ProMP engine benchmarks on synthetic tasks and on the shipped PutasideBox recordings.
#include "prescient/eval/bench.hpp"

#include <cmath>
#include <random>
#include <string>

#include "prescient/io/dataset.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::eval {
namespace {

// a synthetic task: n_signals smooth signals, n_demos demonstrations of random durations
std::vector<core::Motion> synthetic_motions(const std::string& task, int n_signals, int n_demos, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<core::Motion> motions;
  const double shape = u(rng);
  for (int d = 0; d < n_demos; ++d) {
    core::Motion m;
    m.task = task;
    m.id = std::to_string(d + 1);
    const double duration = 4.0 * (1.0 + 0.2 * u(rng));
    const int n = static_cast<int>(duration * 100.0);
    m.trajectory.source = task + "/" + m.id;
    m.trajectory.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, duration);
    m.trajectory.values.resize(n, n_signals);
    for (int s = 0; s < n_signals; ++s) {
      m.trajectory.names.push_back("s" + std::to_string(s));
      m.trajectory.units.push_back("m");
      const double amp = 0.3 * (1.0 + 0.1 * u(rng)), freq = 1.0 + 0.3 * shape + 0.05 * s;
      for (int i = 0; i < n; ++i) {
        const double v = static_cast<double>(i) / (n - 1);
        m.trajectory.values(i, s) = amp * std::sin(3.14159 * freq * v + 0.1 * s) + 0.02 * u(rng);
      }
    }
    motions.push_back(std::move(m));
  }
  return motions;
}

}  // namespace

std::vector<core::BenchRecord> run_promp_benchmarks(bool quick) {
  std::vector<core::BenchRecord> out;
  std::mt19937 rng(7);
  const int reps = quick ? 200 : 20000;

  // one conditioning tick: 20 signals, K = 30, one new observation each
  promp::TrainOptions options;
  options.basis.n_basis = 30;
  options.basis.width = 0.04;
  const std::vector<core::Motion> demos = synthetic_motions("bench", 20, 6, rng);
  const promp::TaskLibrary library = promp::train(demos, options);
  const promp::TaskModel& task = library.tasks.front();
  promp::TaskPosterior posterior = promp::make_task_posterior(task);
  int tick = 0;
  out.push_back(core::measure("condition_tick_20x30", reps, [&] {
    if (++tick % 400 == 0) promp::reset(task, posterior);
    promp::Observation o;
    o.phase = (tick % 400) / 400.0;
    for (std::size_t s = 0; s < task.promps.size(); ++s) {
      o.value = 0.1 * std::sin(o.phase * 3.0 + static_cast<double>(s));
      promp::condition(task.promps[s], posterior.signals[s], o);
    }
  }, 10, "one new observation conditioned into 20 signal posteriors, K = 30 (Potter square-root update)"));

  // the batch formula re-solved from scratch at 300 observations (what an incremental tick replaces)
  std::vector<promp::Observation> obs(300);
  for (int i = 0; i < 300; ++i) obs[static_cast<std::size_t>(i)] = {i / 300.0, 0.1 * std::sin(i / 30.0), 0, 1.0, -1.0};
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  promp::TaskPosterior prior_state = promp::make_task_posterior(task);
  out.push_back(core::measure("batch_condition_300x20x30", quick ? 5 : 100, [&] {
    for (std::size_t s = 0; s < task.promps.size(); ++s)
      promp::condition_batch(task.promps[s], prior_state.signals[s], obs, mean, cov);
  }, 2, "the batch formula (S20-S22) at 300 observations for 20 signals, K = 30, from the prior"));

  // recognition over 10 tasks x 10 speed factors (S17, S18), 50 observations of 20 signals
  std::vector<core::Motion> many;
  for (int k = 0; k < 10; ++k) {
    auto m = synthetic_motions("task" + std::to_string(k), 20, 10, rng);
    many.insert(many.end(), m.begin(), m.end());
  }
  options.basis.n_basis = 20;
  const promp::TaskLibrary ten = promp::train(many, options);
  const core::Trajectory& probe = many[3].trajectory;
  const Eigen::VectorXd t_rel = probe.time_s.array() - probe.time_s(0);
  promp::RecognitionOptions discrete;
  discrete.continuous_alpha = false;
  out.push_back(core::measure("recognition_10tasks_10alphas", quick ? 5 : 500, [&] {
    promp::recognise(ten, t_rel, probe.values, 50, discrete);
  }, 2, "S17 over 10 tasks, each at its 10 demonstrated speed factors (S18), 50 observations x 20 signals"));

  // training time per task: 6 demonstrations of 20 signals at 100 Hz, K = 30
  options.basis.n_basis = 30;
  std::vector<const core::Motion*> six;
  for (const core::Motion& m : demos) six.push_back(&m);
  out.push_back(core::measure("train_task_20x30", quick ? 3 : 50, [&] { promp::train_task("bench", six, options); }, 1,
                              "learning one task: 6 demonstrations x 20 signals x ~400 samples, K = 30"));

  // the PutasideBox right hand: trained on recordings 2-7, recording 1 at half motion, one new observation:
  // the new posterior of the three axes and the predicted sample 1 s ahead
  const std::vector<core::Motion> box = io::load_dataset(std::string(PRESCIENT_DATA_DIR) + "/putaside_box");
  std::vector<core::Motion> train;
  for (auto it = box.begin() + 1; it != box.end(); ++it) {
    core::Motion c = *it;
    c.trajectory = core::select(it->trajectory, {"right_hand_x", "right_hand_y", "right_hand_z"});
    train.push_back(std::move(c));
  }
  const promp::TaskLibrary hands = promp::train(train, promp::TrainOptions{});
  const promp::TaskModel& hand = hands.tasks.front();
  const core::Trajectory test = core::select(box.front().trajectory, hand.signals);
  const Eigen::VectorXd tt = test.time_s.array() - test.time_s(0);
  const int half = test.n_samples() / 2;
  const promp::Recognition r = promp::recognise(hands, tt, test.values, half, promp::RecognitionOptions{});
  promp::TaskPosterior hp = promp::make_task_posterior(hand);
  promp::condition_rows(hand, hp, r.alpha, tt, test.values, 0, half);
  Eigen::VectorXd scratch(hand.promps.front().basis.n_basis);
  double sink = 0.0;
  int j = 0;
  out.push_back(core::measure("putaside_hand_update", reps, [&] {
    const int i = half + (j++ % 20);
    promp::Observation o;
    o.phase = promp::phase_of(hand, r.alpha, tt(i));
    const double ahead = promp::phase_of(hand, r.alpha, tt(i) + 1.0);
    for (std::size_t s = 0; s < 3; ++s) {
      o.value = test.values(i, static_cast<Eigen::Index>(s));
      promp::condition(hand.promps[s], hp.signals[s], o);
      sink += promp::mean_at(hp.signals[s], hand.promps[s].basis, ahead, scratch);
    }
  }, 10, "PutasideBox right hand at half motion: one new observation into x/y/z and the sample 1 s ahead"));
  if (!std::isfinite(sink)) out.back().note += " (non-finite prediction!)";
  return out;
}

}  // namespace prescient::eval
