#include "episode/episode_file.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "episode/layout.hpp"

namespace ulna::episode {
namespace {

namespace L = layout;

std::string type_name(hid_t type) {
  const H5T_class_t c = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (c == H5T_FLOAT) return "float" + std::to_string(8 * size);
  if (c == H5T_INTEGER) return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(8 * size);
  if (c == H5T_STRING) return "string";
  if (c == H5T_ENUM) return "enum";
  return "other";
}

/// Every dataset stepped at the episode's rate: (T, ...) with the same T.
constexpr const char* kPerStep[] = {L::kAction,   L::kQpos,       L::kQvel,     L::kEffort,   L::kTarget,
                                    L::kTrackerPose, L::kTrackerTime, L::kGlove, L::kGloveTime, L::kTouch,
                                    L::kFeedback, L::kMinDistance, L::kAvoidance, L::kMode,    L::kMjQpos,
                                    L::kMjQvel};
/// The datasets every episode has (the ALOHA ones).
constexpr const char* kRequired[] = {L::kTimestamps, L::kAction, L::kQpos, L::kQvel, L::kEffort};

}  // namespace

void EpisodeFile::fail(const std::string& what) const { throw std::runtime_error(path_ + ": " + what); }

namespace {

/// Reads the whole file's structure and small data in a child process; the child's fate: 0
/// read, 3 refused (the parent's own open will say why), a signal: HDF5 crashed on it.
int probe_in_child(const std::string& path) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return 0;  // cannot fork: read in-process, as without the probe
  if (pid == 0) {
    // no core dump of a crash on purpose
    const rlimit none{0, 0};
    ::setrlimit(RLIMIT_CORE, &none);
    try {
      const EpisodeFile f(path, /*probe=*/false);
      for (const auto& d : f.info().datasets) {
        if (d.path.find("/images/") != std::string::npos || d.type == "string") continue;
        (void)f.all(d.path.c_str());
      }
      if (f.info().images && f.info().steps > 0) {
        std::vector<std::uint8_t> img;
        for (const bool right : {false, true}) {
          f.image(right, 0, img);
          f.image(right, f.info().steps - 1, img);
        }
      }
      (void)f.report();
    } catch (...) {
      std::_Exit(3);
    }
    std::_Exit(0);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 0;
}

}  // namespace

EpisodeFile::EpisodeFile(const std::string& path, bool probe) : path_(path) {
  h5::quiet_errors();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail("no such file");
  if (probe) {
    // 0 read, 3 refused (said below by the same checks in-process); anything else a crash (a
    // signal, or a sanitizer's exit status after catching one)
    const int r = probe_in_child(path);
    if (r != 0 && r != 3) {
      fail("damaged: the HDF5 library crashed reading it (" +
           (r >= 128 ? "signal " + std::to_string(r - 128) : "exit status " + std::to_string(r)) +
           "), so it is not read here (truncated, or bytes changed)");
    }
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) fail("not an HDF5 file");
  file_ = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file_) fail("HDF5 cannot open it (truncated or damaged)");
  EpisodeInfo& I = info_;
  I.path = path;
  const hid_t f = file_.get();
  double v = 0;
  I.complete = h5::read_attr(f, "complete", v) && v != 0.0;
  I.sim = !h5::read_attr(f, "sim", v) || v != 0.0;
  if (!h5::read_attr(f, "rate_hz", I.rate_hz) || !(I.rate_hz > 0) || !std::isfinite(I.rate_hz)) {
    fail("no positive attribute rate_hz (not an episode written by ulna run --record-episode?)");
  }
  h5::read_attr(f, "control_period_s", I.control_period_s);
  if (h5::read_attr(f, "dropped_steps", v)) I.dropped_steps = std::lround(v);
  if (h5::read_attr(f, "dropped_control_rows", v)) I.dropped_control_rows = std::lround(v);
  h5::read_attr(f, "joint_names", I.joint_names);
  h5::read_attr(f, "touch_names", I.touch_names);
  h5::read_attr(f, "camera_names", I.camera_names);
  h5::read_attr(f, "robot_model", I.robot_model);
  h5::read_attr(f, "robot_model_name", I.robot_model_name);
  h5::read_attr(f, "robot_model_sha256", I.robot_model_sha256);
  h5::read_attr(f, "ulna_version", I.ulna_version);
  h5::read_attr(f, "created", I.created);
  h5::read_attr(f, "format", I.format);
  h5::read_attr(f, "operator_calibration", I.operator_calibration);
  h5::read_attr(f, "camera_intrinsics", I.camera_intrinsics);
  h5::read_attr(f, "control_config", I.control_config);
  if (h5::read_attr(f, "scenario", I.source)) {
    I.source_kind = "scenario";
  } else if (h5::read_attr(f, "session", I.source)) {
    I.source_kind = "session";
  }
  for (const char* name : kRequired) {
    if (!h5::exists(f, name)) fail(std::string("no dataset ") + name);
  }
  // the shapes, before any value is read
  auto shape = [&](const char* name) {
    const h5::Handle ds = open_dataset(name);
    const std::vector<hsize_t> d = h5::dims(ds.get());
    const h5::Handle t(H5Dget_type(ds.get()));
    if (std::none_of(I.datasets.begin(), I.datasets.end(), [&](const DatasetInfo& x) { return x.path == name; }))
      I.datasets.push_back({name, std::vector<std::uint64_t>(d.begin(), d.end()), t ? type_name(t.get()) : "?"});
    if (d.empty()) fail(std::string(name) + ": a scalar, expected rows");
    return d;
  };
  const auto td = shape(L::kTimestamps);
  if (td.size() != 1) fail(std::string(L::kTimestamps) + ": expected one axis");
  I.steps = td[0];
  if (I.steps > kMaxSteps) fail(std::string(L::kTimestamps) + ": " + std::to_string(I.steps) + " steps, more than the reader's limit");
  for (const char* name : kPerStep) {
    if (!h5::exists(f, name)) continue;
    const auto d = shape(name);
    // /timestamps is appended last: a run killed inside a step leaves one row more elsewhere
    if (d[0] < I.steps || d[0] > I.steps + 1) {
      fail(std::string(name) + ": " + std::to_string(d[0]) + " rows, /timestamps has " + std::to_string(I.steps));
    }
    if (d.size() > 4) fail(std::string(name) + ": rank " + std::to_string(d.size()) + ", at most 4 expected");
    for (std::size_t k = 1; k < d.size(); ++k) {
      if (d[k] > kMaxJoints * 16) fail(std::string(name) + ": axis " + std::to_string(k) + " too long");
    }
  }
  // the per-side datasets' exact shapes (the viewer indexes them so)
  const struct {
    const char* name;
    std::vector<hsize_t> row;
  } sides[] = {{L::kTrackerPose, {2, L::kPoseFields}}, {L::kTrackerTime, {2}}, {L::kGlove, {2, L::kGloveFields}},
               {L::kGloveTime, {2}}, {L::kFeedback, {2, 5}}, {L::kAvoidance, {2}}, {L::kMode, {2}}};
  for (const auto& sd : sides) {
    if (!h5::exists(f, sd.name)) continue;
    const auto d = shape(sd.name);
    if (std::vector<hsize_t>(d.begin() + 1, d.end()) != sd.row) fail(std::string(sd.name) + ": not the documented shape");
  }
  const auto qd = shape(L::kQpos);
  if (qd.size() != 2 || qd[1] > kMaxJoints) fail(std::string(L::kQpos) + ": expected (T, n) with n <= 4096");
  if (!I.joint_names.empty() && I.joint_names.size() != qd[1]) {
    fail("joint_names has " + std::to_string(I.joint_names.size()) + " names, /observations/qpos " +
         std::to_string(qd[1]) + " columns");
  }
  for (const char* name : {L::kAction, L::kQvel, L::kEffort}) {
    const auto d = shape(name);
    if (d.size() != 2 || d[1] != qd[1]) fail(std::string(name) + ": expected the shape of /observations/qpos");
  }
  if (h5::exists(f, L::kImageLeft) && h5::exists(f, L::kImageRight)) {
    for (const char* name : {L::kImageLeft, L::kImageRight}) {
      const auto d = shape(name);
      if (d.size() != 4 || d[3] != 3 || d[1] > kMaxImageSide || d[2] > kMaxImageSide || d[1] == 0 || d[2] == 0) {
        fail(std::string(name) + ": expected (T, H, W, 3) with H, W <= 8192");
      }
      if (d[0] < I.steps || d[0] > I.steps + 1) fail(std::string(name) + ": not one image per step");
      if (I.images && (I.image_height != d[1] || I.image_width != d[2])) fail("the left and right images differ in size");
      I.image_height = d[1];
      I.image_width = d[2];
      I.images = true;
    }
    I.images = true;
  }
  if (h5::exists(f, L::kControlT)) {
    const auto d = shape(L::kControlT);
    I.control_rows = d[0];
    if (I.control_rows > kMaxSteps * 100) fail(std::string(L::kControlT) + ": too many rows");
    for (const char* name : {L::kControlQ, L::kControlV, L::kControlA, L::kControlTau}) {
      if (!h5::exists(f, name)) fail(std::string("no dataset ") + name);
      const auto e = shape(name);
      if (e.size() != 2 || e[1] != qd[1]) fail(std::string(name) + ": expected (Tc, n)");
      I.control_rows = std::min<std::uint64_t>(I.control_rows, e[0]);
    }
  }
  if (I.steps > 0) {
    const auto first = rows(L::kTimestamps, 0, 1), last = rows(L::kTimestamps, I.steps - 1, 1);
    I.t0 = first[0];
    I.t1 = last[0];
  }
}

