// Test helper: polls a condition every 2 ms until it holds or the timeout passes.
#pragma once

#include <chrono>
#include <thread>

namespace ulna::test {

template <class Pred>
bool wait_for(Pred p, std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return p();
}

}  // namespace ulna::test
