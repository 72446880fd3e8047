// tests/runtime/operator_node_test.cpp: the operator node against a fake robot on loopback sockets (clock 2 s ahead,
// constant backward delay), and its schedule built alone.
#include "prescient/runtime/operator_node.hpp"

#include <gtest/gtest.h>

#include <poll.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "prescient/core/error.hpp"
#include "prescient/mocap/recording.hpp"
#include "prescient/mocap/stream.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/net/relay.hpp"
#include "prescient/net/udp_socket.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/protocol.hpp"

namespace prescient::runtime {
namespace {

constexpr std::int64_t kRobotOffsetNs = 2'000'000'000;  // the robot's clock runs 2 s ahead of the operator's
constexpr double kBackwardDelayS = 0.2;                 // the fake link's constant backward delay
constexpr double kJitterBufferS = 0.05;

// a motion of n samples at rate_hz: signal j is a ramp j + offset + 0.01 i (distinct everywhere)
core::Motion ramp_motion(const std::string& task, const std::string& id, int n, double rate_hz, double offset) {
  core::Motion m;
  m.task = task;
  m.id = id;
  m.trajectory.source = task + "/" + id + ".csv";
  m.trajectory.names = {"right_hand_x", "right_hand_y", "waist_z"};
  m.trajectory.units = {"m", "m", "m"};
  m.trajectory.time_s.resize(n);
  m.trajectory.values.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    m.trajectory.time_s(i) = i / rate_hz;
    for (int j = 0; j < 3; ++j) m.trajectory.values(i, j) = j + offset + 0.01 * i;
  }
  return m;
}

ScheduleConfig short_schedule() {
  ScheduleConfig c;
  c.lead_s = 0.6;
  c.reposition_s = 0.3;
  c.rest_before_s = 0.2;
  c.rest_after_s = 0.2;
  c.tail_s = 0.8;
  return c;
}

Schedule two_motions() {
  return build_schedule({ramp_motion("reach", "1", 51, 100.0, 0.0), ramp_motion("lift", "2", 21, 50.0, 1.0)},
                        short_schedule());
}

// what the fake robot received
struct ReceivedCommand {
  net::Command command;
  std::int64_t arrival_ns = 0;  // operator (steady) clock
};

// a robot in miniature: decodes commands, answers clock sync on a clock kRobotOffsetNs ahead, sends a state per
// 10 ms (actual = reference = delayed = the newest command) after kBackwardDelayS, records link reports; and, when
// asked, injects forged and garbage datagrams toward the operator
class FakeRobot {
 public:
  // delay_s: how long a state is held before it is sent (the backward delay, when no relay runs)
  FakeRobot(int n_signals, const std::vector<std::uint8_t>& key, double delay_s = kBackwardDelayS)
      : robot_clock_(steady_, kRobotOffsetNs, 0.0), socket_(net::Endpoint{net::kLoopbackAddress, 0}),
        layout_{n_signals}, delay_ns_(std::llround(delay_s * 1e9)) {
    if (!key.empty()) key_.emplace(std::span<const std::uint8_t>(key));
  }
  ~FakeRobot() { stop(); }

  const net::Endpoint& endpoint() const { return socket_.local_endpoint(); }
  const net::SkewedClock& robot_clock() const { return robot_clock_; }