h5::Handle EpisodeFile::open_dataset(const char* name) const {
  if (!h5::exists(file_.get(), name)) fail(std::string("no dataset ") + name);
  h5::Handle ds(H5Dopen2(file_.get(), name, H5P_DEFAULT));
  if (!ds) fail(std::string("cannot open ") + name);
  return ds;
}

std::vector<double> EpisodeFile::rows(const char* name, std::uint64_t first, std::uint64_t count) const {
  const h5::Handle ds = open_dataset(name);
  const std::vector<hsize_t> d = h5::dims(ds.get());
  constexpr std::uint64_t kMaxValues = std::uint64_t{1} << 28;  // 2 GiB of doubles at once
  std::uint64_t row = 1;
  for (std::size_t k = 1; k < d.size(); ++k) {
    if (d[k] != 0 && row > kMaxValues / d[k]) fail(std::string(name) + ": rows too large");
    row *= d[k];
  }
  if (d.empty() || first > d[0] || count > d[0] - first) fail(std::string(name) + ": rows past its end");
  if (row != 0 && count > kMaxValues / row) fail(std::string(name) + ": more than 2 GiB asked at once");
  std::vector<double> out;
  try {
    h5::read_rows(ds.get(), first, count, out);
  } catch (const std::exception& e) {
    fail(std::string(name) + ": " + e.what());
  }
  return out;
}

