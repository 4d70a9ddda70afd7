// A run's loop is real-time on its thread (src/teleop/loop.hpp): the core and the taps of a
// headless run that records its session (--record) allocate, lock and write nothing from one
// cycle to the next; the session file is written by the recorder's own thread. Allocations
// are counted by tests/support/allocation_counter.cpp (malloc and its kin, operator new); locks
// and writes by interposing pthread_mutex_lock and write in this binary, on the loop's thread
// only.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "support/allocation_counter.hpp"
#include "taps/line_writer.hpp"
#include "teleop/teleop.hpp"

namespace {
thread_local bool t_watch = false;  // the loop's thread, between two of its cycles
std::atomic<long> g_locks{0}, g_writes{0};
}  // namespace

extern "C" int pthread_mutex_lock(pthread_mutex_t* m) {
  using Fn = int (*)(pthread_mutex_t*);
  static Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (t_watch) g_locks.fetch_add(1);
  return real(m);
}

extern "C" ssize_t write(int fd, const void* buf, size_t n) {
  using Fn = ssize_t (*)(int, const void*, size_t);
  static Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "write"));
  if (t_watch) g_writes.fetch_add(1);
  return real(fd, buf, n);
}

namespace ulna {
namespace {

TEST(RealTime, ARunsLoopAllocatesLocksAndWritesNothingBetweenItsCycles) {
  const std::string record = ::testing::TempDir() + "ulna_loop_realtime.jsonl";
  for (const char* name : {"grasp", "glitch"}) {
    teleop::RunOptions o;
    o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
    o.scenario = name;
    o.duration = 3.0;  // 3000 cycles
    o.record_path = record;
    if (std::string(name) == "glitch") o.interlock_at = 1.0;  // the interlock's braking and its stop meter too
    long cycles = 0, allocations = 0, mark = 0;
    g_locks = 0;
    g_writes = 0;
    const nlohmann::json r = teleop::run(o, [&](const teleop::CycleView& v) {
      t_watch = false;
      if (cycles >= 10) allocations += test::thread_allocations() - mark;  // the loop since the previous cycle's call
      ++cycles;
      mark = test::thread_allocations();
      t_watch = cycles >= 10 && v.k + 1 < 3000;  // from the tenth cycle to the last (the run's end allocates)
    });
    t_watch = false;
    EXPECT_EQ(cycles, 3000) << name;
    EXPECT_EQ(r.value("ended", ""), "input_done") << name;
    if (std::string(name) == "glitch") {
      EXPECT_TRUE(r.contains("interlock_stops")) << "the interlock engaged";
    }
    EXPECT_EQ(allocations, 0) << name;
    EXPECT_EQ(g_locks.load(), 0) << name;
    EXPECT_EQ(g_writes.load(), 0) << name;
    std::ifstream in(record);
    long lines = 0;
    for (std::string line; std::getline(in, line);) ++lines;
    EXPECT_GT(lines, 3000 / 10) << name << ": the samples and the feedback at 100 Hz, recorded";
  }
  std::remove(record.c_str());
}

// The recorders' writer thread (src/taps/line_writer.hpp): every record in order; full,
// a real-time run drops and counts, a headless one waits for the writer.
std::atomic<bool> g_go{false};
void write_held(std::ostream& out, const int& v) {
  while (!g_go.load()) std::this_thread::yield();  // the writer held until the test lets it go
  out << v << '\n';
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(LineWriter, WritesEveryRecordInOrderAndDropsOnlyInRealTime) {
  using Writer = teleop::LineWriter<int, void (*)(std::ostream&, const int&)>;
  const std::string path = ::testing::TempDir() + "ulna_line_writer.txt";
  for (const bool headless : {false, true}) {
    g_go = false;
    Writer w(path, &write_held, headless, 4);
    std::thread release;
    for (int v = 0; v < 6; ++v) {
      if (headless && v == 4) release = std::thread([] { g_go = true; });  // the writer goes on; the loop waited for it
      if (int* slot = w.claim()) {
        *slot = v;
        w.publish();
      }
    }
    g_go = true;
    if (release.joinable()) release.join();
    ASSERT_TRUE(w.close());
    const std::vector<std::string> lines = lines_of(path);
    if (headless) {
      EXPECT_EQ(w.dropped(), 0);
      EXPECT_EQ(lines, (std::vector<std::string>{"0", "1", "2", "3", "4", "5"}));
    } else {  // four queued (the first held in the writer), two dropped
      EXPECT_EQ(w.dropped(), 2);
      EXPECT_EQ(lines, (std::vector<std::string>{"0", "1", "2", "3"}));
    }
  }
  std::remove(path.c_str());
}

TEST(LineWriter, AFileThatCannotBeWrittenIsNamed) {
  try {
    teleop::LineWriter<int, void (*)(std::ostream&, const int&)> w("/nonexistent-dir/x.txt", &write_held, true);
    FAIL() << "opened";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "cannot write /nonexistent-dir/x.txt");
  }
}

void write_refused(std::ostream&, const int&) { throw std::runtime_error("a record that cannot be formatted"); }

TEST(LineWriter, ARecordItCannotWriteFailsTheFile) {
  const std::string path = ::testing::TempDir() + "ulna_line_writer_refused.txt";
  teleop::LineWriter<int, void (*)(std::ostream&, const int&)> w(path, &write_refused, true);
  *w.claim() = 1;
  w.publish();
  EXPECT_FALSE(w.close());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ulna
