#include "taps/episode_recorder.hpp"

#include <openssl/evp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <future>
#include <limits>
#include <stdexcept>

#include "episode/h5.hpp"
#include "episode/layout.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/robot_context.hpp"

#ifndef ULNA_VERSION
#define ULNA_VERSION "unknown"
#endif

namespace ulna::teleop {
namespace {

using nlohmann::json;
namespace L = episode::layout;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Where each quantity sits in a step row (offsets in doubles).
struct StepLayout {
  std::size_t t, q, qd, effort, action, target, tracker, tracker_t, glove, glove_t, touch, feedback, min, avoidance, mode,
      mj_qpos, mj_qvel, width;
  StepLayout(std::size_t n, std::size_t nt, std::size_t nq, std::size_t nv) {
    std::size_t o = 0;
    auto take = [&o](std::size_t k) {
      const std::size_t at = o;
      o += k;
      return at;
    };
    t = take(1);
    q = take(n);
    qd = take(n);
    effort = take(n);
    action = take(n);
    target = take(n);
    tracker = take(2 * L::kPoseFields);
    tracker_t = take(2);
    glove = take(2 * L::kGloveFields);
    glove_t = take(2);
    touch = take(nt);
    feedback = take(2 * hand::kFingers);
    min = take(geometry::kCategories);
    avoidance = take(2);
    mode = take(2);
    mj_qpos = take(nq);
    mj_qvel = take(nv);
    width = o;
  }
};

/// A control-rate row: t, q_cmd, v_cmd, a_cmd, tau.
constexpr std::size_t control_width(std::size_t n) { return 1 + 4 * n; }

void copy(std::span<const double> from, double* to, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) to[i] = i < from.size() ? from[i] : kNaN;
}

std::string now_iso8601() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

std::string model_hash(const mjModel* m) {
  const int size = mj_sizeModel(m);
  std::vector<unsigned char> buf(static_cast<std::size_t>(size));
  mj_saveModel(m, nullptr, buf.data(), size);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(buf.data(), buf.size(), md, &len, EVP_sha256(), nullptr) != 1) return "";
  std::string hex;
  char b[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

/// A step on its way from the render thread to the HDF5 thread.
struct Frame {
  std::vector<double> row;
  Image left, right;
};
constexpr std::size_t kFramesInFlight = 4;

/// The writer threads' state: the file, its datasets, the render context, buffers.
struct EpisodeRecorder::Writer {
  std::string path;
  h5::Handle file;
  StepLayout lay;
  std::size_t n, nt, nq, nv;
  const mjModel* model;
  int cam_left = -1, cam_right = -1;
  // the datasets
  h5::Growing timestamps, qpos, qvel, effort, action, target, tracker, tracker_t, glove, glove_t, touch, feedback, min, avoidance,
      mode, mj_qpos, mj_qvel, img_left, img_right;
  h5::Growing c_t, c_q, c_v, c_a, c_tau;
  std::vector<double> c_buf[5];  ///< control rows not yet written (each dataset's values)
  std::vector<std::int8_t> mode_buf;
  std::string error;  ///< the writer's failure, if any (under mutex)
  std::atomic<bool> failed{false};
  std::mutex mutex;  ///< guards frames, rendered_all, error
  std::condition_variable cv;
  std::deque<Frame> frames;  ///< rendered steps waiting for the HDF5 thread
  bool rendered_all = false;
  long steps = 0, flushes = 0, control_rows = 0;
  double first_t = kNaN, last_t = kNaN, write_s = 0.0, render_s = 0.0;
  std::vector<double> last_qpos, last_action;

  Writer(const std::string& p, std::size_t n_, std::size_t nt_, std::size_t nq_, std::size_t nv_, const mjModel* m)
      : path(p), lay(n_, nt_, nq_, nv_), n(n_), nt(nt_), nq(nq_), nv(nv_), model(m) {}

  void write_step(const double* r, const Image* left, const Image* right) {
    qpos.append(r + lay.q, 1);
    qvel.append(r + lay.qd, 1);
    effort.append(r + lay.effort, 1);
    action.append(r + lay.action, 1);
    target.append(r + lay.target, 1);
    tracker.append(r + lay.tracker, 1);
    tracker_t.append(r + lay.tracker_t, 1);
    glove.append(r + lay.glove, 1);
    glove_t.append(r + lay.glove_t, 1);
    if (nt > 0) touch.append(r + lay.touch, 1);
    feedback.append(r + lay.feedback, 1);
    min.append(r + lay.min, 1);
    avoidance.append(r + lay.avoidance, 1);
    mode_buf = {static_cast<std::int8_t>(r[lay.mode]), static_cast<std::int8_t>(r[lay.mode + 1])};
    mode.append(mode_buf.data(), 1);
    mj_qpos.append(r + lay.mj_qpos, 1);
    mj_qvel.append(r + lay.mj_qvel, 1);
    if (left) img_left.append(left->rgb.data(), 1);
    if (right) img_right.append(right->rgb.data(), 1);
    timestamps.append(r + lay.t, 1);  // last: a step is in the episode once its time is (a reader's row count)
    if (std::isnan(first_t)) first_t = r[lay.t];
    last_t = r[lay.t];
    last_qpos.assign(r + lay.q, r + lay.q + n);
    last_action.assign(r + lay.action, r + lay.action + n);
    ++steps;
  }

  void take_control_row(const double* r) {
    c_buf[0].push_back(r[0]);
    for (int k = 0; k < 4; ++k) c_buf[k + 1].insert(c_buf[k + 1].end(), r + 1 + k * n, r + 1 + (k + 1) * n);
    ++control_rows;
  }

  void write_control_rows() {
    const hsize_t rows = c_buf[0].size();
    if (rows == 0) return;
    c_t.append(c_buf[0].data(), rows);
    c_q.append(c_buf[1].data(), rows);
    c_v.append(c_buf[2].data(), rows);
    c_a.append(c_buf[3].data(), rows);
    c_tau.append(c_buf[4].data(), rows);
    for (auto& b : c_buf) b.clear();
  }

  void write_counts(long dropped_steps, long dropped_rows) {
    h5::write_attr(file.get(), "steps", steps);
    h5::write_attr(file.get(), "dropped_steps", dropped_steps);
    h5::write_attr(file.get(), "dropped_control_rows", dropped_rows);
  }

  /// Closes every dataset, then the file (HDF5 keeps a file open while any object in it is).
  void close_all() noexcept {
    for (h5::Growing* g : {&timestamps, &qpos,     &qvel,      &effort,   &action, &target,    &tracker, &tracker_t,
                           &glove,      &glove_t,  &touch,     &feedback, &min,    &avoidance, &mode,    &mj_qpos,
                           &mj_qvel,    &img_left, &img_right, &c_t,      &c_q,    &c_v,       &c_a,     &c_tau}) {
      *g = h5::Growing();
    }
    file.reset();
  }

  void flush(long dropped_steps, long dropped_rows) {
    write_control_rows();
    write_counts(dropped_steps, dropped_rows);
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("cannot flush");
    ++flushes;
  }

  /// The file, its attributes and empty datasets, on disk before the first step; throws naming the file.
  void create_file(const EpisodeOptions& o, const sim::RobotContext& ctx, double control_period, const EpisodeMeta& meta);
  void write_attributes(const EpisodeOptions& o, const sim::RobotContext& ctx, double control_period, const EpisodeMeta& meta,
                        const std::vector<std::string>& joints, const std::vector<std::string>& touches);
  void create_step_datasets(const std::vector<std::string>& joints, const std::vector<std::string>& touches);
  void create_control_datasets(const std::vector<std::string>& joints);
  void create_image_datasets(const EpisodeOptions& o);

  /// The render thread's loop: each step from the queue, with its images, to the HDF5 thread,
  /// until stop is set and the queue is empty (or the HDF5 thread failed).
  void render_steps(RowRing& steps, const std::atomic<bool>& stop, const EpisodeOptions& o, sim::OffscreenRenderer* ren,
                    mjData* rd);
  void render_images(Frame& fr, const EpisodeOptions& o, sim::OffscreenRenderer& ren, mjData* rd);
};

namespace {

std::runtime_error episode_error(const std::string& path, const std::string& why) {
  return std::runtime_error("episode " + path + ": " + why);
}

/// Control cycles per step: the step rate must divide the control rate; the image size is checked too.
long checked_decimation(const EpisodeOptions& o, double control_period) {
  if (!(o.rate > 0) || !std::isfinite(o.rate)) throw episode_error(o.path, "the step rate must be positive");
  const double per = 1.0 / (o.rate * control_period);
  const long decimation = std::lround(per);
  if (decimation < 1 || std::abs(per - static_cast<double>(decimation)) > 1e-9 * per) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%g Hz is not the control rate (%g Hz) divided by a whole number", o.rate,
                  1.0 / control_period);
    throw episode_error(o.path, buf);
  }
  if (o.images && (o.image_width < 16 || o.image_height < 16 || o.image_width > 4096 || o.image_height > 4096)) {
    throw episode_error(o.path, "image size must be 16 to 4096 px a side");
  }
  return decimation;
}

/// An empty growing dataset, with its units attribute (none if units is null).
static_assert(L::kFingers == hand::kFingers && L::kDistanceCategories == geometry::kCategories &&
              L::kGloveFields == control::kGloveValues && L::kPoseFields == 7);

/// The episode's own sizes, for the schema's dimensions (layout::Dim).
struct Sizes {
  std::size_t joints = 0, touch = 0, nq = 0, nv = 0, height = 0, width = 0;
  hsize_t operator()(int dim) const {
    switch (dim) {
      case L::kJoints:
        return joints;
      case L::kTouchSensors:
        return touch;
      case L::kSimQpos:
        return nq;
      case L::kSimQvel:
        return nv;
      case L::kHeight:
        return height;
      case L::kWidth:
        return width;
      default:
        return static_cast<hsize_t>(dim);
    }
  }
};

/// One dataset as the schema (layout::kDatasets) has it: its type, row shape, compression
/// (`level` where the schema leaves it to the episode's option) and units.
h5::Growing dataset(hid_t f, const char* name, const Sizes& z, hsize_t rows_per_chunk, int level = 0) {
  const L::Dataset& d = L::dataset(name);
  std::vector<hsize_t> row;
  for (int k = 0; k < d.rank; ++k) row.push_back(z(d.row[static_cast<std::size_t>(k)]));
  const hid_t type = d.type == L::kInt8 ? H5T_NATIVE_INT8 : d.type == L::kUint8 ? H5T_NATIVE_UINT8 : H5T_NATIVE_DOUBLE;
  h5::Growing g(f, name, type, std::move(row), rows_per_chunk, d.deflate < 0 ? level : d.deflate);
  if (d.units) h5::write_attr(g.id(), "units", std::string(d.units));
  return g;
}

/// The glove dataset's fields: the wrist's two angles, then the hand's joints.
std::vector<std::string> glove_field_names() {
  std::vector<std::string> glove_fields{"wrist_pitch", "wrist_yaw"};
  for (int k = 0; k < kHandJoints; ++k) {
    glove_fields.push_back(k < 4 ? std::string("thumb_") + kThumbJointNames[static_cast<std::size_t>(k)]
                                 : std::string(kFingerNames[static_cast<std::size_t>(1 + (k - 4) / 4)]) + "_" +
                                       kFingerJointNames[static_cast<std::size_t>((k - 4) % 4)]);
  }
  return glove_fields;
}

}  // namespace

