// scripts/mvn_side_by_side.cpp: the harness of scripts/mvn_side_by_side.sh, compiled there against Xsens' own MVN
// stream parser (the xsens_mvn_sdk of Xsens' xsens_mvn_ros2 driver, fetched beside the project, never part of it).
// It uses nothing of prescient: what it knows of the protocol is its own writer below, laid out from the MVN
// network streaming specification, and Xsens' ParserManager.
//
//   listen PORT FORWARD_PORT IDLE_S THEIRS   receive datagrams (e.g. from `prescient mocap-stream`), decode each with
//                                            Xsens' parser into THEIRS, forward it as is to 127.0.0.1:FORWARD_PORT
//                                            (`prescient mocap-receive`); stop IDLE_S after the last one
//   send LAYOUT FRAMES PORT THEIRS           write FRAMES samples in LAYOUT (below) field by field, check that Xsens'
//                                            parser reads each datagram as meant, write its decoding to THEIRS and
//                                            send the datagrams to 127.0.0.1:PORT
//   compare THEIRS OURS [TIME_CODE]          compare Xsens' decoding, sample by sample, with the frames prescient
//                                            wrote (mocap-receive --out OURS, with --expect-joints): every pose
//                                            value, joint angle and time code; TIME_CODE "since-start" also checks
//                                            that time codes are round(1000 k / 60) ms for sample k
//
// Layouts (send): current, ergonomic-joints (MXTP20 with 28 items), legacy-header (bytes 17-23 zero), legacy-ergonomic,
// finger-part (MXTP02 body 0x00 then 40 finger segments 0x81, declared), legacy-props (legacy header, body then 4
// props), time-of-day (time codes since midnight, across midnight), mixed (sample k in the (k mod 7)-th of these).
//
// Xsens' QuaternionDatagram multiplies each quaternion component by 180/pi (its rad2Deg macro): quaternions are
// compared after the same conversion, float(double(q) * 180 / pi), every other value as the float on the wire.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "xsens_mvn_sdk/parsermanager.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

// the 22 joints of the MVN body as (parent, child) segment IDs, then the 6 ergonomic pairs newer MVN versions append
constexpr std::array<std::array<int, 2>, 28> kPairs = {{
    {1, 2},   {2, 3},   {3, 4},   {4, 5},   {5, 6},   {6, 7},   {5, 8},   {8, 9},   {9, 10},  {10, 11},
    {5, 12},  {12, 13}, {13, 14}, {14, 15}, {1, 16},  {16, 17}, {17, 18}, {18, 19}, {1, 20},  {20, 21},
    {21, 22}, {22, 23}, {5, 7},   {5, 13},  {5, 9},   {1, 5},   {1, 1},   {1, 5}}};

float as_xsens_quaternion(float q) { return static_cast<float>(static_cast<double>(q) * 180.0 / M_PI); }

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "mvn_side_by_side: %s\n", what.c_str());
  std::exit(2);
}

// --- one sample's values, and the datagrams of a layout, written from the specification ----------------------

struct Sample {
  std::uint32_t counter = 0, time_code_ms = 0;
  std::array<std::array<float, 7>, 23> pose{};  // x, y, z, qw, qx, qy, qz
  std::array<std::array<float, 3>, 28> joints{};
  std::array<float, 3> com{};
};

// deterministic, varied values: positions within 2 m, unit quaternions, angles within 180 deg
Sample make_sample(std::uint32_t k, std::uint32_t time_code_ms) {
  Sample s;
  s.counter = k;
  s.time_code_ms = time_code_ms;
  for (int i = 0; i < 23; ++i) {
    const double t = 0.05 * k + 0.3 * i;
    double q[4] = {std::cos(t), 0.5 * std::sin(t), -0.3 * std::cos(2 * t), 0.2 * std::sin(3 * t)};
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    s.pose[i] = {static_cast<float>(std::sin(t)), static_cast<float>(0.5 * std::cos(t)),
                 static_cast<float>(1.0 + 0.1 * i), static_cast<float>(q[0] / n), static_cast<float>(q[1] / n),
                 static_cast<float>(q[2] / n), static_cast<float>(q[3] / n)};
  }
  for (int j = 0; j < 28; ++j) {
    const double t = 0.07 * k + 0.11 * j;
    s.joints[j] = {static_cast<float>(90 * std::sin(t)), static_cast<float>(-45 * std::cos(t)),
                   static_cast<float>(170 * std::sin(2 * t))};
  }
  s.com = {static_cast<float>(0.1 * std::sin(0.02 * k)), 0.05f, 0.95f};
  return s;
}

