// runtime/process.cpp: child processes with posix_spawn.
#include "prescient/runtime/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <thread>

extern char** environ;

namespace prescient::runtime {

namespace {
constexpr const char* kParentPidVariable = "PRESCIENT_PARENT_PID";
}  // namespace

ChildProcess::ChildProcess(const std::string& program, const std::vector<std::string>& args,
                           const std::string& log_path)
    : log_path_(log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // this environment, with PRESCIENT_PARENT_PID (ours) for the child's follow_parent_death
  std::string parent = std::string(kParentPidVariable) + "=" + std::to_string(::getpid());
  std::vector<char*> env;
  const std::size_t prefix = std::strlen(kParentPidVariable) + 1;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e)
    if (std::strncmp(*e, parent.c_str(), prefix) != 0) env.push_back(*e);
  env.push_back(parent.data());
  env.push_back(nullptr);
  const int rc = posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv.data(), env.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::system_error(rc, std::generic_category(), "spawn " + program);
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !exited_) stop(std::chrono::milliseconds(2000));
}

ChildProcess::ChildProcess(ChildProcess&& o) noexcept
    : pid_(o.pid_), exited_(o.exited_), code_(o.code_), log_path_(std::move(o.log_path_)) {
  o.pid_ = -1;
}

bool ChildProcess::running() {
  int code = 0;
  return !wait(std::chrono::milliseconds(0), &code);
}

bool ChildProcess::wait(std::chrono::milliseconds timeout, int* code) {
  if (exited_) {
    *code = code_;
    return true;
  }
  if (pid_ <= 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exited_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
      *code = code_;
      return true;
    }
    if (r < 0 && errno != EINTR) {
      exited_ = true;
      code_ = -1;
      *code = code_;
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

int ChildProcess::stop(std::chrono::milliseconds grace) {
  int code = -1;
  if (wait(std::chrono::milliseconds(0), &code)) return code;
  kill(pid_, SIGINT);
  if (wait(grace, &code)) return code;
  kill(pid_, SIGKILL);
  wait(std::chrono::milliseconds(5000), &code);
  return code;
}

std::string self_executable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

bool follow_parent_death() {
  const char* value = std::getenv(kParentPidVariable);
  if (value == nullptr) return false;
  char* end = nullptr;
  const long parent = std::strtol(value, &end, 10);
  const bool is_pid = end != value && *end == '\0' && parent > 1;
  ::unsetenv(kParentPidVariable);  // for this process only: its own children have another parent
  if (!is_pid) return false;
  if (::prctl(PR_SET_PDEATHSIG, SIGINT) != 0) return false;
  if (::getppid() != static_cast<pid_t>(parent)) ::raise(SIGINT);  // it died before the prctl
  return true;
}

}  // namespace prescient::runtime