void EpisodeRecorder::Writer::create_file(const EpisodeOptions& o, const sim::RobotContext& ctx, double control_period,
                                          const EpisodeMeta& meta) {
  h5::quiet_errors();
  file = h5::Handle(H5Fcreate(o.path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!file) throw episode_error(o.path, "cannot create the file");
  try {
    std::vector<std::string> joints, touches;
    for (const auto& j : ctx.info.joints) joints.push_back(j.name);
    for (const auto& s : ctx.info.touch_sensors) touches.push_back(s);
    write_attributes(o, ctx, control_period, meta, joints, touches);
    const h5::Handle obs = h5::create_group(file.get(), "/observations");
    const h5::Handle ul = h5::create_group(file.get(), "/ulna");
    const h5::Handle ctl = h5::create_group(file.get(), "/ulna/control");
    const h5::Handle mj = h5::create_group(file.get(), "/observations/mujoco");
    create_step_datasets(joints, touches);
    create_control_datasets(joints);
    if (o.images) create_image_datasets(o);
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("cannot flush");
  } catch (const std::exception& e) {
    close_all();
    throw episode_error(o.path, e.what());
  }
}

void EpisodeRecorder::Writer::write_attributes(const EpisodeOptions& o, const sim::RobotContext& ctx, double control_period,
                                               const EpisodeMeta& meta, const std::vector<std::string>& joints,
                                               const std::vector<std::string>& touches) {
  const hid_t f = file.get();
  h5::write_attr_bool(f, "sim", meta.sim);
  h5::write_attr_bool(f, "complete", false);
  h5::write_attr(f, "format", std::string(L::kFormat));
  h5::write_attr(f, "rate_hz", o.rate);
  h5::write_attr(f, "control_period_s", control_period);
  h5::write_attr(f, "robot_model", ctx.model_path);
  const std::filesystem::path mp(ctx.model_path);
  h5::write_attr(f, "robot_model_name", (mp.parent_path().filename() / mp.filename()).string());
  h5::write_attr(f, "robot_model_sha256", model_hash(model));
  h5::write_attr(f, "joint_names", joints);
  h5::write_attr(f, "touch_names", touches);
  h5::write_attr(f, "side_names", std::vector<std::string>{"right", "left"});
  h5::write_attr(f, meta.is_session ? "session" : "scenario", meta.source);
  h5::write_attr(f, "operator_calibration", meta.operator_json);
  h5::write_attr(f, "control_config", meta.control_json);
  h5::write_attr(f, "ulna_version", std::string(ULNA_VERSION));
  h5::write_attr(f, "created", now_iso8601());
  write_counts(0, 0);
}

void EpisodeRecorder::Writer::create_step_datasets(const std::vector<std::string>& joints,
                                                   const std::vector<std::string>& touches) {
  const hid_t f = file.get();
  const Sizes z{n, nt, nq, nv};
  const hsize_t chunk = 64;  // rows per chunk of the numeric datasets (1.3 s at 50 Hz)
  timestamps = dataset(f, L::kTimestamps, z, chunk);
  qpos = dataset(f, L::kQpos, z, chunk);
  qvel = dataset(f, L::kQvel, z, chunk);
  effort = dataset(f, L::kEffort, z, chunk);
  action = dataset(f, L::kAction, z, chunk);
  target = dataset(f, L::kTarget, z, chunk);
  for (h5::Growing* g : {&qpos, &qvel, &effort, &action, &target}) h5::write_attr(g->id(), "names", joints);
  tracker = dataset(f, L::kTrackerPose, z, chunk);
  tracker_t = dataset(f, L::kTrackerTime, z, chunk);
  glove = dataset(f, L::kGlove, z, chunk);
  glove_t = dataset(f, L::kGloveTime, z, chunk);
  const std::vector<std::string> pose_fields{"x", "y", "z", "qw", "qx", "qy", "qz"}, glove_fields = glove_field_names();
  h5::write_attr(tracker.id(), "fields", pose_fields);
  h5::write_attr(tracker.id(), "frame", std::string("each arm's shoulder frame S (p_ST_S, R_ST as a quaternion)"));
  h5::write_attr(glove.id(), "fields", glove_fields);
  if (nt > 0) {  // a robot without touch sensors (H1) has no /observations/touch
    touch = dataset(f, L::kTouch, z, chunk);
    h5::write_attr(touch.id(), "names", touches);
  }
  feedback = dataset(f, L::kFeedback, z, chunk);
  h5::write_attr(feedback.id(), "fields", std::vector<std::string>(kFingerNames.begin(), kFingerNames.end()));
  min = dataset(f, L::kMinDistance, z, chunk);
  std::vector<std::string> cats;
  for (int c = 0; c < geometry::kCategories; ++c) cats.emplace_back(geometry::to_string(static_cast<geometry::Category>(c)));
  h5::write_attr(min.id(), "names", cats);
  avoidance = dataset(f, L::kAvoidance, z, chunk);
  mode = dataset(f, L::kMode, z, chunk);
  std::vector<std::string> modes;
  for (auto md :
       {control::SideMode::kWaiting, control::SideMode::kTracking, control::SideMode::kHolding, control::SideMode::kSafeStop}) {
    modes.emplace_back(control::to_string(md));
  }
  h5::write_attr(mode.id(), "mode_names", modes);
  mj_qpos = dataset(f, L::kMjQpos, z, chunk);
  mj_qvel = dataset(f, L::kMjQvel, z, chunk);
  h5::write_attr(mj_qpos.id(), "about", std::string("MuJoCo's whole qpos (robot and free objects), the state to replay from"));
}

void EpisodeRecorder::Writer::create_control_datasets(const std::vector<std::string>& joints) {
  const hid_t f = file.get();
  const Sizes z{n};
  const hsize_t cchunk = 1000;  // control rows per chunk (1 s at 1 kHz)
  c_t = dataset(f, L::kControlT, z, cchunk);
  c_q = dataset(f, L::kControlQ, z, cchunk);
  c_v = dataset(f, L::kControlV, z, cchunk);
  c_a = dataset(f, L::kControlA, z, cchunk);
  c_tau = dataset(f, L::kControlTau, z, cchunk);
  for (h5::Growing* g : {&c_q, &c_v, &c_a, &c_tau}) h5::write_attr(g->id(), "names", joints);
}

void EpisodeRecorder::Writer::create_image_datasets(const EpisodeOptions& o) {
  const hid_t f = file.get();
  const mjModel* m = model;
  const h5::Handle img = h5::create_group(f, "/observations/images");
  const hsize_t H = o.image_height, W = o.image_width;
  json intrinsics = json::object();
  for (auto [g, cam, name] :
       {std::tuple{&img_left, cam_left, L::kImageLeft}, std::tuple{&img_right, cam_right, L::kImageRight}}) {
    *g = dataset(f, name, Sizes{.height = H, .width = W}, 1, o.image_compression);
    const double fovy = m->cam_fovy[cam] * M_PI / 180.0;
    const double fy = 0.5 * static_cast<double>(H) / std::tan(0.5 * fovy), fx = fy;
    const double cx = 0.5 * static_cast<double>(W), cy = 0.5 * static_cast<double>(H);
    const std::string cam_name = mj_id2name(m, mjOBJ_CAMERA, cam);
    h5::write_attr(g->id(), "camera", cam_name);
    const std::vector<double> K{fx, 0, cx, 0, fy, cy, 0, 0, 1};
    h5::write_attr(g->id(), "K", K, {3, 3});
    h5::write_attr(g->id(), "fovy_deg", static_cast<double>(m->cam_fovy[cam]));
    intrinsics[cam_name] = {
        {"width", W}, {"height", H}, {"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}, {"fovy_deg", m->cam_fovy[cam]}};
  }
  h5::write_attr(f, "camera_names",
                 std::vector<std::string>{mj_id2name(m, mjOBJ_CAMERA, cam_left), mj_id2name(m, mjOBJ_CAMERA, cam_right)});
  h5::write_attr(f, "camera_intrinsics", intrinsics.dump());
}

void EpisodeRecorder::Writer::render_steps(RowRing& steps, const std::atomic<bool>& stop, const EpisodeOptions& o,
                                           sim::OffscreenRenderer* ren, mjData* rd) {
  while (true) {
    if (const double* r = steps.peek()) {
      Frame fr;
      fr.row.assign(r, r + lay.width);
      steps.pop();
      const auto t0 = std::chrono::steady_clock::now();
      if (ren) render_images(fr, o, *ren, rd);
      render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait(lock, [&] { return frames.size() < kFramesInFlight || failed; });
      if (failed) break;
      frames.push_back(std::move(fr));
      cv.notify_all();
    } else if (stop.load(std::memory_order_acquire) && !steps.peek()) {
      break;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
}

/// The step's two head-camera images, rendered from its MuJoCo state (black without one).
void EpisodeRecorder::Writer::render_images(Frame& fr, const EpisodeOptions& o, sim::OffscreenRenderer& ren, mjData* rd) {
  if (!std::isfinite(fr.row[lay.mj_qpos])) {  // no scene state with this step: black images
    for (Image* im : {&fr.left, &fr.right}) {
      im->width = o.image_width;
      im->height = o.image_height;
      im->rgb.assign(static_cast<std::size_t>(3) * im->width * im->height, 0);
    }
  } else {
    Image pair;
    std::copy(fr.row.begin() + static_cast<long>(lay.mj_qpos), fr.row.begin() + static_cast<long>(lay.mj_qpos + nq), rd->qpos);
    mj_kinematics(model, rd);
    mj_camlight(model, rd);
    ren.render_pair(rd, cam_left, cam_right, pair);
    sim::split_pair(pair, fr.left, fr.right);
  }
}

EpisodeRecorder::EpisodeRecorder(const EpisodeOptions& o, const mjModel* m, const sim::RobotContext& ctx, double control_period,
                                 const EpisodeMeta& meta)
    : options_(o) {
  decimation_ = checked_decimation(o, control_period);
  n_ = ctx.info.joints.size();
  n_touch_ = ctx.info.touch_sensors.size();
  nq_ = static_cast<std::size_t>(m->nq);
  nv_ = static_cast<std::size_t>(m->nv);
  writer_ = std::make_unique<Writer>(o.path, n_, n_touch_, nq_, nv_, m);
  Writer& w = *writer_;
  steps_ = std::make_unique<RowRing>(o.queue_steps, w.lay.width);
  rows_ = std::make_unique<RowRing>(o.queue_rows, control_width(n_));
  if (o.images) {
    w.cam_left = mj_name2id(m, mjOBJ_CAMERA, "head_left");
    w.cam_right = mj_name2id(m, mjOBJ_CAMERA, "head_right");
    if (w.cam_left < 0 || w.cam_right < 0) {
      throw episode_error(o.path,
                          "the model has no cameras head_left and head_right (record without images: --episode-images off)");
    }
  }
  w.create_file(o, ctx, control_period, meta);
  start_writer();
}

void EpisodeRecorder::start_writer() {
  // the writer thread, with its own render context (made there: an EGL context is current in
  // one thread); this waits to hear whether it could
  auto started = std::make_shared<std::promise<std::string>>();
  auto ready = started->get_future();
  thread_ = std::thread([this, started] {
    Writer& w = *writer_;
    std::unique_ptr<sim::OffscreenRenderer> ren;
    sim::DataPtr rd;
    try {
      if (options_.images) {
        rd.reset(mj_makeData(w.model));
        if (!rd) throw std::runtime_error("MuJoCo could not allocate its data");
        ren = std::make_unique<sim::OffscreenRenderer>(w.model, options_.image_width, options_.image_height);
      }
      started->set_value("");
    } catch (const std::exception& e) {
      started->set_value(e.what());
      return;
    }
    // this thread renders; the HDF5 thread writes (and compresses) the step before: a pipeline,
    // so that a step costs the longer of the two, not their sum
    std::thread hdf5;
    try {
      hdf5 = std::thread([this] { write_loop(); });
      w.render_steps(*steps_, stop_, options_, ren.get(), rd.get());
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(w.mutex);
      w.error = e.what();
      w.failed = true;
    }
    {
      std::lock_guard<std::mutex> lock(w.mutex);
      w.rendered_all = true;
      w.cv.notify_all();
    }
    if (hdf5.joinable()) hdf5.join();
  });
  const std::string why = ready.get();
  if (!why.empty()) {
    thread_.join();
    writer_->close_all();
    throw episode_error(options_.path, "cannot render the images: " + why + " (record without images: --episode-images off)");
  }
}

void EpisodeRecorder::write_loop() {
  Writer& w = *writer_;
  const long per_flush = std::max<long>(1, std::lround(options_.flush_period * options_.rate));
  try {
    while (true) {
      while (const double* r = rows_->peek()) {
        w.take_control_row(r);
        rows_->pop();
      }
      Frame fr;
      bool have = false, done = false;
      {
        std::unique_lock<std::mutex> lock(w.mutex);
        w.cv.wait_for(lock, std::chrono::milliseconds(2), [&] { return !w.frames.empty() || w.rendered_all; });
        if (!w.frames.empty()) {
          fr = std::move(w.frames.front());
          w.frames.pop_front();
          have = true;
          w.cv.notify_all();
        } else {
          done = w.rendered_all;
        }
      }
      if (have) {
        const auto t0 = std::chrono::steady_clock::now();
        w.write_step(fr.row.data(), options_.images ? &fr.left : nullptr, options_.images ? &fr.right : nullptr);
        if (w.steps % per_flush == 0) w.flush(dropped_steps_.load(), dropped_rows_.load());
        w.write_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      } else if (done && !rows_->peek()) {
        break;
      }
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(w.mutex);
    w.error = e.what();
    w.failed = true;
    w.cv.notify_all();
  }
}

EpisodeRecorder::~EpisodeRecorder() {
  if (closed_) return;
  try {
    finish(nullptr, false);  // not through close(): a recorder destroyed unclosed is a run that failed
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ulna: %s\n", e.what());
  }
}

CycleRecord CycleRecord::of(const Robot& robot, const mjData* d, std::span<const double> effort, std::span<const double> tau,
                            const control::Controller& ctl) noexcept {
  CycleRecord c;
  c.t = robot.time();
  c.q = robot.joint_positions();
  c.qd = robot.joint_velocities();
  c.effort = effort;
  c.tau = tau;
  c.touch = robot.touch();
  c.from_controller(ctl);
  c.mj_qpos = d ? d->qpos : nullptr;
  c.mj_qvel = d ? d->qvel : nullptr;
  return c;
}

void CycleRecord::from_controller(const control::Controller& ctl) noexcept {
  q_cmd = ctl.commands();
  v_cmd = ctl.command_velocities();
  a_cmd = ctl.command_accelerations();
  target = ctl.targets();
  for (int s = 0; s < 2; ++s) {
    feedback[s] = ctl.feedback(s).force;
    avoidance[s] = ctl.avoidance_scale(s);
    mode[s] = static_cast<int>(ctl.mode(s));
  }
  min_distance = ctl.predicted_min_distance();
}

void EpisodeRecorder::fill_step(double* r, const CycleRecord& c) const noexcept {
  const StepLayout& L = writer_->lay;
  r[L.t] = c.t;
  copy(c.q, r + L.q, n_);
  copy(c.qd, r + L.qd, n_);
  copy(c.effort, r + L.effort, n_);
  copy(c.q_cmd, r + L.action, n_);
  copy(c.target, r + L.target, n_);
  for (int s = 0; s < 2; ++s) {
    double* p = r + L.tracker + s * L::kPoseFields;
    if (const TrackerSample* ts = c.tracker[s]) {
      const Eigen::Quaterniond qt(ts->X_ST.R);
      const double v[L::kPoseFields] = {ts->X_ST.p.x(), ts->X_ST.p.y(), ts->X_ST.p.z(), qt.w(), qt.x(), qt.y(), qt.z()};
      for (int k = 0; k < L::kPoseFields; ++k) p[k] = v[k];
      r[L.tracker_t + s] = ts->t;
    } else {
      for (int k = 0; k < L::kPoseFields; ++k) p[k] = kNaN;
      r[L.tracker_t + s] = kNaN;
    }
    double* g = r + L.glove + s * L::kGloveFields;
    if (const GloveSample* gs = c.glove[s]) {
      g[0] = gs->wrist_pitch;
      g[1] = gs->wrist_yaw;
      for (int k = 0; k < kHandJoints; ++k) g[2 + k] = gs->hand[static_cast<std::size_t>(k)];
      r[L.glove_t + s] = gs->t;
    } else {
      for (int k = 0; k < L::kGloveFields; ++k) g[k] = kNaN;
      r[L.glove_t + s] = kNaN;
    }
    for (int f = 0; f < hand::kFingers; ++f) r[L.feedback + s * hand::kFingers + f] = c.feedback[s][static_cast<std::size_t>(f)];
    r[L.avoidance + s] = c.avoidance[s];
    r[L.mode + s] = static_cast<double>(c.mode[s]);
  }
  copy(c.touch, r + L.touch, n_touch_);
  for (int k = 0; k < geometry::kCategories; ++k) r[L.min + k] = c.min_distance[static_cast<std::size_t>(k)];
  for (std::size_t i = 0; i < nq_; ++i) r[L.mj_qpos + i] = c.mj_qpos ? c.mj_qpos[i] : kNaN;
  for (std::size_t i = 0; i < nv_; ++i) r[L.mj_qvel + i] = c.mj_qvel ? c.mj_qvel[i] : kNaN;
}

void EpisodeRecorder::wait_for_room() noexcept {
  if (!options_.block_when_full) return;
  while (!writer_->failed.load(std::memory_order_relaxed) && (!rows_->claim() || !steps_->claim())) {
    waited_.fetch_add(1, std::memory_order_relaxed);
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

void EpisodeRecorder::on_cycle(const CycleRecord& c) noexcept {
  auto claim = [](RowRing& ring) { return ring.claim(); };
  if (double* r = claim(*rows_)) {
    r[0] = c.t;
    copy(c.q_cmd, r + 1, n_);
    copy(c.v_cmd, r + 1 + n_, n_);
    copy(c.a_cmd, r + 1 + 2 * n_, n_);
    copy(c.tau, r + 1 + 3 * n_, n_);
    rows_->publish();
  } else {
    dropped_rows_.fetch_add(1, std::memory_order_relaxed);
  }
  // a step whenever the time passes the next multiple of the step period (every
  // `decimation_` cycles of a loop; by time for a recorder node, whose cycles may be lost)
  if (cycle_++ == 0) t0_ = c.t;
  const long idx = static_cast<long>(std::floor((c.t - t0_) * options_.rate + 1e-6));
  if (idx > last_step_) {
    if (last_step_ >= 0 && idx > last_step_ + 1) {  // cycles lost upstream (a node's): steps never seen
      dropped_steps_.fetch_add(idx - last_step_ - 1, std::memory_order_relaxed);
    }
    last_step_ = idx;
    if (double* r = claim(*steps_)) {
      fill_step(r, c);
      steps_->publish();
      max_backlog_ = std::max(max_backlog_, static_cast<long>(steps_->size()));
    } else {
      dropped_steps_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

json EpisodeRecorder::close(const json& run_report, const std::string& ended) { return finish(run_report, true, ended); }

json EpisodeRecorder::finish(const json& run_report, bool complete, const std::string& ended) {
  if (closed_) return nullptr;
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  Writer& w = *writer_;
  const auto fail = [&](const std::string& why) { return std::runtime_error("episode " + options_.path + ": " + why); };
  if (w.failed) {
    w.close_all();
    throw fail("writing failed: " + w.error + " (the file holds the steps up to the last flush)");
  }
  try {
    w.write_control_rows();
    w.write_counts(dropped_steps_.load(), dropped_rows_.load());
    if (!run_report.is_null()) {
      // the run's report beside the data, as a string dataset (attributes are limited to 64 KiB)
      const std::string s = run_report.dump();
      const h5::Handle type = h5::string_type();
      const h5::Handle space(H5Screate(H5S_SCALAR));
      const h5::Handle ds(H5Dcreate2(w.file.get(), L::kReport, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      const char* p = s.c_str();
      if (!ds || H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0)
        throw std::runtime_error("cannot write the report");
    }
    if (!ended.empty()) h5::write_attr(w.file.get(), "ended", ended);  // how the run ended (docs/episodes.md)
    h5::write_attr_bool(w.file.get(), "complete", complete);
    if (H5Fflush(w.file.get(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("cannot flush");
    w.close_all();
  } catch (const std::exception& e) {
    w.close_all();
    throw fail(e.what());
  }
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(options_.path, ec);
  json out{{"path", options_.path},
           {"rate_hz", options_.rate},
           {"steps", w.steps},
           {"control_rows", w.control_rows},
           {"dropped_steps", dropped_steps_.load()},
           {"dropped_control_rows", dropped_rows_.load()},
           {"waited_for_writer", waited_.load() > 0},
           {"max_backlog_steps", max_backlog_},
           {"queue_steps", static_cast<long>(steps_->capacity())},
           {"images", options_.images ? json{options_.image_width, options_.image_height} : json(nullptr)},
           {"flushes", w.flushes},
           {"bytes", ec ? 0 : static_cast<long>(bytes)},
           {"render_s", w.render_s},
           {"write_s", w.write_s},
           {"first_t", w.first_t},
           {"last_t", w.last_t},
           {"last_qpos", w.last_qpos},
           {"last_action", w.last_action}};
  return out;
}

}  // namespace ulna::teleop
