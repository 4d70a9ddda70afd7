// ulna — a bounded single-producer single-consumer queue of fixed-width rows of doubles, all
// allocated up front: the control cycle hands rows to a writer thread without allocating,
// locking or waiting (claim() returns nullptr when full: the caller counts a drop).
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

namespace ulna::teleop {

class RowRing {
 public:
  /// `capacity` rows (at least 2) of `width` doubles each.
  RowRing(std::size_t capacity, std::size_t width) : cap_(capacity < 2 ? 2 : capacity), width_(width), buf_(cap_ * width_, 0.0) {}

  std::size_t width() const noexcept { return width_; }
  std::size_t capacity() const noexcept { return cap_; }

  /// Producer: the next free row to fill, or nullptr when the queue is full.
  double* claim() noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= cap_) return nullptr;
    return buf_.data() + (h % cap_) * width_;
  }
  /// Producer: the row claimed is complete; the consumer may take it.
  void publish() noexcept { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Consumer: the oldest row, or nullptr when there is none.
  const double* peek() const noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return nullptr;
    return buf_.data() + (t % cap_) * width_;
  }
  /// Consumer: done with the row peek() gave.
  void pop() noexcept { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Rows waiting (either side; a snapshot).
  std::size_t size() const noexcept { return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire); }

 private:
  std::size_t cap_, width_;
  std::vector<double> buf_;
  alignas(64) std::atomic<std::size_t> head_{0};  ///< rows published (the producer's)
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< rows consumed (the consumer's)
};

}  // namespace ulna::teleop