struct Header {
  int type = 2;
  std::uint8_t datagram_counter = 0x80;
  bool legacy = false;
  std::uint8_t props = 0, fingers = 0;
};

class Writer {
 public:
  Writer(const Sample& s, const Header& h) : s_(s), h_(h) {}
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) items_.push_back(static_cast<std::uint8_t>(v >> (24 - 8 * k)));
  }
  void f32(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    u32(u);
  }
  void pose(std::uint32_t id, int segment) {
    u32(id);
    for (float v : s_.pose[segment]) f32(v);
    ++n_;
  }
  void joint(int j) {
    u32(static_cast<std::uint32_t>(kPairs[j][0]) << 8);
    u32(static_cast<std::uint32_t>(kPairs[j][1]) << 8);
    for (float v : s_.joints[j]) f32(v);
    ++n_;
  }
  void com() {
    for (float v : s_.com) f32(v);
    ++n_;
  }
  Bytes bytes() const {
    Bytes b = {'M', 'X', 'T', 'P', static_cast<std::uint8_t>('0' + h_.type / 10),
               static_cast<std::uint8_t>('0' + h_.type % 10)};
    const auto put = [&](std::uint32_t v, int n) {
      for (int k = n - 1; k >= 0; --k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
    };
    put(s_.counter, 4);
    put(h_.datagram_counter, 1);
    put(static_cast<std::uint32_t>(n_), 1);
    put(s_.time_code_ms, 4);
    put(0, 1);  // character 0
    if (h_.legacy) {
      put(0, 4);  // 7 reserved bytes
      put(0, 3);
    } else {
      put(23, 1);
      put(h_.props, 1);
      put(h_.fingers, 1);
      put(0, 2);
      put(static_cast<std::uint32_t>(items_.size()), 2);
    }
    b.insert(b.end(), items_.begin(), items_.end());
    return b;
  }

 private:
  const Sample& s_;
  Header h_;
  Bytes items_;
  int n_ = 0;
};

const std::vector<std::string> kLayouts = {"current",     "ergonomic-joints", "legacy-header", "legacy-ergonomic",
                                           "finger-part", "legacy-props",     "time-of-day"};

// the datagrams of sample k in a layout
std::vector<Bytes> datagrams_of(const std::string& layout, std::uint32_t k) {
  if (layout == "mixed") return datagrams_of(kLayouts[k % kLayouts.size()], k);
  const bool legacy = layout.rfind("legacy", 0) == 0;
  const bool ergonomic = layout == "ergonomic-joints" || layout == "legacy-ergonomic";
  // since the start of the recording at 60 Hz; since midnight, 1 s before it, for time-of-day
  std::uint32_t time_code = static_cast<std::uint32_t>(std::lround(1000.0 * k / 60.0));
  if (layout == "time-of-day") time_code = (86'399'000u + time_code) % 86'400'000u;
  const Sample s = make_sample(k, time_code);
  std::vector<Bytes> out;
  Header pose{.type = 2, .legacy = legacy};
  int extra = 0;
  if (layout == "finger-part") {
    pose.fingers = 40;
    extra = 40;
  } else if (layout == "legacy-props") {
    extra = 4;
  }
  if (extra > 0) pose.datagram_counter = 0x00;
  Writer body(s, pose);
  for (int i = 0; i < 23; ++i) body.pose(static_cast<std::uint32_t>(i + 1), i);
  out.push_back(body.bytes());
  Bytes part_bytes;
  if (extra > 0) {
    Header part = pose;
    part.datagram_counter = 0x81;
    Writer w(s, part);
    for (int i = 0; i < extra; ++i) w.pose(static_cast<std::uint32_t>(24 + i), i < extra / 2 ? 14 : 10);
    part_bytes = w.bytes();
  }
  // the props right after the body; the finger part last, after the sample's other messages (both orders are the
  // specification's: datagrams of one sample counter)
  if (layout == "legacy-props") out.push_back(part_bytes);
  Header jh = pose;
  jh.type = 20;
  jh.datagram_counter = 0x80;
  Writer joints(s, jh);
  for (int j = 0; j < (ergonomic ? 28 : 22); ++j) joints.joint(j);
  out.push_back(joints.bytes());
  Header ch = jh;
  ch.type = 24;
  Writer com(s, ch);
  com.com();
  out.push_back(com.bytes());
  if (layout == "finger-part") out.push_back(part_bytes);
  return out;
}