  void start(const net::Endpoint& operator_endpoint, bool inject) {
    operator_ = operator_endpoint;
    inject_ = inject;
    thread_ = std::thread([this] { loop(); });
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

  std::vector<ReceivedCommand> commands;
  std::vector<net::LinkReport> reports;
  std::uint64_t sync_answered = 0, command_rejected = 0, injected_garbage = 0, injected_forged = 0,
                injected_unsigned = 0, injected_replays = 0, injected_commands = 0;

 private:
  void send_state(std::int64_t now) {
    const net::Command& c = commands.back().command;
    net::RobotState s;
    s.sequence = ++state_sequence_;
    s.robot_stamp_ns = robot_clock_.now_ns();
    s.command_sequence = c.sequence;
    s.command_stamp_ns = c.operator_stamp_ns;
    s.command_receive_ns = robot_clock_.at_base(commands.back().arrival_ns);
    s.count = layout_.count();
    for (int i = 0; i < layout_.n_signals; ++i) {
      for (int block : {layout_.actual(), layout_.reference(), layout_.delayed()})
        s.state[static_cast<std::size_t>(block + i)] = c.reference[static_cast<std::size_t>(i)];
    }
    for (int m = 0; m < kMetaCount; ++m) s.state[static_cast<std::size_t>(layout_.meta() + m)] = 0.0;
    s.state[static_cast<std::size_t>(layout_.meta() + kMetaTask)] = -1.0;
    s.state[static_cast<std::size_t>(layout_.meta() + kMetaPhysicsEnd)] = 0.0;
    s.state[static_cast<std::size_t>(layout_.meta() + kMetaCompensatorStart)] = -0.001;
    std::vector<std::uint8_t> bytes(net::kMaxStateBytes);
    bytes.resize(net::encode_state(s, key_ ? &*key_ : nullptr, bytes));
    if (s.sequence % 50 == 10) sent_for_replay_.push_back({now, bytes});
    pending_.push_back({now + delay_ns_, std::move(bytes)});
  }

  void inject(std::int64_t now) {
    // garbage: not a prescient packet, not RTP
    std::vector<std::uint8_t> garbage = {'X', 'Y', 'Z', 'W', 1, 2, 3, 4, 5, 6, 7, 8, 9};
    socket_.send_to(garbage, operator_);
    ++injected_garbage;
    // a well-formed state under another key, and one without a tag: the values would show as 999
    net::RobotState s;
    s.sequence = 1'000'000'000ull + injected_forged;
    s.robot_stamp_ns = robot_clock_.now_ns();
    s.count = layout_.count();
    for (int i = 0; i < layout_.n_signals; ++i) s.state[static_cast<std::size_t>(i)] = 999.0;
    std::array<std::uint8_t, net::kMaxStateBytes> out{};
    net::HmacKey wrong(std::string_view("not the key"));
    socket_.send_to(std::span<const std::uint8_t>(out.data(), net::encode_state(s, &wrong, out)), operator_);
    ++injected_forged;
    s.sequence += 500'000'000ull;
    socket_.send_to(std::span<const std::uint8_t>(out.data(), net::encode_state(s, nullptr, out)), operator_);
    ++injected_unsigned;
    // a command (the operator never receives one)
    net::Command c;
    c.count = 1;
    std::array<std::uint8_t, net::kMaxCommandBytes> cb{};
    socket_.send_to(std::span<const std::uint8_t>(cb.data(), net::encode_command(c, key_ ? &*key_ : nullptr, cb)),
                    operator_);
    ++injected_commands;
    // a replay of a state already delivered
    // (a state delivered for certain: sent well over the backward delay ago)
    if (replayed_ < sent_for_replay_.size() &&
        now - sent_for_replay_[replayed_].first > std::llround((kBackwardDelayS + 0.1) * 1e9)) {
      socket_.send_to(sent_for_replay_[replayed_++].second, operator_);
      ++injected_replays;
    }
  }

  void loop() {
    std::vector<std::uint8_t> buffer(net::kMaxUdpPayloadBytes + 1);
    std::int64_t next_state = steady_.now_ns();
    std::int64_t next_inject = steady_.now_ns() + 1'500'000'000;
    net::ReplayWindow window;
    while (!stop_.load()) {
      pollfd pfd{socket_.native_handle(), POLLIN, 0};
      ::poll(&pfd, 1, 1);
      for (;;) {
        const net::Received r = socket_.try_receive(buffer);
        if (!r.ok()) break;
        const std::int64_t arrival = steady_.now_ns();
        const std::span<const std::uint8_t> dg(buffer.data(), r.size_bytes);
        switch (classify(dg)) {
          case DatagramKind::kCommand: {
            ReceivedCommand rc;
            if (net::decode_command(dg, key_ ? &*key_ : nullptr, &window, rc.command) == net::PacketStatus::kOk) {
              rc.arrival_ns = arrival;
              commands.push_back(rc);
            } else {
              ++command_rejected;
            }
            break;
          }
          case DatagramKind::kSyncRequest: {
            std::array<std::uint8_t, net::kMaxSyncBytes> out{};
            const std::size_t n =
                net::answer_sync_request(dg, robot_clock_.at_base(arrival), robot_clock_, key_ ? &*key_ : nullptr, out);
            if (n > 0) {
              socket_.send_to(std::span<const std::uint8_t>(out.data(), n), r.from);
              ++sync_answered;
            }
            break;
          }
          case DatagramKind::kLinkReport: {
            net::LinkReport report;
            if (net::decode_link_report(dg, key_ ? &*key_ : nullptr, nullptr, report) == net::PacketStatus::kOk)
              reports.push_back(report);
            break;
          }
          default:
            break;
        }
      }
      const std::int64_t now = steady_.now_ns();
      if (now >= next_state) {
        if (!commands.empty()) send_state(now);
        next_state += 10'000'000;
      }
      while (!pending_.empty() && pending_.front().first <= now) {
        socket_.send_to(pending_.front().second, operator_);
        pending_.pop_front();
      }
      if (inject_ && now >= next_inject) {
        inject(now);
        next_inject += 100'000'000;
      }
    }
  }

  net::SteadyClock steady_;
  net::SkewedClock robot_clock_;
  net::UdpSocket socket_;
  StateLayout layout_;
  std::int64_t delay_ns_ = 0;
  std::optional<net::HmacKey> key_;
  net::Endpoint operator_;
  bool inject_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::uint64_t state_sequence_ = 0;
  std::deque<std::pair<std::int64_t, std::vector<std::uint8_t>>> pending_;
  std::vector<std::pair<std::int64_t, std::vector<std::uint8_t>>> sent_for_replay_;  // (made at, bytes)
  std::size_t replayed_ = 0;
};

// one run of the node against the fake robot
struct NodeRun {
  Schedule schedule;
  std::unique_ptr<FakeRobot> robot;
  std::unique_ptr<OperatorNode> node;
  nlohmann::json summary;
};

std::unique_ptr<NodeRun> run_against_fake_robot(const std::vector<std::uint8_t>& key, bool inject) {
  auto run = std::make_unique<NodeRun>();
  run->robot = std::make_unique<FakeRobot>(3, key);
  OperatorConfig config;
  config.listen = net::Endpoint{net::kLoopbackAddress, 0};
  config.relay = run->robot->endpoint();  // no relay: sync and commands straight to the robot
  config.backward_delay_s = kBackwardDelayS;
  config.jitter_buffer_s = kJitterBufferS;
  config.key = key;
  config.progress = false;
  run->node = std::make_unique<OperatorNode>(config, two_motions());
  run->schedule = run->node->schedule();
  run->robot->start(run->node->local_endpoint(), inject);
  std::atomic<bool> stop{false};
  run->node->run(stop);
  run->robot->stop();
  run->summary = run->node->summary();
  return run;
}

class OperatorNodeRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { plain_ = run_against_fake_robot({}, false).release(); }
  static void TearDownTestSuite() {
    delete plain_;
    plain_ = nullptr;
  }
  static NodeRun* plain_;
};
NodeRun* OperatorNodeRun::plain_ = nullptr;

TEST_F(OperatorNodeRun, CommandsArriveAt100HzInSequenceWithTheScheduleValues) {
  const NodeRun& r = *plain_;
  const std::vector<ReceivedCommand>& commands = r.robot->commands;
  const int n_ticks = r.schedule.n_ticks();
  const auto sent = r.summary["commands"]["sent"].get<std::int64_t>();
  const auto missed = r.summary["commands"]["missed_periods"].get<std::int64_t>();
  EXPECT_EQ(sent + missed, n_ticks);
  ASSERT_GE(static_cast<int>(commands.size()), n_ticks * 9 / 10);
  EXPECT_EQ(commands.front().command.sequence, 1u);
  const std::int64_t start = r.node->start_ns();
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const net::Command& c = commands[i].command;
    if (i > 0) {
      ASSERT_GT(c.sequence, commands[i - 1].command.sequence);
    }
    ASSERT_EQ(c.count, 3);
    // the row of the tick the command was stamped in
    const std::int64_t tick = (c.operator_stamp_ns - start) / 10'000'000;
    ASSERT_GE(tick, 0);
    ASSERT_LT(tick, n_ticks);
    for (int j = 0; j < 3; ++j) ASSERT_EQ(c.reference[static_cast<std::size_t>(j)], r.schedule.values(tick, j)) << i;
  }
  const double period_ms = static_cast<double>(commands.back().command.operator_stamp_ns -
                                               commands.front().command.operator_stamp_ns) /
                           static_cast<double>(commands.size() - 1) * 1e-6;
  std::printf("commands: %zu of %d ticks, %lld missed, mean period %.3f ms\n", commands.size(), n_ticks,
              static_cast<long long>(missed), period_ms);
  EXPECT_NEAR(period_ms, 10.0, 1.0);
}

