// The bounded child that vets a model file before ulna compiles it (src/sim/guarded_load.hpp).
#include "sim/guarded_load.hpp"

#include <mujoco/mujoco.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <tuple>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ULNA_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define ULNA_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_THREAD__)
#define ULNA_NO_FORK 1  // TSan's runtime and fork() from a threaded process do not mix
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define ULNA_NO_FORK 1
#endif
#endif

namespace ulna::sim {
namespace {

// (the child's helpers are unused where there is no child: TSan builds, ULNA_NO_FORK)
int g_child_fd = -1;  // the child's end of the pipe to the parent

[[maybe_unused]] void say(int fd, const char* text) noexcept {
  std::size_t n = std::strlen(text);
  while (n > 0) {
    const ssize_t w = ::write(fd, text, n);
    if (w <= 0) return;
    text += w;
    n -= static_cast<std::size_t>(w);
  }
}

[[maybe_unused]] void child_error(const char* msg) {  // MuJoCo's fatal error in the child: told to the parent
  say(g_child_fd, msg);
  ::_exit(3);
}
[[maybe_unused]] void quiet_warning(const char*) {}

std::once_flag g_handlers_once;
int g_warnings_printed = 0;
void stderr_warning(const char* msg) {  // the first few at run time; MuJoCo counts them all in mjData
  if (g_warnings_printed < 10) std::fprintf(stderr, "MuJoCo warning: %s\n", msg);
  if (++g_warnings_printed == 10) std::fprintf(stderr, "MuJoCo warning: (further warnings not shown)\n");
}
void stderr_error(const char* msg) {
  std::fprintf(stderr, "MuJoCo error: %s\n", msg);
  std::exit(EXIT_FAILURE);
}

[[maybe_unused]] std::size_t address_space_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

/// What of the compiled model is over the limits ("" none).
[[maybe_unused]] std::string over_limits(const mjModel* m, const ModelLimits& L) {
  auto over = [](const char* what, long long n, long long max) {
    return n > max ? std::string(what) + " " + std::to_string(n) + " (at most " + std::to_string(max) + ")" : std::string();
  };
  long long texture_bytes = 0;
  for (int t = 0; t < m->ntex; ++t) texture_bytes += 3ll * m->tex_width[t] * m->tex_height[t];
  for (const std::string& why :
       {over("bodies", m->nbody, L.max_bodies), over("geoms", m->ngeom, L.max_geoms), over("joints", m->njnt, L.max_joints),
        over("mesh vertices", m->nmeshvert, L.max_mesh_vertices), over("height-field samples", m->nhfielddata, L.max_hfield_data),
        over("texture bytes", texture_bytes, L.max_texture_bytes)}) {
    if (!why.empty()) return "too large for ulna: " + why;
  }
  return "";
}

[[noreturn, maybe_unused]] void child_main(const std::string& path, const ModelLimits& L, int fd) {
  g_child_fd = fd;
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
#ifndef ULNA_SANITIZED
  const rlim_t as = address_space_bytes() + L.max_memory_bytes;
  const rlimit memory{as, as};
  ::setrlimit(RLIMIT_AS, &memory);
#endif
  const auto cpu = static_cast<rlim_t>(std::ceil(L.max_seconds)) + 1;
  const rlimit cpu_limit{cpu, cpu};
  ::setrlimit(RLIMIT_CPU, &cpu_limit);
  mju_user_error = child_error;
  mju_user_warning = quiet_warning;
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (m == nullptr) {
    say(fd, error);
    ::_exit(2);
  }
  const std::string why = over_limits(m, L);
  if (!why.empty()) {
    say(fd, why.c_str());
    ::_exit(4);
  }
  ::_exit(0);
}

struct ChildResult {
  int status = 0;
  bool timed_out = false;
  std::string message;
};

/// Reads what the child says until it ends or the deadline passes (then it is killed).
[[maybe_unused]] ChildResult wait_child(pid_t pid, int fd, double seconds) {
  ChildResult r;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  char buf[512];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      r.timed_out = true;
      break;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;  // the child ended (or closed its end)
    if (r.message.size() < 4096) r.message.append(buf, static_cast<std::size_t>(n));
  }
  if (r.timed_out) ::kill(pid, SIGKILL);
  while (::waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  return r;
}

[[maybe_unused]] std::string verdict(const ChildResult& r, const ModelLimits& L) {
  if (r.timed_out || (WIFSIGNALED(r.status) && WTERMSIG(r.status) == SIGXCPU)) {
    char s[160];
    std::snprintf(s, sizeof s, "MuJoCo did not compile it within %.0f s (a model this large or complex is refused)",
                  L.max_seconds);
    return s;
  }
  if (WIFSIGNALED(r.status)) {
    return std::string("MuJoCo's compiler crashed on it (signal ") + std::to_string(WTERMSIG(r.status)) + ", " +
           strsignal(WTERMSIG(r.status)) + "): a malformed mesh, height field, texture or other asset it reads";
  }
  const int code = WIFEXITED(r.status) ? WEXITSTATUS(r.status) : -1;
  if (code == 0) return "";
  std::string msg = r.message.empty() ? "MuJoCo's compiler failed (exit " + std::to_string(code) + ")" : r.message;
  if (msg.find("allocate") != std::string::npos || msg.find("memory") != std::string::npos) {
    msg += " (it needs more than the " + std::to_string(L.max_memory_bytes >> 20) + " MiB a model may take to compile)";
  }
  return msg;
}

std::string check_file(const std::string& path, const ModelLimits& L, std::uintmax_t& size) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return "model file not found: " + path;
  if (fs::is_directory(st)) return "model " + path + ": is a directory, not an MJCF or URDF file";
  if (!fs::is_regular_file(st)) return "model " + path + ": not a regular file";
  size = fs::file_size(path, ec);
  if (ec) return "model " + path + ": cannot read its size: " + ec.message();
  if (size > L.max_file_bytes) {
    return "model " + path + ": " + std::to_string(size >> 20) + " MiB, larger than the " +
           std::to_string(L.max_file_bytes >> 20) + " MiB a model file may be";
  }
  return "";
}

}  // namespace

void install_mujoco_message_handlers() {
  std::call_once(g_handlers_once, [] {
    if (mju_user_warning == nullptr) mju_user_warning = stderr_warning;
    if (mju_user_error == nullptr) mju_user_error = stderr_error;
  });
}

void vet_model_file(const std::string& path, const ModelLimits& limits) {
  install_mujoco_message_handlers();
  std::uintmax_t size = 0;
  if (const std::string why = check_file(path, limits, size); !why.empty()) throw std::runtime_error(why);
#ifndef ULNA_NO_FORK
  static std::mutex mutex;
  static std::set<std::tuple<std::string, std::uintmax_t, long long>> vetted;
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(path, ec).time_since_epoch().count();
  const auto key = std::make_tuple(std::filesystem::absolute(path, ec).string(), size, static_cast<long long>(mtime));
  std::lock_guard<std::mutex> lock(mutex);
  if (vetted.count(key) > 0) return;
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("model " + path + ": cannot vet it (pipe: " + std::strerror(errno) + ")");
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error("model " + path + ": cannot vet it (fork: " + std::strerror(errno) + ")");
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_main(path, limits, fds[1]);
  }
  ::close(fds[1]);
  const ChildResult r = wait_child(pid, fds[0], limits.max_seconds);
  ::close(fds[0]);
  if (const std::string why = verdict(r, limits); !why.empty())
    throw std::runtime_error("cannot load model " + path + ": " + why);
  vetted.insert(key);
#endif
}

}  // namespace ulna::sim