// --- Xsens' decoding of one datagram, as lines of THEIRS ---------------------------------------------------

// P,sample,time,id,x,y,z,q0,q1,q2,q3 / J,sample,time,parent_point,child_point,x,y,z / C,sample,time,x,y,z
// (floats with 9 significant digits: each float exactly)
int decode_with_xsens(ParserManager& parser, const Bytes& datagram, std::FILE* out) {
  std::vector<char> buffer(datagram.begin(), datagram.end());
  buffer.resize(datagram.size() + 64, 0);  // their parser reads what the header says, never past it
  parser.readDatagram(buffer.data());
  int lines = 0;
  if (QuaternionDatagram* q = parser.getQuaternionDatagram()) {
    for (const quaternionKinematics& k : q->getData()) {
      std::fprintf(out, "P,%d,%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", q->sampleCounter(), q->frameTime(),
                   k.segmentId, k.sensorPos[0], k.sensorPos[1], k.sensorPos[2], k.quatRotation[0],
                   k.quatRotation[1], k.quatRotation[2], k.quatRotation[3]);
      ++lines;
    }
  } else if (JointAnglesDatagram* j = parser.getJointAnglesDatagram()) {
    for (const JointAngle& a : j->getData()) {
      std::fprintf(out, "J,%d,%d,%d,%d,%.9g,%.9g,%.9g\n", j->sampleCounter(), j->frameTime(), a.parent, a.child,
                   a.rotation[0], a.rotation[1], a.rotation[2]);
      ++lines;
    }
  } else if (CenterOfMassDatagram* c = parser.getCenterOfMassDatagram()) {
    const float* p = c->getData();
    std::fprintf(out, "C,%d,%d,%.9g,%.9g,%.9g\n", c->sampleCounter(), c->frameTime(), p[0], p[1], p[2]);
    ++lines;
  }
  return lines;
}

// whether Xsens' parser reads a datagram written for sample s as meant: its header fields and every item
bool read_as_meant(ParserManager& parser, const Bytes& datagram, const Sample& s) {
  std::vector<char> buffer(datagram.begin(), datagram.end());
  buffer.resize(datagram.size() + 64, 0);
  parser.readDatagram(buffer.data());
  const int items = datagram[11];
  const auto header_ok = [&](const Datagram& d) {
    return d.sampleCounter() == static_cast<std::int32_t>(s.counter) &&
           d.frameTime() == static_cast<std::int32_t>(s.time_code_ms) && d.datagramCounter() == datagram[10] &&
           d.dataCount() == items && d.avatarId() == 0;
  };
  if (QuaternionDatagram* q = parser.getQuaternionDatagram()) {
    if (!header_ok(*q) || static_cast<int>(q->getData().size()) != items) return false;
    for (const quaternionKinematics& k : q->getData()) {
      // a body segment, or a prop / finger segment at the pose of a hand (the writer's choice)
      const int seg = k.segmentId <= 23 ? k.segmentId - 1 : (k.segmentId - 24 < items / 2 ? 14 : 10);
      const std::array<float, 7>& v = s.pose[seg];
      for (int c = 0; c < 3; ++c) {
        if (k.sensorPos[c] != v[c]) return false;
      }
      for (int c = 0; c < 4; ++c) {
        if (k.quatRotation[c] != as_xsens_quaternion(v[3 + c])) return false;
      }
    }
    return true;
  }
  if (JointAnglesDatagram* j = parser.getJointAnglesDatagram()) {
    const std::vector<JointAngle> data = j->getData();  // a copy: getData returns by value
    if (!header_ok(*j) || static_cast<int>(data.size()) != items) return false;
    for (std::size_t i = 0; i < data.size(); ++i) {
      const JointAngle& a = data[i];
      if (a.parentSegmentId != kPairs[i][0] || a.childSegmentId != kPairs[i][1]) return false;
      for (int c = 0; c < 3; ++c) {
        if (a.rotation[c] != s.joints[i][c]) return false;
      }
    }
    return true;
  }
  if (CenterOfMassDatagram* c = parser.getCenterOfMassDatagram()) {
    if (!header_ok(*c)) return false;
    for (int k = 0; k < 3; ++k) {
      if (c->getData()[k] != s.com[k]) return false;
    }
    return true;
  }
  return false;
}