TEST_F(OperatorNodeRun, LogHasOneRowPerPlayedStateWithTheCurrentCommandAndTheMappedStamp) {
  const NodeRun& r = *plain_;
  const OperatorLog& log = r.node->log();
  const auto played = r.summary["jitter_buffer"]["played"].get<int>();
  EXPECT_EQ(log.n_rows(), played);
  EXPECT_EQ(r.summary["states"]["played"].get<int>(), played);
  // states flow from the first command (after the clock sync) to the end: most of the run
  ASSERT_GT(played, r.schedule.n_ticks() / 2);
  EXPECT_EQ(r.summary["jitter_buffer"]["late"].get<int>(), 0);
  const int t = log.column("t_s"), seg = log.column("segment"), motion = log.column("motion");
  const int op0 = log.column("op_right_hand_x"), seen0 = log.column("seen_right_hand_x");
  const int stamp = log.column("robot_stamp_s"), mapped = log.column("stamp_mapped_s");
  const int playout = log.column("playout_s"), arrival = log.column("arrival_s");
  EXPECT_EQ(log.column("op_waist_z"), op0 + 2);
  EXPECT_EQ(log.column("ref_right_hand_x"), seen0 + 3);
  EXPECT_EQ(log.column("del_right_hand_x"), seen0 + 6);
  EXPECT_EQ(log.column("tau_b_s"), seen0 + 9 + kMetaTauB);
  const double start_s = static_cast<double>(r.node->start_ns()) * 1e-9;
  const double playout_delay_s = kBackwardDelayS + kJitterBufferS;
  double worst_command_ticks = 0.0, worst_mapping_ms = 0.0, worst_playout_ms = 0.0;
  for (int row = 0; row < log.n_rows(); ++row) {
    // op_: the schedule's command at the playout instant, within one tick
    const double now_s = log.at(row, t);
    // (a state played in the last milliseconds, after the last tick, shows the last command: still held)
    const int tick = std::min(static_cast<int>(std::floor(now_s * 100.0)), r.schedule.n_ticks() - 1);
    bool matched = false;
    for (int k = std::max(0, tick - 1); k <= std::min(r.schedule.n_ticks() - 1, tick + 1) && !matched; ++k) {
      matched = log.at(row, op0) == r.schedule.values(k, 0) && log.at(row, op0 + 1) == r.schedule.values(k, 1) &&
                log.at(row, op0 + 2) == r.schedule.values(k, 2) &&
                log.at(row, motion) == r.schedule.motion_index[static_cast<std::size_t>(k)] &&
                log.at(row, seg) == static_cast<int>(r.schedule.segment[static_cast<std::size_t>(k)]);
      if (matched) worst_command_ticks = std::max(worst_command_ticks, std::abs(double(k - tick)));
    }
    ASSERT_TRUE(matched) << "row " << row << " at " << now_s << " s";
    // the true operator time of the robot's stamp (the fake robot's clock is the steady clock + 2 s)
    const double true_stamp_s = log.at(row, stamp) - static_cast<double>(kRobotOffsetNs) * 1e-9 - start_s;
    const double mapping_error_ms = (log.at(row, mapped) - true_stamp_s) * 1e3;
    const double playout_error_ms = (log.at(row, playout) - (true_stamp_s + playout_delay_s)) * 1e3;
    worst_mapping_ms = std::max(worst_mapping_ms, std::abs(mapping_error_ms));
    worst_playout_ms = std::max(worst_playout_ms, std::abs(playout_error_ms));
    ASSERT_LT(std::abs(playout_error_ms), 3.0) << "row " << row;
    ASSERT_LE(log.at(row, arrival), log.at(row, playout)) << "row " << row;
    ASSERT_GE(now_s, log.at(row, playout)) << "row " << row;
  }
  std::printf("log: %d rows; op_ within %.0f tick(s) of the schedule at playout; |mapped stamp - truth| <= %.3f ms, "
              "|playout - (true stamp + tau_b,D + d)| <= %.3f ms (robot clock +2 s)\n",
              log.n_rows(), worst_command_ticks, worst_mapping_ms, worst_playout_ms);
  EXPECT_NEAR(r.summary["clock_sync"]["offset_s"].get<double>(), 2.0, 1e-3);
}

