// tests/runtime/robot_node_test.cpp: the robot process on a real loopback socket, against a scripted operator
// whose clock is 3 s off: it engages smoothly, tracks, holds when the commands stop, rejects forged packets, and
// its 100 Hz state stream carries what it did.
#include "prescient/runtime/robot_node.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "prescient/io/dataset.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/promp/task_library.hpp"
#include "prescient/wbc/tick.hpp"

namespace prescient::runtime {
namespace {

const promp::TaskLibrary& bottle_library() {
  static const promp::TaskLibrary library = [] {
    const auto motions = io::load_dataset(std::string(PRESCIENT_DATA_DIR) +
                                            "/generated/multiple_tasks/train/robot/bottle_table");
    return promp::train(motions, promp::TrainOptions{});
  }();
  return library;
}

// the robot log replayed through a fresh robot tick (wbc::tick, the one the robot process ran): every tick's joint
// commands and supervised reference must come out the same, bit for bit; returns the ticks compared
int replay_log_through_the_tick(const std::filesystem::path& log_path, const promp::TaskLibrary& library,
                                const RobotNodeConfig& cfg) {
  std::ifstream in(log_path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
    b = std::min(line.find(',', a), line.size());
    header.push_back(line.substr(a, b - a));
  }
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<std::size_t>(it - header.begin());
  };
  const int n = library.n_signals();
  const std::string first_signal = library.tasks.front().signals.front();
  const std::size_t now_c = column("now_s"), alive_c = column("alive"), since_c = column("since_last_s"),
                    desired_c = column("desired_" + first_signal), delayed_c = column("delayed_" + first_signal),
                    ref_c = column("ref_" + first_signal), q_c = column(std::string("q_cmd_") + std::string(sim::kJointNames[0]));
  sim::Plant plant;
  wbc::WholeBodyController controller(plant.model(), cfg.controller);
  const wbc::RobotModel model(plant, controller, promp::signal_layout(library), cfg.tick);
  wbc::RobotData data(model, plant, controller);
  wbc::TickOutput out = wbc::make_tick_output(model);
  Eigen::VectorXd desired(n), delayed(n);
  int ticks = 0;
  std::vector<double> cells;
  while (std::getline(in, line)) {
    cells.clear();
    for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
      b = std::min(line.find(',', a), line.size());
      cells.push_back(std::strtod(line.c_str() + a, nullptr));  // words (safety, mode) read as 0, unused
    }
    EXPECT_EQ(cells.size(), header.size());
    for (int c = 0; c < n; ++c) {
      desired(c) = cells[desired_c + static_cast<std::size_t>(c)];
      delayed(c) = cells[delayed_c + static_cast<std::size_t>(c)];
    }
    wbc::TickInput tick_in;
    tick_in.now_s = cells[now_c];
    tick_in.commands_alive = cells[alive_c] != 0.0;
    tick_in.since_last_command_s = cells[since_c];
    tick_in.desired = &desired;
    tick_in.delayed = &delayed;
    wbc::tick(model, data, tick_in, out);
    for (int c = 0; c < n; ++c)
      if (out.reference(c) != cells[ref_c + static_cast<std::size_t>(c)]) {
        ADD_FAILURE() << "tick " << ticks << ": reference " << c << " differs";
        return ticks;
      }
    for (int j = 0; j < sim::kJointCount; ++j)
      if (controller.joint_command_rad()(j) != cells[q_c + static_cast<std::size_t>(j)]) {
        ADD_FAILURE() << "tick " << ticks << ": joint command " << sim::kJointNames[j] << " differs";
        return ticks;
      }
    ++ticks;
  }
  return ticks;
}

struct Seen {
  double t_s;  // operator clock, since the start
  SafetyState safety;
  double actual_x, reference_x;
};