// --- sockets ---------------------------------------------------------------------------------------------------

int udp_socket(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) fail("socket");
  int size = 8 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
  if (port > 0) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) fail("bind 127.0.0.1:" + std::to_string(port));
  }
  return fd;
}

void send_to(int fd, int port, const std::uint8_t* data, std::size_t n) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (sendto(fd, data, n, 0, reinterpret_cast<sockaddr*>(&a), sizeof a) != static_cast<ssize_t>(n)) fail("sendto");
}

// --- the three modes -------------------------------------------------------------------------------------------

int run_listen(int port, int forward_port, double idle_s, const char* theirs) {
  const int rx = udp_socket(port), tx = udp_socket(0);
  std::FILE* out = std::fopen(theirs, "w");
  if (out == nullptr) fail(std::string("cannot write ") + theirs);
  ParserManager parser;
  std::vector<std::uint8_t> buffer(70000);
  long datagrams = 0, lines = 0, bytes = 0;
  std::map<int, long> by_type;
  // wait up to 30 s for the first datagram, then stop idle_s after the last
  for (int timeout_ms = 30000;;) {
    pollfd p{rx, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) break;
    const ssize_t n = recv(rx, buffer.data(), buffer.size(), 0);
    if (n <= 0) continue;
    send_to(tx, forward_port, buffer.data(), static_cast<std::size_t>(n));
    ++datagrams;
    bytes += n;
    ++by_type[(buffer[4] - '0') * 10 + (buffer[5] - '0')];
    lines += decode_with_xsens(parser, Bytes(buffer.begin(), buffer.begin() + n), out);
    timeout_ms = static_cast<int>(idle_s * 1000);
  }
  std::fclose(out);
  std::printf("xsens_datagrams=%ld\nxsens_bytes=%ld\nxsens_items=%ld\n", datagrams, bytes, lines);
  for (const auto& [type, n] : by_type) std::printf("xsens_datagrams_mxtp%02d=%ld\n", type, n);
  return datagrams > 0 ? 0 : 1;
}

int run_send(const std::string& layout, int frames, int port, const char* theirs) {
  if (layout != "mixed" && std::find(kLayouts.begin(), kLayouts.end(), layout) == kLayouts.end()) {
    fail("unknown layout " + layout);
  }
  const int tx = udp_socket(0);
  std::FILE* out = std::fopen(theirs, "w");
  if (out == nullptr) fail(std::string("cannot write ") + theirs);
  ParserManager parser;
  long datagrams = 0, as_meant = 0;
  for (int k = 0; k < frames; ++k) {
    const std::string l = layout == "mixed" ? kLayouts[static_cast<std::size_t>(k) % kLayouts.size()] : layout;
    std::uint32_t time_code = static_cast<std::uint32_t>(std::lround(1000.0 * k / 60.0));
    if (l == "time-of-day") time_code = (86'399'000u + time_code) % 86'400'000u;
    const Sample s = make_sample(static_cast<std::uint32_t>(k), time_code);
    for (const Bytes& d : datagrams_of(l, static_cast<std::uint32_t>(k))) {
      ++datagrams;
      if (read_as_meant(parser, d, s)) ++as_meant;
      decode_with_xsens(parser, d, out);
      send_to(tx, port, d.data(), d.size());
    }
    std::this_thread::sleep_for(std::chrono::microseconds(300));  // paced: no loss in the receiver's buffer
  }
  std::fclose(out);
  std::printf("layout=%s\nsent_datagrams=%ld\nxsens_read_as_meant=%ld\n", layout.c_str(), datagrams, as_meant);
  return as_meant == datagrams ? 0 : 1;
}

struct Theirs {
  std::uint32_t time_code = 0;
  std::map<int, std::array<float, 7>> pose;                  // by segment ID
  std::map<std::pair<int, int>, std::array<float, 3>> joints;  // by (parent, child) segment IDs, first seen
  bool has_com = false;
  std::array<float, 3> com{};
};