TEST_F(OperatorNodeRun, LinkReportsTellTheRobotTheBufferedBackwardDelay) {
  const NodeRun& r = *plain_;
  const std::vector<net::LinkReport>& reports = r.robot->reports;
  const double duration_s = r.schedule.n_ticks() / 100.0;
  ASSERT_GE(static_cast<double>(reports.size()), duration_s / 0.5 - 2.0);
  for (std::size_t i = 0; i < reports.size(); ++i) {
    EXPECT_EQ(reports[i].playout_delay_ns, std::llround((kBackwardDelayS + kJitterBufferS) * 1e9));
    EXPECT_EQ(reports[i].buffer_length_ns, std::llround(kJitterBufferS * 1e9));
    if (i > 0) {
      EXPECT_GT(reports[i].sequence, reports[i - 1].sequence);
    }
  }
  EXPECT_GT(reports.back().frames_played, 0u);
  EXPECT_NEAR(reports.back().tau_b_s(), 0.25, 1e-12);
  std::printf("link reports: %zu over %.1f s, playout delay %.3f s, last: %llu played, transit mean %.4f s\n",
              reports.size(), duration_s, reports.back().tau_b_s(),
              static_cast<unsigned long long>(reports.back().frames_played),
              static_cast<double>(reports.back().transit_mean_ns) * 1e-9);
}