std::vector<double> EpisodeFile::all(const char* name) const {
  const h5::Handle ds = open_dataset(name);
  const std::vector<hsize_t> d = h5::dims(ds.get());
  return rows(name, 0, d.empty() ? 0 : std::min<std::uint64_t>(d[0], std::string(name).rfind("/ulna/control", 0) == 0
                                                                          ? info_.control_rows
                                                                          : info_.steps));
}

void EpisodeFile::image(bool right, std::uint64_t i, std::vector<std::uint8_t>& rgb) const {
  if (!info_.images) fail("no images");
  if (i >= info_.steps) fail("image " + std::to_string(i) + " past the last step");
  const char* name = right ? L::kImageRight : L::kImageLeft;
  const h5::Handle ds = open_dataset(name);
  try {
    h5::read_rows(ds.get(), i, 1, rgb);
  } catch (const std::exception& e) {
    fail(std::string(name) + ": " + e.what());
  }
}

nlohmann::json EpisodeFile::report() const {
  if (!h5::exists(file_.get(), L::kReport)) return nullptr;
  const h5::Handle ds = open_dataset(L::kReport);
  const h5::Handle t(H5Dget_type(ds.get()));
  if (!t || H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) <= 0) fail(std::string(L::kReport) + ": not a string");
  const h5::Handle space(H5Dget_space(ds.get()));
  if (!space || H5Sget_simple_extent_npoints(space.get()) != 1) fail(std::string(L::kReport) + ": not one string");
  const h5::Handle mt = h5::string_type();
  char* p = nullptr;
  if (H5Dread(ds.get(), mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0) fail(std::string(L::kReport) + ": cannot read");
  const std::string s = p ? p : "";
  if (p) H5free_memory(p);
  auto j = nlohmann::json::parse(s, nullptr, false);
  if (j.is_discarded()) fail(std::string(L::kReport) + ": not JSON");
  return j;
}

nlohmann::json EpisodeFile::summary() const {
  const EpisodeInfo& I = info_;
  nlohmann::json ds = nlohmann::json::array();
  for (const auto& d : I.datasets) ds.push_back({{"path", d.path}, {"shape", d.dims}, {"dtype", d.type}});
  return {{"path", I.path},
          {"complete", I.complete},
          {"format", I.format},
          {"sim", I.sim},
          {"rate_hz", I.rate_hz},
          {"control_period_s", I.control_period_s},
          {"steps", I.steps},
          {"control_rows", I.control_rows},
          {"duration_s", I.duration_s()},
          {"t0", I.t0},
          {"t1", I.t1},
          {"dropped_steps", I.dropped_steps},
          {"dropped_control_rows", I.dropped_control_rows},
          {"joints", I.joint_names.size()},
          {"joint_names", I.joint_names},
          {"touch_names", I.touch_names},
          {"images", I.images ? nlohmann::json{{"cameras", I.camera_names}, {"width", I.image_width}, {"height", I.image_height}}
                              : nlohmann::json(nullptr)},
          {"robot_model", I.robot_model},
          {"robot_model_name", I.robot_model_name},
          {"robot_model_sha256", I.robot_model_sha256},
          {I.source_kind.empty() ? "source" : I.source_kind, I.source},
          {"ulna_version", I.ulna_version},
          {"created", I.created},
          {"datasets", ds}};
}

}  // namespace ulna::episode
