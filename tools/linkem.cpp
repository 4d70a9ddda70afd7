// ulna_linkem — a link emulator in user space, for machines whose kernel has no netem
// (sch_netem): two TAP devices joined by this process, which forwards every Ethernet frame
// between them after a fixed delay, dropping each with a given probability. Both
// directions get the same delay and loss, like a netem qdisc on both ends of a veth pair.
//
//   ulna_linkem --a tapop --b taphub --delay-ms 30 --loss 20 [--seed 1]
//
// It creates the two devices in its own network namespace and prints "ready" once they
// exist; scripts/netns-run.sh then moves each into a namespace (the open file descriptors
// stay attached). SIGINT/SIGTERM stop it; it prints what it forwarded and dropped.
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <random>
#include <string>
#include <vector>

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int open_tap(const std::string& name) {
  const int fd = ::open("/dev/net/tun", O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    std::perror("ulna_linkem: /dev/net/tun");
    std::exit(2);
  }
  ifreq ifr{};
  ifr.ifr_flags = IFF_TAP | IFF_NO_PI;
  std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, TUNSETIFF, &ifr) < 0) {
    std::fprintf(stderr, "ulna_linkem: cannot create TAP device %s: %s\n", name.c_str(), std::strerror(errno));
    std::exit(2);
  }
  return fd;
}

using Clock = std::chrono::steady_clock;
struct Frame {
  Clock::time_point release;
  std::vector<unsigned char> bytes;
};

struct Direction {
  int in = -1, out = -1;
  std::deque<Frame> queue;  // constant delay: release times are in arrival order
  long forwarded = 0, dropped = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string a, b;
  double delay_ms = 0.0, loss_pct = 0.0;
  unsigned seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--a")
      a = v;
    else if (k == "--b")
      b = v;
    else if (k == "--delay-ms")
      delay_ms = std::atof(v.c_str());
    else if (k == "--loss")
      loss_pct = std::atof(v.c_str());
    else if (k == "--seed")
      seed = static_cast<unsigned>(std::atoi(v.c_str()));
    else {
      std::fprintf(stderr, "ulna_linkem: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (a.empty() || b.empty() || delay_ms < 0 || loss_pct < 0 || loss_pct > 100) {
    std::fprintf(stderr, "usage: ulna_linkem --a TAP_A --b TAP_B [--delay-ms MS] [--loss PERCENT] [--seed N]\n");
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const int fa = open_tap(a), fb = open_tap(b);
  std::printf("ready\n");
  std::fflush(stdout);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  const auto delay = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(delay_ms));
  Direction dirs[2];
  dirs[0].in = fa, dirs[0].out = fb;
  dirs[1].in = fb, dirs[1].out = fa;
  std::vector<unsigned char> buf(65536);
  while (!g_stop) {
    // wait for a frame or for the next release, whichever comes first
    int timeout_ms = 100;
    const auto now = Clock::now();
    for (const auto& d : dirs) {
      if (d.queue.empty()) continue;
      const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(d.queue.front().release - now).count();
      timeout_ms = std::min(timeout_ms, static_cast<int>(std::max<long long>(0, (wait + 999) / 1000)));
    }
    pollfd p[2] = {{fa, POLLIN, 0}, {fb, POLLIN, 0}};
    if (::poll(p, 2, timeout_ms) < 0 && errno != EINTR) break;
    for (int i = 0; i < 2; ++i) {
      if (!(p[i].revents & POLLIN)) continue;
      const ssize_t n = ::read(dirs[i].in, buf.data(), buf.size());
      if (n <= 0) continue;
      if (u(rng) < loss_pct) {
        ++dirs[i].dropped;
        continue;
      }
      dirs[i].queue.push_back({Clock::now() + delay, std::vector<unsigned char>(buf.begin(), buf.begin() + n)});
    }
    const auto t = Clock::now();
    for (auto& d : dirs) {
      while (!d.queue.empty() && d.queue.front().release <= t) {
        const auto& f = d.queue.front();
        if (::write(d.out, f.bytes.data(), f.bytes.size()) == static_cast<ssize_t>(f.bytes.size())) ++d.forwarded;
        d.queue.pop_front();
      }
    }
  }
  std::fprintf(stderr, "ulna_linkem: %s -> %s forwarded %ld dropped %ld; %s -> %s forwarded %ld dropped %ld\n", a.c_str(),
               b.c_str(), dirs[0].forwarded, dirs[0].dropped, b.c_str(), a.c_str(), dirs[1].forwarded, dirs[1].dropped);
  ::close(fa);
  ::close(fb);
  return 0;
}
