// runtime/process.hpp: a child process of the demo (the operator, relay and robot are separate processes talking
// over UDP, as on real hardware): spawned with posix_spawn, its stdout and stderr into a log file, stopped with
// SIGINT (each process writes its report on SIGINT) and killed only when it does not stop in time; it is sent
// SIGINT when the demo dies (follow_parent_death).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace prescient::runtime {

class ChildProcess {
 public:
  // starts program with args (args[0] is the program's name as it sees it); output goes to log_path.
  // throws std::system_error when the process cannot be started
  ChildProcess(const std::string& program, const std::vector<std::string>& args, const std::string& log_path);
  ~ChildProcess();  // kills a still-running child
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&&) = delete;

  bool running();
  // waits up to timeout for the child to exit: true and its exit code (128 + signal when killed) in *code
  bool wait(std::chrono::milliseconds timeout, int* code);
  // SIGINT, then up to grace to exit, then SIGKILL; returns the exit code
  int stop(std::chrono::milliseconds grace);
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int code_ = -1;
  std::string log_path_;
};

// the path of this executable (/proc/self/exe), to start its own subcommands
std::string self_executable();

// called first thing by a process that ChildProcess may have started (the prescient tool's main): when the
// environment names its parent (PRESCIENT_PARENT_PID, set by ChildProcess), asks the kernel for SIGINT when that
// parent dies, however it dies (a SIGKILLed `prescient demo` no longer leaves its operator, relay and robot
// running), and sends itself SIGINT at once when the parent is already gone. The kernel signals when the thread
// that spawned the child exits: spawn children from a thread that outlives them (the demo spawns from its main
// thread). Returns whether it armed the signal.
bool follow_parent_death();

}  // namespace prescient::runtime
