// The loop thread's real-time priority (src/teleop/loop_priority.hpp).
#include "teleop/loop_priority.hpp"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace ulna::teleop {

LoopPriority::LoopPriority() {
  ::pthread_getschedparam(::pthread_self(), &policy_, &param_);
  sched_param fifo{};
  fifo.sched_priority = 20;
  if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &fifo) == 0) {
    got_ = "SCHED_FIFO 20";
    return;
  }
  tid_ = static_cast<id_t>(::syscall(SYS_gettid));
  nice_ = ::getpriority(PRIO_PROCESS, tid_);
  if (::setpriority(PRIO_PROCESS, tid_, -10) == 0) {
    got_ = "nice -10";
    return;
  }
  got_ = "none (no permission for SCHED_FIFO or a negative nice)";
}

LoopPriority::~LoopPriority() {
  if (got_ == "SCHED_FIFO 20") ::pthread_setschedparam(::pthread_self(), policy_, &param_);
  if (got_ == "nice -10") ::setpriority(PRIO_PROCESS, tid_, nice_);
}

}  // namespace ulna::teleop