int run_compare(const char* theirs_path, const char* ours_path, const std::string& time_code_check) {
  std::map<std::uint32_t, Theirs> theirs;
  std::ifstream in(theirs_path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    const auto sample = static_cast<std::uint32_t>(std::stoll(f[1]));
    Theirs& t = theirs[sample];
    t.time_code = static_cast<std::uint32_t>(std::stoll(f[2]));
    if (f[0] == "P") {
      std::array<float, 7> v{};
      for (int c = 0; c < 7; ++c) v[c] = std::strtof(f[4 + c].c_str(), nullptr);
      t.pose[std::stoi(f[3])] = v;
    } else if (f[0] == "J") {
      const std::pair<int, int> key{std::stoi(f[3]) / 256, std::stoi(f[4]) / 256};
      if (t.joints.count(key) == 0) {
        t.joints[key] = {std::strtof(f[5].c_str(), nullptr), std::strtof(f[6].c_str(), nullptr),
                         std::strtof(f[7].c_str(), nullptr)};
      }
    } else if (f[0] == "C") {
      t.has_com = true;
      t.com = {std::strtof(f[3].c_str(), nullptr), std::strtof(f[4].c_str(), nullptr),
               std::strtof(f[5].c_str(), nullptr)};
    }
  }
  std::ifstream ours(ours_path);
  std::string line;
  std::getline(ours, line);  // the header
  long frames = 0, identical_frames = 0, values = 0, identical = 0, time_code_ok = 0;
  for (; std::getline(ours, line);) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::strtod(cell.c_str(), nullptr));
    const std::size_t base = 3 + 23 * 7 + 22 * 3;
    if (v.size() != base && v.size() != base + 3) fail("OURS must be written by mocap-receive --expect-joints");
    ++frames;
    const auto sample = static_cast<std::uint32_t>(v[1]);
    const auto it = theirs.find(sample);
    if (it == theirs.end()) continue;
    const Theirs& t = it->second;
    long same = 0, n = 0;
    const auto check = [&](float a, float b) {
      ++n;
      if (std::memcmp(&a, &b, 4) == 0) ++same;
    };
    ++n;  // the time code, as the integer it is
    if (static_cast<std::uint32_t>(v[2]) == t.time_code) ++same;
    for (int s = 0; s < 23; ++s) {
      const auto p = t.pose.find(s + 1);
      for (int c = 0; c < 7; ++c) {
        const auto ours_value = static_cast<float>(v[3 + 7 * s + c]);
        if (p == t.pose.end()) {
          ++n;
          continue;
        }
        check(c < 3 ? ours_value : as_xsens_quaternion(ours_value), p->second[c]);
      }
    }
    for (int j = 0; j < 22; ++j) {
      const auto a = t.joints.find({kPairs[j][0], kPairs[j][1]});
      for (int c = 0; c < 3; ++c) {
        if (a == t.joints.end()) {
          ++n;
          continue;
        }
        check(static_cast<float>(v[3 + 23 * 7 + 3 * j + c]), a->second[c]);
      }
    }
    if (v.size() == base + 3) {  // --expect-com
      for (int c = 0; c < 3; ++c) {
        if (!t.has_com) {
          ++n;
          continue;
        }
        check(static_cast<float>(v[base + c]), t.com[c]);
      }
    }
    values += n;
    identical += same;
    if (same == n) ++identical_frames;
    if (time_code_check == "since-start" &&
        static_cast<std::uint32_t>(v[2]) == static_cast<std::uint32_t>(std::lround(1000.0 * sample / 60.0))) {
      ++time_code_ok;
    }
  }
  std::printf("xsens_samples=%zu\nprescient_frames=%ld\nidentical_frames=%ld\nvalues_compared=%ld\n"
              "values_identical=%ld\n",
              theirs.size(), frames, identical_frames, values, identical);
  if (time_code_check == "since-start") std::printf("time_codes_since_start=%ld\n", time_code_ok);
  const bool ok = frames > 0 && identical_frames == frames && identical == values &&
                  static_cast<std::size_t>(frames) == theirs.size() &&
                  (time_code_check != "since-start" || time_code_ok == frames);
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "listen" && argc == 6) return run_listen(std::atoi(argv[2]), std::atoi(argv[3]), std::atof(argv[4]), argv[5]);
  if (mode == "send" && argc == 6) return run_send(argv[2], std::atoi(argv[3]), std::atoi(argv[4]), argv[5]);
  if (mode == "compare" && (argc == 4 || argc == 5)) return run_compare(argv[2], argv[3], argc == 5 ? argv[4] : "");
  std::fprintf(stderr,
               "usage: %s listen PORT FORWARD_PORT IDLE_S THEIRS | send LAYOUT FRAMES PORT THEIRS | "
               "compare THEIRS OURS [since-start]\n",
               argv[0]);
  return 2;
}
