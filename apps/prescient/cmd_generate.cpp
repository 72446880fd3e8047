// apps/prescient/cmd_generate.cpp: `prescient generate` — the Table I datasets from a human-like motion generator.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "prescient/generate/dataset.hpp"

namespace prescient::cli {

void register_generate(CLI::App& app) {
  struct Args {
    std::string dataset = "all";
    std::string out = "generated";
    std::uint64_t seed = 2023;
    std::string layout = "both";
    double rate_hz = 60.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "generate the paper's datasets (Table I): a 1.75 m operator's whole-body motions (minimum-jerk hand movements\n"
      "through task via-points, trunk lean, squat, CoM shift and head turn, trial-to-trial variability, speed and time\n"
      "warp, Xsens-level noise), written in the Xsens layout (human/: pN.csv segments, N.csv joint angles) and,\n"
      "through `prescient retarget`'s retargeting, in the paper's robot layout (robot/: N.csv, pN.csv, cN.csv at\n"
      "100 Hz) under OUT/<dataset>/{train,test}/{human,robot}/<task>/. The same seed gives the same bytes.");
  cmd->add_option("--dataset", a->dataset, "multiple_tasks, obstacles, goals or all")
      ->check(CLI::IsMember({"all", "multiple_tasks", "obstacles", "goals"}))
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the random streams")->capture_default_str();
  cmd->add_option("--layout", a->layout, "which layouts to write: human, robot or both")
      ->check(CLI::IsMember({"human", "robot", "both"}))
      ->capture_default_str();
  cmd->add_option("--rate-hz", a->rate_hz, "sampling rate of the human layout (a divisor of 300)")
      ->check(CLI::IsMember({10.0, 20.0, 25.0, 30.0, 50.0, 60.0, 75.0, 100.0, 150.0, 300.0}))
      ->capture_default_str();
  cmd->callback([a] {
    generate::GenerateOptions options;
    options.seed = a->seed;
    options.human_rate_hz = a->rate_hz;
    options.layout = a->layout == "human" ? generate::Layout::kHuman
                     : a->layout == "robot" ? generate::Layout::kRobot
                                            : generate::Layout::kBoth;
    const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
    const std::vector<std::string> names =
        a->dataset == "all" ? generate::dataset_names() : std::vector<std::string>{a->dataset};
    for (const std::string& name : names) {
      // per split and task: count and total duration
      std::map<std::pair<std::string, std::string>, std::pair<int, double>> summary;
      generate::generate_dataset(name, options, model, [&](const generate::GeneratedMotion& m) {
        generate::write_motion(a->out, m, options.layout);
        const core::Trajectory& t = m.robot.n_samples() > 0 ? m.robot : m.segments;
        auto& s = summary[{m.split, m.task}];
        s.first += 1;
        s.second += t.duration_s();
      });
      for (const auto& [key, s] : summary) {
        std::fprintf(stderr, "%s/%s/%-20s %2d motions, mean duration %.2f s\n", name.c_str(), key.first.c_str(),
                     key.second.c_str(), s.first, s.second / s.first);
      }
    }
    std::fprintf(stderr, "wrote %s\n", a->out.c_str());
  });
}

}  // namespace prescient::cli
