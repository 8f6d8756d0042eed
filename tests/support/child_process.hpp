/// \file child_process.hpp
/// A command running beside the test (a server, the CLI under test), with
/// its output in files, that the test can signal and wait for with a
/// deadline -- run_command() only runs a command to its end.
#pragma once
#include <sys/types.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace robodance::test {

class ChildProcess {
 public:
  /// Starts argv[0] (looked up on PATH) with stdin from /dev/null and
  /// stdout / stderr to the given files ("" for /dev/null); it is killed
  /// when the thread that started it ends. A command that cannot be run
  /// exits with status 127 (as in a shell).
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& out_path = "",
                        const std::string& err_path = "");
  /// SIGKILL and reap when still running.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Sends `sig` (nothing once it has ended).
  void signal(int sig);
  /// Waits up to timeout_s for it to end; its status (exit code, or 128 +
  /// signal as a shell says), nullopt when it is still running.
  std::optional<int> wait(double timeout_s);
  bool running();
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// Polls `done` every 20 ms until it is true (true) or timeout_s passed
/// (false): tests wait for a condition, never for a guessed time.
bool wait_until(const std::function<bool()>& done, double timeout_s);

}  // namespace robodance::test
