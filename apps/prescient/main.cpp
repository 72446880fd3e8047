// apps/prescient/main.cpp: the prescient command-line tool; each subcommand is a thin layer over the library.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "prescient/core/error.hpp"
#include "prescient/runtime/process.hpp"

int main(int argc, char** argv) {
  prescient::runtime::follow_parent_death();  // started by `prescient demo`: stop when it dies
  CLI::App app{
      "prescient: prescient teleoperation of humanoid robots (Penco, Mouret, Ivaldi, Humanoids 2023).\n"
      "The robot executes the operator's commands before it receives them: ProMPs learned per task recognise\n"
      "the motion from delayed observations, are conditioned on every new via-point and anticipate the round\n"
      "trip. Run 'prescient <subcommand> --help' for each tool."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "prescient 0.1.0");
  prescient::cli::register_train(app);
  prescient::cli::register_predict(app);
  prescient::cli::register_eval(app);
  prescient::cli::register_bench(app);
  prescient::cli::register_replay(app);
  // further subcommands register here
  prescient::cli::register_retarget(app);
  prescient::cli::register_generate(app);
  prescient::cli::register_plot(app);
  prescient::cli::register_mocap_stream(app);
  prescient::cli::register_mocap_receive(app);
  prescient::cli::register_qp_solve(app);
  prescient::cli::register_relay(app);
  prescient::cli::register_clock_sync(app);
  prescient::cli::register_sim(app);
  prescient::cli::register_robot(app);
  prescient::cli::register_operator(app);
  prescient::cli::register_demo(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const prescient::core::InputError& e) {
    std::fprintf(stderr, "prescient: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "prescient: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