TEST(RobotNodeLoopback, EngagesTracksHoldsAndRejectsForgeries) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "prescient_robot_node_test";
  std::filesystem::create_directories(dir);
  const std::string key_path = (dir / "key").string();
  { std::ofstream(key_path) << "a pre-shared key of the test"; }
  net::HmacKey key = net::load_hmac_key(key_path);
  net::HmacKey forger(std::string_view("not the key"));

  net::UdpSocket op(net::Endpoint{net::kLoopbackAddress, 0});
  RobotNodeConfig cfg;
  cfg.listen = {net::kLoopbackAddress, 0};
  cfg.peer = op.local_endpoint();
  cfg.key_file = key_path;
  cfg.compensate = false;
  cfg.render = false;
  cfg.duration_s = 7.0;
  cfg.tick.engage_s = 1.0;
  cfg.tick.hold_after_s = 0.25;
  cfg.tick.return_after_s = 60.0;
  cfg.realtime_priority = false;
  cfg.controller.qp.time_budget_us = 0.0;  // a loaded machine must not hold a command the replay below would not
  cfg.log_path = (dir / "robot_log.csv").string();
  const promp::TaskLibrary& library = bottle_library();
  const int n = library.n_signals();
  const int rx = [&] {
    const auto& s = library.tasks.front().signals;
    return static_cast<int>(std::find(s.begin(), s.end(), "right_hand_x") - s.begin());
  }();
  ASSERT_LT(rx, n);
  RobotNode node(library, cfg);
  const net::Endpoint robot = node.local_endpoint();
  std::atomic<bool> stop{false};
  RobotReport report;
  std::thread robot_thread([&] { report = node.run(stop); });

  // the operator: a clock 3 s ahead, sync answered, commands = the robot's home + 4 cm forward for the right hand
  net::SteadyClock steady;
  net::SkewedClock clock(steady, 3'000'000'000LL, 0.0);
  const std::int64_t start = clock.now_ns();
  std::vector<Seen> seen;
  std::vector<std::uint8_t> buf(net::kMaxUdpPayloadBytes), out(net::kMaxStateBytes);
  std::array<std::uint8_t, net::kMaxSyncBytes> sync{};
  net::RobotState state;
  net::ReplayWindow window;
  Eigen::VectorXd base;
  std::uint64_t sequence = 0, forged = 0;
  std::int64_t next_command = start;
  const StateLayout layout{n};
  while (clock.now_ns() - start < 6'500'000'000LL) {
    const std::int64_t now = clock.now_ns();
    const double t = static_cast<double>(now - start) * 1e-9;
    if (now >= next_command && base.size() == n && t < 4.0) {
      net::Command c;
      c.sequence = ++sequence;
      c.operator_stamp_ns = now;
      c.count = n;
      for (int i = 0; i < n; ++i) c.reference[static_cast<std::size_t>(i)] = base(i) + (i == rx ? 0.04 : 0.0);
      op.send_to(std::span(out.data(), net::encode_command(c, &key, out)), robot);
      if (sequence % 10 == 0) {  // a forgery: same shape, a sequence ahead, the wrong key
        c.sequence += 1000;
        c.reference[static_cast<std::size_t>(rx)] += 0.3;
        op.send_to(std::span(out.data(), net::encode_command(c, &forger, out)), robot);
        ++forged;
      }
      next_command += 10'000'000;
    }
    const net::Received r = op.receive(buf, std::chrono::milliseconds(2));
    if (!r.ok()) continue;
    const std::span<const std::uint8_t> d(buf.data(), r.size_bytes);
    const DatagramKind kind = classify(d);
    if (kind == DatagramKind::kSyncRequest) {
      const std::size_t len = net::answer_sync_request(d, clock.now_ns(), clock, &key, sync);
      if (len > 0) op.send_to(std::span(sync.data(), len), r.from);
    } else if (kind == DatagramKind::kState) {
      const net::PacketStatus st = net::decode_state(d, &key, &window, state);
      if (st != net::PacketStatus::kOk) continue;
      ASSERT_EQ(state.count, layout.count());
      if (base.size() == 0) base = Eigen::Map<const Eigen::VectorXd>(state.state.data() + layout.actual(), n);
      seen.push_back({t, static_cast<SafetyState>(static_cast<int>(state.state[layout.meta() + kMetaSafety])),
                      state.state[static_cast<std::size_t>(layout.actual() + rx)],
                      state.state[static_cast<std::size_t>(layout.reference() + rx)]});
    }
  }
  stop.store(true);
  robot_thread.join();

  ASSERT_GT(seen.size(), 500u);  // 100 Hz for ~6.5 s
  // engaged without a jump: the reference moves from home to +4 cm in steps of at most 1.5 x 4 cm / 100 ticks
  double max_ref_step = 0.0;
  bool tracked = false, held = false;
  double tracking_error = 0.0, moved = 1.0;
  for (std::size_t i = 1; i < seen.size(); ++i) {
    max_ref_step = std::max(max_ref_step, std::abs(seen[i].reference_x - seen[i - 1].reference_x));
    if (seen[i].safety == SafetyState::kTracking && seen[i].t_s > 3.0 && seen[i].t_s < 4.0) {
      tracked = true;
      tracking_error = std::max(tracking_error, std::abs(seen[i].actual_x - (base(rx) + 0.04)));
      moved = std::min(moved, seen[i].actual_x - base(rx));
    }
    if (seen[i].t_s > 4.6) held = held || seen[i].safety == SafetyState::kHolding;
  }
  EXPECT_TRUE(tracked);
  EXPECT_TRUE(held);
  EXPECT_LT(max_ref_step, 1.5 * 0.04 / 100.0 + 1e-6);
  // the hand went forward: the 32 joint-posture references of this layout stay at home and pull the arm back
  // (w_arms 0.11 against the hands' 1), so it settles short of the full 4 cm
  EXPECT_GT(moved, 0.015);
  EXPECT_LT(tracking_error, 0.025);
  // the reference never took a forged value (+30 cm)
  for (const Seen& s : seen) EXPECT_LT(s.reference_x, base(rx) + 0.05);
  EXPECT_EQ(report.command_rejected[static_cast<std::size_t>(net::PacketStatus::kBadHmac)], forged);
  EXPECT_GE(report.commands_accepted, sequence - 5);
  EXPECT_GT(report.sync_samples, 10u);
  EXPECT_NEAR(report.clock_offset_s, 3.0, 0.005);  // operator clock - robot clock
  EXPECT_FALSE(report.fell);
  EXPECT_GT(report.ticks, 600u);
  // the log holds every tick, and replayed through the tick it gives the same joint commands bit for bit
  EXPECT_EQ(report.log_records_dropped, 0u);
  EXPECT_EQ(replay_log_through_the_tick(cfg.log_path, library, cfg), static_cast<int>(report.ticks));
  std::printf("[ figures ] ticks %llu, misses %llu, work p99 %.3f ms, max ref step %.5f m, tracking error %.4f m, moved %.4f m\n",
              static_cast<unsigned long long>(report.ticks), static_cast<unsigned long long>(report.deadline_misses),
              report.tick_work_s.to_json().value("p99", 0.0) * 1e3, max_ref_step, tracking_error, moved);
}

}  // namespace
}  // namespace prescient::runtime
