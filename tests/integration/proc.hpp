// Small process helpers for the integration tests: spawn a binary with its output in files,
// wait for a line, signal it, reap it with a bounded wait; run a command and capture its output.
#pragma once

#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace skein::itest {

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Polls `pred` every `step` until it is true or `timeout` passes. Returns the last value.
inline bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout,
                       std::chrono::milliseconds step = std::chrono::milliseconds(200)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (pred()) return true;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(step);
  }
}

/// A temporary directory, removed (recursively) at scope exit.
struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/skein-itest-XXXXXX";
    const char* p = mkdtemp(tmpl);
    path = p ? p : "/tmp";
  }
  ~TempDir() {
    if (path.rfind("/tmp/skein-itest-", 0) == 0) {
      const std::string cmd = "rm -rf '" + path + "'";
      [[maybe_unused]] const int rc = std::system(cmd.c_str());
    }
  }
  std::string operator/(const std::string& name) const { return path + "/" + name; }
};

/// A child process; stdout/stderr go to files. The destructor kills (SIGKILL) and reaps it if
/// it is still running. The child is also killed when the test process dies without running
/// the destructor (a sanitizer abort, a crash): PR_SET_PDEATHSIG, so an orphaned skein-sim never
/// holds the lab's ports against the tests after it.
class Process {
 public:
  Process(std::vector<std::string> argv, const std::string& out_path, const std::string& err_path,
          std::vector<std::pair<std::string, std::string>> env = {})
      : out_(out_path), err_(err_path) {
    std::fflush(stdout);  // or the child's freopen flushes the parent's buffer a second time
    std::fflush(stderr);
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(126);
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      std::FILE* o = std::freopen(out_path.c_str(), "w", stdout);
      std::FILE* e = std::freopen(err_path.c_str(), "w", stderr);
      (void)o;
      (void)e;
      setvbuf(stdout, nullptr, _IOLBF, 0);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || reaped_) return false;
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      status_ = st;
      return false;
    }
    return r == 0;
  }
  void signal(int sig) {
    if (running()) kill(pid_, sig);
  }
  /// Waits for the exit; returns the exit code, 128+signal, or -1 on timeout.
  int wait_exit(std::chrono::milliseconds timeout) {
    wait_until([this] { return !running(); }, timeout, std::chrono::milliseconds(50));
    if (!reaped_) return -1;
    if (WIFEXITED(status_)) return WEXITSTATUS(status_);
    if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
    return -1;
  }
  bool wait_output(const std::string& needle, std::chrono::milliseconds timeout) {
    return wait_until(
        [&] {
          return slurp(out_).find(needle) != std::string::npos ||
                 slurp(err_).find(needle) != std::string::npos;
        },
        timeout, std::chrono::milliseconds(100));
  }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
  std::string out_, err_;
};

/// Runs a shell command, returns {exit code, stdout}.
inline std::pair<int, std::string> run(const std::string& cmd) {
  std::string out;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, ""};
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace skein::itest
