// apps/prescient/commands.hpp: the subcommands of the prescient CLI, one file each (cmd_<name>.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace prescient::cli {

// each registers its subcommand (options and callback) on the root app
void register_train(CLI::App& app);
void register_predict(CLI::App& app);
void register_eval(CLI::App& app);
void register_bench(CLI::App& app);
void register_replay(CLI::App& app);
void register_qp_solve(CLI::App& app);
void register_mocap_stream(CLI::App& app);
void register_mocap_receive(CLI::App& app);
void register_retarget(CLI::App& app);
void register_generate(CLI::App& app);
void register_plot(CLI::App& app);
void register_relay(CLI::App& app);
void register_clock_sync(CLI::App& app);
void register_sim(CLI::App& app);
void register_robot(CLI::App& app);
void register_operator(CLI::App& app);
void register_demo(CLI::App& app);
// `eval lstm`, on the `eval` subcommand (cmd_eval_lstm.cpp; says so when the build has no LSTM)
void register_eval_lstm(CLI::App& eval);
// further subcommands register here

}  // namespace prescient::cli
