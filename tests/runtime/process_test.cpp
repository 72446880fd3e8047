// runtime/process_test.cpp: the demo's child processes — their log, their exit code, and SIGINT when the parent
// dies (follow_parent_death).
#include "prescient/runtime/process.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace prescient::runtime {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path temp_log(const char* name) {
  return std::filesystem::temp_directory_path() / (std::string("prescient_process_") + name + "_" +
                                                   std::to_string(::getpid()) + ".log");
}

TEST(ChildProcess, LogsItsOutputAndExitCodeAndKnowsItsParent) {
  const std::filesystem::path log = temp_log("env");
  ChildProcess child("/bin/sh", {"sh", "-c", "echo parent=$PRESCIENT_PARENT_PID; exit 3"}, log.string());
  int code = -1;
  ASSERT_TRUE(child.wait(std::chrono::seconds(10), &code));
  EXPECT_EQ(code, 3);
  EXPECT_EQ(read_text(log), "parent=" + std::to_string(::getpid()) + "\n");
  std::filesystem::remove(log);
}

TEST(ChildProcess, StopSendsSigintFirst) {
  const std::filesystem::path log = temp_log("stop");
  ChildProcess child("/bin/sh", {"sh", "-c", "trap 'echo interrupted; exit 5' INT; while :; do sleep 0.05; done"},
                     log.string());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the trap installed
  EXPECT_EQ(child.stop(std::chrono::seconds(5)), 5);
  EXPECT_EQ(read_text(log), "interrupted\n");
  std::filesystem::remove(log);
}

TEST(FollowParentDeath, IgnoresAMissingOrMalformedParent) {
  ::unsetenv("PRESCIENT_PARENT_PID");
  EXPECT_FALSE(follow_parent_death());
  ::setenv("PRESCIENT_PARENT_PID", "12x", 1);
  EXPECT_FALSE(follow_parent_death());
  EXPECT_EQ(std::getenv("PRESCIENT_PARENT_PID"), nullptr);  // consumed: not passed on to this process's children
  ::setenv("PRESCIENT_PARENT_PID", "1", 1);
  EXPECT_FALSE(follow_parent_death());
}

// a middle process starts a child that follows it, then is SIGKILLed: the child gets SIGINT (this test adopts the
// orphan as a subreaper to read how it ended)
TEST(FollowParentDeath, TheChildIsInterruptedWhenItsParentIsKilled) {
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t middle = ::fork();
  ASSERT_GE(middle, 0);
  if (middle == 0) {
    const pid_t child = ::fork();
    if (child == 0) {
      ::setenv("PRESCIENT_PARENT_PID", std::to_string(::getppid()).c_str(), 1);
      const bool armed = follow_parent_death();
      const pid_t self = ::getpid();
      if (::write(ready[1], &self, sizeof self) != sizeof self || !armed) ::_exit(10);
      for (int i = 0; i < 1000; ++i) ::usleep(10'000);  // 10 s, unless interrupted
      ::_exit(11);
    }
    for (;;) ::pause();  // until killed
  }
  ::close(ready[1]);
  pid_t child = -1;
  ASSERT_EQ(::read(ready[0], &child, sizeof child), static_cast<ssize_t>(sizeof child));
  ::close(ready[0]);
  ASSERT_EQ(::kill(middle, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(middle, &status, 0), middle);
  // the orphan is ours now (subreaper): how did it end?
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  pid_t r = 0;
  while ((r = ::waitpid(child, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (r == 0) ::kill(child, SIGKILL);
  ASSERT_EQ(r, child) << "the child outlived its parent by 5 s";
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit code " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
}

}  // namespace
}  // namespace prescient::runtime
