// ulna — Unitree's motion switcher: motion_switcher.hpp.
#include "unitree/motion_switcher.hpp"

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds/endpoint.hpp"
#include "unitree/qos.hpp"
#include "unitree_apiPubSubTypes.h"

namespace ulna::unitree {

namespace fd = eprosima::fastdds::dds;
using Request = unitree_api::msg::dds_::Request_;
using Response = unitree_api::msg::dds_::Response_;
using RequestType = unitree_api::msg::dds_::Request_PubSubType;
using ResponseType = unitree_api::msg::dds_::Response_PubSubType;

namespace {

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

const char* api_name(std::int64_t api) {
  return api == kCheckModeApi ? "CheckMode" : api == kSelectModeApi ? "SelectMode" : api == kReleaseModeApi ? "ReleaseMode" : "?";
}

}  // namespace

std::string switcher_code_text(std::int32_t code) {
  // Unitree's motion switcher error codes (its service interface's list)
  switch (code) {
    case 7001:
      return "request parameter error";
    case 7002:
      return "service busy, try again";
    case 7004:
      return "unsupported mode name";
    case 7005:
      return "internal command execution error";
    case 7006:
      return "check command execution error";
    case 7007:
      return "switch command execution error";
    case 7008:
      return "release command execution error";
    case 7009:
      return "custom configuration error";
    default:
      return "unknown code";
  }
}

struct MotionSwitcherClient::Dds {
  dds::Writer<RequestType> request;
  dds::Reader<ResponseType> response;
  explicit Dds(dds::Participant& p)
      : request(p, kSwitcherRequestTopic, api_writer_qos()), response(p, kSwitcherResponseTopic, api_reader_qos()) {}
};

MotionSwitcherClient::MotionSwitcherClient(dds::Participant& p, int domain, double timeout)
    : dds_(std::make_unique<Dds>(p)), domain_(domain), timeout_(timeout), next_id_(dds::wall_clock_ns()) {}

MotionSwitcherClient::~MotionSwitcherClient() = default;

std::string MotionSwitcherClient::call(std::int64_t api_id, const char* what) {
  const double t_end = steady_s() + timeout_;
  const std::string where = std::string(api_name(api_id)) + " (" + what + ")";
  auto timed_out = [&](const char* why) {
    char t[32];
    std::snprintf(t, sizeof t, "%.1f", timeout_);
    return SwitcherTimeout("the robot's motion switcher did not answer " + std::string(api_name(api_id)) + " within " + t +
                           " s on DDS domain " + std::to_string(domain_) + ": " + why +
                           "; check the network and domain (docs/unitree.md, \"Bringing up a real G1 or H1\"), and that the "
                           "robot runs Unitree's motion_switcher service (" +
                           kSwitcherRequestTopic + ")");
  };
  // a volatile request written before the server's reader matched would be lost
  while (dds_->request.matched() == 0 || dds_->response.matched_writers() == 0) {
    if (steady_s() >= t_end) throw timed_out("no reader of rt/api/motion_switcher/request or no writer of .../response");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  Request rq;
  const std::int64_t id = next_id_++;
  rq.header().identity().id(id);
  rq.header().identity().api_id(api_id);
  rq.header().policy().noreply(false);
  rq.parameter("{}");
  // A matched writer does not mean the server's reader has matched it (discovery is not
  // symmetric), and a volatile reader drops what came before: CheckMode, which changes nothing,
  // is sent again with the same id every kResend until answered; any other call only once the
  // server has answered this client (then it knows the writer).
  if (api_id != kCheckModeApi && !answered_once_) check_mode();
  constexpr double kResend = 0.05;  // [s] a few small requests while discovery completes
  double next_send = 0.0;
  std::string data;
  bool answered = false;
  std::int32_t code = 0;
  while (!answered) {
    if (steady_s() >= t_end) throw timed_out("no answer carried this request's id");
    if (steady_s() >= next_send) {
      ++requests_;
      dds_->request.write(rq);
      next_send = api_id == kCheckModeApi ? steady_s() + kResend : 1e300;
    }
    dds_->response.wait(std::max(1e-3, std::min(0.05, t_end - steady_s())));
    dds_->response.take_each([&](const Response& m) {
      if (answered || m.header().identity().id() != id || m.header().identity().api_id() != api_id) return;  // another client's
      answered = true;
      code = m.header().status().code();
      data = m.data();
    });
  }
  answered_once_ = true;
  if (code != 0) {
    throw std::runtime_error("the robot's motion switcher answered " + where + " with code " + std::to_string(code) + " (" +
                             switcher_code_text(code) + ")");
  }
  return data;
}

LocomotionMode MotionSwitcherClient::check_mode() {
  const std::string data = call(kCheckModeApi, "the locomotion mode");
  const auto j = nlohmann::json::parse(data, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("name") || !j["name"].is_string()) {
    throw std::runtime_error(std::string(kSwitcherResponseTopic) + ": CheckMode's answer is not {\"name\": MODE, ...}: '" +
                             data.substr(0, 200) + "'");
  }
  LocomotionMode m;
  m.name = j["name"].get<std::string>();
  if (j.contains("form") && j["form"].is_string()) m.form = j["form"].get<std::string>();
  return m;
}

void MotionSwitcherClient::release_mode() { call(kReleaseModeApi, "release the locomotion controller"); }

struct MotionSwitcherServer::Dds {
  dds::Reader<RequestType> request;
  dds::Writer<ResponseType> response;
  explicit Dds(dds::Participant& p)
      : request(p, kSwitcherRequestTopic, api_reader_qos()), response(p, kSwitcherResponseTopic, api_writer_qos()) {}
};

MotionSwitcherServer::MotionSwitcherServer(dds::Participant& p, std::string mode)
    : dds_(std::make_unique<Dds>(p)), mode_(std::move(mode)) {}

MotionSwitcherServer::~MotionSwitcherServer() = default;

int MotionSwitcherServer::poll() {
  return dds_->request.take_each([&](const Request& rq) {
    ++requests_;
    if (rq.header().policy().noreply()) return;
    Response a;
    a.header().identity(rq.header().identity());
    const std::int64_t api = rq.header().identity().api_id();
    if (api == kCheckModeApi) {
      a.data(nlohmann::json{{"form", "0"}, {"name", mode_}}.dump());
    } else if (api == kReleaseModeApi) {
      mode_.clear();
    } else {
      a.header().status().code(7001);
    }
    dds_->response.write(a);
  });
}

std::string gate_lowcmd(MotionSwitcherClient& c, const LowCmdGate& g, std::FILE* log) {
  auto say = [&](const std::string& s) {
    if (log) std::fprintf(log, "ulna run: %s\n", s.c_str());
    return s;
  };
  if (g.release) {
    say("--release-locomotion: the robot must be hung (on its gantry, feet off the ground): releasing its locomotion "
        "controller makes its legs go limp");
  }
  LocomotionMode m;
  try {
    m = c.check_mode();
  } catch (const std::exception& e) {
    if (!g.dry_run) throw;
    return say(std::string("dry run: a real run on rt/lowcmd would be refused: ") + e.what());
  }
  if (m.released())
    return say("the robot's locomotion controller is released (motion switcher: none): rt/lowcmd may drive every motor");
  const std::string active = "the robot's locomotion controller '" + m.name + "' is active (motion switcher)";
  if (g.dry_run) {
    return say("dry run: " + active +
               (g.release ? "; a real run would release it (ReleaseMode), check again and proceed"
                          : "; a real run would be refused without --release-locomotion"));
  }
  if (!g.release) {
    throw std::runtime_error("--unitree-channel lowcmd drives every motor, but " + active +
                             ": hang the robot and give --release-locomotion (ulna releases it; the legs go limp), or use "
                             "--unitree-channel arm_sdk (the arms only, the robot keeps its balance; docs/unitree.md)");
  }
  say(active + ": releasing it (ReleaseMode)");
  c.release_mode();
  const double t_end = steady_s() + g.settle;
  for (;;) {
    m = c.check_mode();
    if (m.released()) return say("the locomotion controller is released (motion switcher: none): rt/lowcmd drives every motor");
    if (steady_s() >= t_end) {
      throw std::runtime_error("the robot's motion switcher accepted ReleaseMode but still reports '" + m.name + "' after " +
                               std::to_string(static_cast<int>(g.settle)) + " s: not driving rt/lowcmd (docs/unitree.md)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

}  // namespace ulna::unitree
