// ulna — Unitree's motion switcher over its request/response API on DDS (docs/unitree.md, "The
// motion switcher"): the service that runs the robot's own locomotion controller. rt/lowcmd
// drives every motor, so on a real G1 or H1 that controller must be released first, as
// Unitree's low-level examples do (CheckMode, then ReleaseMode).
//
// The client writes unitree_api Request_ on rt/api/motion_switcher/request and reads Response_
// on rt/api/motion_switcher/response (idl/unitree_api.idl); every request has its own id, and
// only the answer carrying that id and api id is taken; every request has a timeout.
// The server is what ulna's simulated G1 (`ulna node robot --protocol unitree-hg`) answers with.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace ulna::dds {
class Participant;
}

namespace ulna::unitree {

inline constexpr const char* kSwitcherRequestTopic = "rt/api/motion_switcher/request";
inline constexpr const char* kSwitcherResponseTopic = "rt/api/motion_switcher/response";
/// Unitree's API ids (unitree_sdk2, include/unitree/robot/b2/motion_switcher/motion_switcher_api.hpp).
inline constexpr std::int64_t kCheckModeApi = 1001;
inline constexpr std::int64_t kSelectModeApi = 1002;
inline constexpr std::int64_t kReleaseModeApi = 1003;

/// What CheckMode answers: the robot's form ("0" standard) and its locomotion mode's name,
/// empty when released.
struct LocomotionMode {
  std::string form;
  std::string name;
  bool released() const noexcept { return name.empty(); }
  /// The name, or "none" when released.
  std::string shown() const { return name.empty() ? "none" : name; }
};

/// No answer within the timeout (nothing on the topics, or no answer to this request).
class SwitcherTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Unitree's description of a motion switcher error code (7001-7009), or "unknown code".
std::string switcher_code_text(std::int32_t code);

class MotionSwitcherClient {
 public:
  /// Readers and writers on `p`'s domain; `timeout` [s] bounds each request (discovery included).
  MotionSwitcherClient(dds::Participant& p, int domain, double timeout = 2.0);
  ~MotionSwitcherClient();
  MotionSwitcherClient(const MotionSwitcherClient&) = delete;
  MotionSwitcherClient& operator=(const MotionSwitcherClient&) = delete;

  /// CheckMode (1001). Throws SwitcherTimeout, or std::runtime_error on an error code or an
  /// answer that is not Unitree's JSON.
  LocomotionMode check_mode();
  /// ReleaseMode (1003): the robot's locomotion controller lets go (its legs go limp). Sent
  /// once, after a CheckMode this client has had answered.
  void release_mode();
  long requests() const noexcept { return requests_; }

 private:
  struct Dds;
  /// One call: the answer's data (JSON text); throws as check_mode says.
  std::string call(std::int64_t api_id, const char* what);
  std::unique_ptr<Dds> dds_;
  int domain_;
  double timeout_;
  std::int64_t next_id_;
  long requests_ = 0;           ///< requests written (a CheckMode resent counts each time)
  bool answered_once_ = false;  ///< the server has answered this client: it knows its writer
};

/// A motion switcher that answers CheckMode with `mode` ("" released) and ReleaseMode by
/// releasing: ulna's simulated robots, which have no locomotion controller of their own.
class MotionSwitcherServer {
 public:
  MotionSwitcherServer(dds::Participant& p, std::string mode);
  ~MotionSwitcherServer();
  MotionSwitcherServer(const MotionSwitcherServer&) = delete;
  MotionSwitcherServer& operator=(const MotionSwitcherServer&) = delete;
  /// Answers every request waiting (never blocks); returns how many.
  int poll();
  long requests() const noexcept { return requests_; }
  const std::string& mode() const noexcept { return mode_; }

 private:
  struct Dds;
  std::unique_ptr<Dds> dds_;
  std::string mode_;
  long requests_ = 0;
};

/// What `ulna run --unitree-channel lowcmd` needs before it drives every motor.
struct LowCmdGate {
  bool release = false;  ///< --release-locomotion: release an active controller, check again
  bool dry_run = false;  ///< say what would be done, change nothing, refuse nothing
  double settle = 5.0;   ///< after ReleaseMode, check again for this long [s]
};

/// The robot's locomotion controller, for rt/lowcmd: returns (and writes to `log`, if not
/// null) what was found and done. Throws std::runtime_error saying why and what to do when
/// the controller is active and not to be released, when it stays active after ReleaseMode,
/// or (SwitcherTimeout) when no motion switcher answers.
std::string gate_lowcmd(MotionSwitcherClient& c, const LowCmdGate& g, std::FILE* log);

}  // namespace ulna::unitree