TEST(OperatorNode, ForgedAndGarbageDatagramsAreCountedAndDropped) {
  const std::vector<std::uint8_t> key = parse_hex_key("--key", "00112233445566778899aabbccddeeff");
  const std::unique_ptr<NodeRun> r = run_against_fake_robot(key, true);
  const nlohmann::json& s = r->summary;
  const FakeRobot& robot = *r->robot;
  ASSERT_GT(robot.injected_forged, 10u);
  EXPECT_EQ(robot.command_rejected, 0u);  // the operator's commands carry the right tag
  EXPECT_EQ(s["states"]["rejected"]["bad_hmac"].get<std::uint64_t>(), robot.injected_forged + robot.injected_unsigned);
  EXPECT_EQ(s["states"]["rejected"]["replay"].get<std::uint64_t>(), robot.injected_replays);
  EXPECT_EQ(s["datagrams"]["unknown"].get<std::uint64_t>(), robot.injected_garbage);
  EXPECT_EQ(s["datagrams"]["unexpected_kind"].get<std::uint64_t>(), robot.injected_commands);
  const OperatorLog& log = r->node->log();
  EXPECT_EQ(log.n_rows(), s["jitter_buffer"]["played"].get<int>());
  ASSERT_GT(log.n_rows(), 100);
  const int seen = log.column("seen_right_hand_x"), seq = log.column("state_sequence");
  for (int row = 0; row < log.n_rows(); ++row) {
    ASSERT_NE(log.at(row, seen), 999.0);
    ASSERT_LT(log.at(row, seq), 1e9);
  }
  std::printf("injected %llu forged, %llu unsigned, %llu replays, %llu garbage, %llu commands: all dropped; %d rows\n",
              static_cast<unsigned long long>(robot.injected_forged),
              static_cast<unsigned long long>(robot.injected_unsigned),
              static_cast<unsigned long long>(robot.injected_replays),
              static_cast<unsigned long long>(robot.injected_garbage),
              static_cast<unsigned long long>(robot.injected_commands), log.n_rows());
}

