// A program of a Unitree wire test run as a child process on loopback DDS, for both DDS
// implementations (Cyclone DDS's robots, ulna on Fast DDS): its stdout piped to the test, its
// stderr inherited, written to a given file, or to a file of its own that goes with it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace unitree_test {

/// Cyclone DDS on the loopback interface, peers by unicast. SPDPInterval: Cyclone announces itself
/// every 0.5 s (its default, 30 s, left a Fast DDS participant that started after its first
/// announcement undiscovered for up to 30 s: ulna gave up waiting for rt/lowstate in one of two
/// full-suite runs).
inline constexpr const char* kCycloneLoopback =
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address=\"127.0.0.1\"/></Peers>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
    "<SPDPInterval>0.5s</SPDPInterval></Discovery></Domain></CycloneDDS>";

struct StderrToOwnFile {};  ///< the child's stderr to a temporary file removed with the Child
inline constexpr StderrToOwnFile kStderrToOwnFile{};

struct Child {
  pid_t pid = -1;
  int out = -1;
  int exit_code = -1;       ///< after wait(): the exit status (-1: killed by a signal)
  std::string err_path;     ///< where its stderr goes ("" = inherited)
  std::string stdout_text;  ///< after wait(): all it wrote to stdout
  bool remove_err = false;

  /// Stderr inherited, or written to `stderr_path` (which stays).
  explicit Child(std::vector<std::string> argv, std::string stderr_path = {}) : err_path(std::move(stderr_path)) {
    start(std::move(argv));
  }
  Child(std::vector<std::string> argv, StderrToOwnFile) : remove_err(true) {
    static int n = 0;
    err_path = ::testing::TempDir() + "/unitree_child_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".err";
    start(std::move(argv));
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Waits up to `timeout_s` for its "ready" line (a robot's: its endpoints matched ours).
  bool ready(double timeout_s) {
    std::string line;
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
      pollfd pfd{out, POLLIN, 0};
      if (::poll(&pfd, 1, 100) <= 0) continue;
      char ch;
      if (::read(out, &ch, 1) != 1) return false;
      if (ch == '\n') return line == "ready";
      line += ch;
    }
    return false;
  }

  /// Its stdout until it exits (after SIGTERM if `stop`), the last line parsed as JSON
  /// ({"error": all of stdout} if that line is not JSON); sets exit_code.
  nlohmann::json wait(bool stop) {
    if (pid > 0 && stop) ::kill(pid, SIGTERM);
    char buf[512];
    ssize_t n;
    while ((n = ::read(out, buf, sizeof buf)) > 0) stdout_text.append(buf, static_cast<std::size_t>(n));
    int status = 0;
    ::waitpid(pid, &status, 0);
    exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    ::close(out);
    pid = -1;
    std::string text = stdout_text;
    while (!text.empty() && text.back() == '\n') text.pop_back();
    const std::string last = text.substr(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
    const auto j = nlohmann::json::parse(last, nullptr, false);
    return j.is_discarded() ? nlohmann::json{{"error", text}} : j;
  }

  /// What it wrote to stderr so far ("" when inherited).
  std::string err() const {
    if (err_path.empty()) return {};
    std::ifstream f(err_path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }

  ~Child() {
    if (pid > 0) wait(true);
    if (remove_err) std::filesystem::remove(err_path);
  }

 private:
  void start(std::vector<std::string> argv) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid = ::fork();
    if (pid == 0) {
      ::dup2(fds[1], 1);
      ::close(fds[0]);
      if (!err_path.empty()) {
        const int e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (e >= 0) ::dup2(e, 2);
      }
      ::setenv("CYCLONEDDS_URI", kCycloneLoopback, 1);
      ::setenv("ULNA_DDS_TRANSPORT", "udp", 1);
      ::setenv("ULNA_DDS_INTERFACE", "127.0.0.1", 1);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
    ::close(fds[1]);
    out = fds[0];
  }
};

}  // namespace unitree_test
