// ulna — a tap's text file written by a thread of its own: the loop hands it plain records
// through a bounded single-producer single-consumer queue allocated up front (no allocation,
// lock or I/O on the loop's side), the thread formats and writes them in order. Full: a
// headless run waits for the thread (nothing lost), a real-time one drops the record and
// counts it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ulna::teleop {

/// `Format` is callable as format(std::ostream&, const Item&) on the writer's thread.
template <class Item, class Format>
class LineWriter {
 public:
  /// Opens `path` (throws std::runtime_error "cannot write PATH") and starts the thread.
  LineWriter(const std::string& path, Format format, bool block_when_full, std::size_t capacity = 4096)
      : path_(path), format_(std::move(format)), block_(block_when_full), ring_(capacity < 2 ? 2 : capacity) {
    out_.open(path);
    if (!out_) throw std::runtime_error("cannot write " + path);
    thread_ = std::thread([this] { drain(); });
  }
  ~LineWriter() { stop(); }
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;

  /// The loop's side: a slot for the next record, or nullptr (full, real time: dropped, counted).
  Item* claim() noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    while (h - tail_.load(std::memory_order_acquire) >= ring_.size()) {
      if (!block_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return nullptr;
      }
      std::this_thread::yield();  // headless: simulated time waits for the writer
    }
    return &ring_[h % ring_.size()];
  }
  /// The record claimed is complete.
  void publish() noexcept { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Drains the queue, stops the thread and closes the file; false: a write (or a record's
  /// formatting) failed.
  bool close() {
    stop();
    if (out_.is_open()) out_.close();
    return static_cast<bool>(out_) && !failed_.load(std::memory_order_relaxed);
  }
  long dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  const std::string& path() const noexcept { return path_; }

 private:
  void stop() {
    stopping_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }
  void drain() {
    for (;;) {
      const bool last = stopping_.load(std::memory_order_acquire);  // read before the queue: nothing missed
      std::size_t t = tail_.load(std::memory_order_relaxed);
      while (t != head_.load(std::memory_order_acquire)) {
        try {
          format_(out_, ring_[t % ring_.size()]);
        } catch (const std::exception&) {  // a record that cannot be written: the file is not complete
          failed_.store(true, std::memory_order_relaxed);
        }
        tail_.store(++t, std::memory_order_release);
      }
      if (last) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // 4096 records hold seconds of a run
    }
  }

  std::string path_;
  Format format_;
  bool block_;
  std::vector<Item> ring_;
  std::ofstream out_;
  alignas(64) std::atomic<std::size_t> head_{0};  ///< records published (the loop's)
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< records written (the thread's)
  std::atomic<bool> stopping_{false}, failed_{false};
  std::atomic<long> dropped_{0};
  std::thread thread_;
};

}  // namespace ulna::teleop