TEST(OperatorNode, ThroughTheRelayCommandsTakeTauFAndStatesPlayAtTheirStampPlusTauBPlusD) {
  // operator -> relay (tau_f,D 0.3 s, sigma 0.02 s; backward 0.2 s; sync packets undelayed) -> fake robot (no delay)
  FakeRobot robot(3, {}, 0.0);
  net::RelayConfig rc;
  rc.to_robot = robot.endpoint();
  rc.link.forward_delay_s = 0.3;
  rc.link.forward_jitter_s = 0.02;
  rc.link.backward_delay_s = kBackwardDelayS;
  net::Relay relay(rc);
  OperatorConfig config;
  config.listen = net::Endpoint{net::kLoopbackAddress, 0};
  config.relay = relay.operator_endpoint();
  config.backward_delay_s = kBackwardDelayS;
  config.jitter_buffer_s = kJitterBufferS;
  config.progress = false;
  OperatorNode node(config, two_motions());
  std::atomic<bool> relay_stop{false}, stop{false};
  std::thread relay_thread([&] { relay.run(relay_stop, 0.0, false); });
  robot.start(relay.robot_endpoint(), false);
  node.run(stop);
  robot.stop();
  relay_stop.store(true);
  relay_thread.join();
  // forward: every command delayed by about tau_f,D (same steady clock on both ends)
  ASSERT_GT(robot.commands.size(), 300u);
  double forward_mean_s = 0.0;
  for (const ReceivedCommand& c : robot.commands)
    forward_mean_s += static_cast<double>(c.arrival_ns - c.command.operator_stamp_ns) * 1e-9;
  forward_mean_s /= static_cast<double>(robot.commands.size());
  EXPECT_NEAR(forward_mean_s, 0.3, 0.02);
  // backward: the sync crossed the relay; states play at their true stamp + tau_b,D + d
  const nlohmann::json s = node.summary();
  EXPECT_NEAR(s["clock_sync"]["offset_s"].get<double>(), 2.0, 2e-3);
  EXPECT_EQ(s["jitter_buffer"]["late"].get<int>(), 0);
  const OperatorLog& log = node.log();
  ASSERT_GT(log.n_rows(), 100);
  const int stamp = log.column("robot_stamp_s"), playout = log.column("playout_s");
  const int round_trip_from = log.column("command_stamp_s"), t = log.column("t_s");
  const double start_s = static_cast<double>(node.start_ns()) * 1e-9;
  double worst_ms = 0.0, round_trip_s = 0.0;
  for (int row = 0; row < log.n_rows(); ++row) {
    const double true_stamp_s = log.at(row, stamp) - static_cast<double>(kRobotOffsetNs) * 1e-9 - start_s;
    worst_ms = std::max(worst_ms, std::abs(log.at(row, playout) - (true_stamp_s + 0.25)) * 1e3);
    round_trip_s += log.at(row, t) - log.at(row, round_trip_from);
  }
  round_trip_s /= log.n_rows();
  EXPECT_LT(worst_ms, 3.0);
  // a state answers the newest command the robot had: tau_f + tau_b,D + d, plus up to a state period
  EXPECT_NEAR(round_trip_s, 0.3 + 0.25, 0.03);
  std::printf("through the relay: forward %.4f s, %d rows, |playout - (true stamp + 0.25 s)| <= %.3f ms, round trip "
              "%.4f s, sync offset %.6f s\n",
              forward_mean_s, log.n_rows(), worst_ms, round_trip_s, s["clock_sync"]["offset_s"].get<double>());
}

