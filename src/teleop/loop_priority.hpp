// ulna — a real-time loop's thread at a real-time priority while it runs, where the system
// allows it: SCHED_FIFO 20, else nice -10, else as it was (said in the run's or node's report).
// Restored when it goes. The control loop (src/teleop/loop.cpp) and the simulated robot's
// nodes, which stand in for a robot's own board and its real-time loop (src/programs/robot_node.cpp, unitree_robot_node.cpp).
#pragma once

#include <sched.h>
#include <sys/types.h>

#include <string>

namespace ulna::teleop {

class LoopPriority {
 public:
  LoopPriority();
  ~LoopPriority();
  LoopPriority(const LoopPriority&) = delete;
  LoopPriority& operator=(const LoopPriority&) = delete;
  /// "SCHED_FIFO 20", "nice -10" or "none (...)".
  const std::string& got() const { return got_; }

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  id_t tid_ = 0;
  int nice_ = 0;
  std::string got_;
};

}  // namespace ulna::teleop