TEST(OperatorNode, LiveMvnFramesAreRetargetedAndCommandedInOrder) {
  // 60 frames of p1.csv streamed as MVN datagrams at 60 Hz to the node's live input
  const mocap::Recording recording =
      mocap::load_recording(std::string(PRESCIENT_SOURCE_DIR) + "/data/putaside_box/p1.csv", 60.0);
  mocap::StreamOptions options;
  options.max_frames = 60;
  const int n = static_cast<int>(retarget::reference_signal_names().size());
  // what the node should command: each frame as the stream carries it (float32), retargeted from frame 0
  const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
  retarget::RetargetState rs = retarget::make_retarget_state();
  std::vector<std::vector<double>> expected;
  for (int k = 0; k < 60; ++k) {
    mocap::BodyFrame frame;
    mocap::read_stream_frame(recording, options, k, frame);
    frame = mocap::round_to_float32(frame);
    retarget::BodyPose pose;
    pose.position_m = frame.segment_position_m;
    pose.orientation_wxyz = frame.segment_orientation_wxyz;
    std::vector<double> row(static_cast<std::size_t>(n));
    retarget::write_reference(retarget::retarget_step(model, rs, pose), row);
    expected.push_back(row);
  }
  FakeRobot robot(n, {});
  OperatorConfig config;
  config.listen = net::Endpoint{net::kLoopbackAddress, 0};
  config.relay = robot.endpoint();
  config.backward_delay_s = kBackwardDelayS;
  config.jitter_buffer_s = kJitterBufferS;
  config.tail_s = 0.3;
  config.progress = false;
  config.live = LiveMvnConfig{net::Endpoint{net::kLoopbackAddress, 0}, 0.0, 0.3, 60.0};
  OperatorNode node(config, Schedule{});
  robot.start(node.local_endpoint(), false);
  std::atomic<bool> stop{false};
  std::thread streamer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    net::UdpSocket socket(net::Endpoint{net::kLoopbackAddress, 0});
    mocap::MonotonicClock clock;
    mocap::stream_recording(recording, options, socket, node.mvn_endpoint(), clock);
  });
  node.run(stop);
  streamer.join();
  robot.stop();
  ASSERT_GT(robot.commands.size(), 60u);
  int frame = 0, distinct = 1;
  for (std::size_t i = 0; i < robot.commands.size(); ++i) {
    const net::Command& c = robot.commands[i].command;
    ASSERT_EQ(c.count, n);
    const auto equals = [&](int k) {
      return std::equal(c.reference.begin(), c.reference.begin() + n, expected[static_cast<std::size_t>(k)].begin());
    };
    if (i == 0) {
      while (frame < 60 && !equals(frame)) ++frame;
      ASSERT_LE(frame, 1) << "the first command is not the first frame";
      continue;
    }
    if (equals(frame)) continue;
    int next = frame + 1;
    while (next < 60 && !equals(next)) ++next;
    ASSERT_LT(next, 60) << "command " << i << " is no later frame's reference";
    frame = next;
    ++distinct;
  }
  EXPECT_EQ(frame, 59);
  EXPECT_GE(distinct, 50);
  const nlohmann::json s = node.summary();
  EXPECT_EQ(s["live"]["frames"].get<int>(), 60);
  std::printf("live: 60 frames streamed, %zu commands, %d distinct frames commanded in order, capture -> send mean "
              "%.3f ms\n", robot.commands.size(), distinct,
              s["latency_s"]["capture_to_send"]["mean"].get<double>() * 1e3);
}

TEST(OperatorNode, OutputsAreOneCsvRowPerStateAndTheSummary) {
  const std::unique_ptr<NodeRun> r = run_against_fake_robot({}, false);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("prescient_operator_test_" + std::to_string(::getpid()));
  r->node->write_outputs(dir);
  std::ifstream csv(dir / "operator_log.csv");
  std::string header, line;
  ASSERT_TRUE(std::getline(csv, header));
  EXPECT_EQ(header.rfind("t_s,motion,segment,motion_t_s,op_right_hand_x,", 0), 0u) << header;
  int rows = 0;
  bool saw_motion = false;
  while (std::getline(csv, line)) {
    ++rows;
    saw_motion = saw_motion || line.find(",motion,") != std::string::npos;
  }
  EXPECT_EQ(rows, r->node->log().n_rows());
  EXPECT_TRUE(saw_motion);
  std::ifstream json(dir / "operator_summary.json");
  const nlohmann::json j = nlohmann::json::parse(json);
  EXPECT_EQ(j["schedule"]["motions"].size(), 2u);
  EXPECT_EQ(j["schedule"]["motions"][1]["task"], "lift");
  EXPECT_EQ(j["log_rows"].get<int>(), rows);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------------------------
// the schedule alone

TEST(BuildSchedule, LeadThenRepositionRestsMotionAndTailInOrder) {
  const Schedule s = two_motions();
  // 60 lead + (30 + 20 + 51 + 20) + (30 + 20 + 41 + 20) + 80 tail (motion b: 0.4 s at 50 Hz, resampled to 100 Hz)
  ASSERT_EQ(s.n_ticks(), 60 + 121 + 111 + 80);
  ASSERT_EQ(s.motions.size(), 2u);
  const ScheduleEntry& a = s.motions[0];
  const ScheduleEntry& b = s.motions[1];
  EXPECT_EQ(a.motion_first_tick, 60 + 30 + 20);
  EXPECT_EQ(a.motion_last_tick, a.motion_first_tick + 50);
  EXPECT_EQ(b.first_tick, a.last_tick + 1);
  EXPECT_EQ(b.motion_first_tick, b.first_tick + 50);
  EXPECT_EQ(b.motion_last_tick - b.motion_first_tick, 40);
  EXPECT_EQ(s.segment[0], Segment::kLead);
  EXPECT_EQ(s.segment[static_cast<std::size_t>(a.motion_first_tick)], Segment::kMotion);
  EXPECT_EQ(s.segment.back(), Segment::kTail);
  EXPECT_DOUBLE_EQ(s.motion_time_s[static_cast<std::size_t>(a.motion_first_tick)], 0.0);
  EXPECT_DOUBLE_EQ(s.motion_time_s[0], -1.1);
  // motion rows are the motion's samples; the reposition ends on the next motion's first sample, min-jerk
  EXPECT_DOUBLE_EQ(s.values(a.motion_first_tick + 7, 1), 1.0 + 0.07);
  EXPECT_DOUBLE_EQ(s.values(b.motion_first_tick - 21, 0), 1.0);        // last reposition tick
  EXPECT_DOUBLE_EQ(s.values(b.first_tick - 1, 0), 0.5);                // rest after motion a: its last sample
  const double mid = s.values(b.first_tick + 14, 0);                   // s = 15/30: min-jerk 0.5
  EXPECT_NEAR(mid, 0.5 + 0.5 * 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.values(s.n_ticks() - 1, 2), 2.0 + 1.0 + 0.2);     // tail: the last sample of motion b
}

TEST(BuildSchedule, RefusesMotionsItCannotCommand) {
  core::Motion wide = ramp_motion("t", "1", 5, 100.0, 0.0);
  wide.trajectory.names.clear();
  wide.trajectory.values.resize(5, net::kMaxCommandValues + 1);
  wide.trajectory.values.setZero();
  for (int j = 0; j <= net::kMaxCommandValues; ++j) wide.trajectory.names.push_back("s" + std::to_string(j));
  EXPECT_THROW(build_schedule({wide}, short_schedule()), core::InputError);
  core::Motion a = ramp_motion("t", "1", 5, 100.0, 0.0), b = ramp_motion("t", "2", 5, 100.0, 0.0);
  b.trajectory.names[1] = "other";
  EXPECT_THROW(build_schedule({a, b}, short_schedule()), core::InputError);
  b = ramp_motion("t", "2", 5, 100.0, 0.0);
  b.trajectory.values(3, 2) = std::nan("");
  try {
    build_schedule({a, b}, short_schedule());
    FAIL() << "a NaN was scheduled";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t/2.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sample 4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("column 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(build_schedule({}, short_schedule()), core::InputError);
}

TEST(SelectMotions, ByTaskSlashIdOrIdInTheGivenOrderThenTheFirstN) {
  const std::vector<core::Motion> all = {ramp_motion("a", "1", 3, 100.0, 0.0), ramp_motion("a", "2", 3, 100.0, 0.0),
                                         ramp_motion("b", "1", 3, 100.0, 0.0)};
  std::vector<core::Motion> s = select_motions(all, {"b/1", "2"}, 0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].task, "b");
  EXPECT_EQ(s[1].id, "2");
  EXPECT_EQ(select_motions(all, {}, 2).size(), 2u);
  EXPECT_THROW(select_motions(all, {"c/9"}, 0), core::InputError);
}

TEST(ParseHexKey, EvenHexDigitsOnly) {
  EXPECT_EQ(parse_hex_key("--key", "00ff10"), (std::vector<std::uint8_t>{0x00, 0xff, 0x10}));
  EXPECT_THROW(parse_hex_key("--key", "abc"), core::InputError);
  EXPECT_THROW(parse_hex_key("--key", "zz"), core::InputError);
  EXPECT_THROW(parse_hex_key("--key", ""), core::InputError);
}

}  // namespace
}  // namespace prescient::runtime
