#include "episode/episode_file.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "episode/layout.hpp"
#include "io/json_input.hpp"
#include "io/terminal_text.hpp"

namespace ulna::episode {
namespace {

namespace L = layout;
using h5::Kind;

std::string type_name(hid_t type) {
  const H5T_class_t c = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (c == H5T_FLOAT) return "float" + std::to_string(8 * size);
  if (c == H5T_INTEGER) return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(8 * size);
  if (c == H5T_STRING) return "string";
  if (c == H5T_ENUM) return "enum";
  return "other";
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

using L::Unknown;

/// The schema's datasets of numbers (every one but the images and the report), in its order.
bool numeric(const L::Dataset& d) { return d.type == L::kFloat64 || d.type == L::kInt8; }

/// A string attribute's text must be UTF-8 (what h5py and every JSON reader decode).
void check_utf8(const std::string& what, const std::string& s) {
  if (!io::valid_utf8(s)) throw std::runtime_error(what + ": not valid UTF-8 (\"" + io::terminal_safe(s, 64) + "\")");
}

/// Checks a block of values, `row` values a row, the first at row `first`; `seen_nan` and
/// `seen_known` carry the dataset's state from block to block, `last` its last time.
struct ValueScan {
  const L::Dataset& rule;
  const std::vector<std::string>* columns = nullptr;  ///< names of the columns of (T, n) datasets
  bool seen_nan = false, seen_known = false;
  double last = -L::kInf;

  void block(const std::vector<double>& v, std::size_t row, std::uint64_t first) {
    for (std::size_t r = 0; row > 0 && r < v.size() / row; ++r) {
      std::size_t nans = 0;
      for (std::size_t c = 0; c < row; ++c) {
        const double x = v[r * row + c];
        if (std::isnan(x) && rule.unknown != Unknown::kNever) {
          ++nans;
          continue;
        }
        if (!(x >= rule.lo && x <= rule.hi)) bad(first + r, c, row, num(x) + ", expected " + range());
        if ((rule.increasing == 2 && !(x > last)) || (rule.increasing == 1 && !(x >= last))) {
          bad(first + r, c, row,
              num(x) + " after " + num(last) +
                  (rule.increasing == 2 ? ", expected times increasing" : ", expected times never going back"));
        }
        last = x;
      }
      if (rule.unknown == Unknown::kRow && nans != 0 && nans != row)
        bad(first + r, 0, 1, "some values NaN, expected all or none");
      seen_nan = seen_nan || nans > 0;
      seen_known = seen_known || nans < row;
      if (rule.unknown == Unknown::kDataset && seen_nan && seen_known) {
        bad(first + r, 0, 0, "values both NaN and known, expected all NaN (not recorded) or none");
      }
    }
  }

  std::string range() const {
    if (rule.hi == L::kInf) return "a value of at least " + num(rule.lo) + " or +inf";
    return "a finite value in [" + num(rule.lo) + ", " + num(rule.hi) + "]";
  }

  [[noreturn]] void bad(std::uint64_t r, std::size_t c, std::size_t row, const std::string& why) const {
    std::string where = std::string(rule.name) + ": row " + std::to_string(r);
    if (row > 1) {
      where += ", column " + std::to_string(c);
      if (columns && c < columns->size()) where += " (" + io::terminal_safe((*columns)[c], 64) + ")";
    }
    throw std::runtime_error(where + ": " + why);
  }
};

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
      // the checks read every numeric dataset; then the first and last images, the report
      const EpisodeFile f(path, /*probe=*/false);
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
  file_bytes_ = std::filesystem::file_size(path, ec);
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
  info_.path = path;
  try {
    read_rate();
    check_shapes();
    read_attributes();
    read_names();
    check_values();
  } catch (const std::runtime_error& e) {
    const std::string why = e.what();
    if (why.rfind(path_ + ": ", 0) == 0) throw;  // rows() names the file itself
    fail(why);
  }
  if (info_.steps > 0) {
    info_.t0 = rows(L::kTimestamps, 0, 1)[0];
    info_.t1 = rows(L::kTimestamps, info_.steps - 1, 1)[0];
  }
}

void EpisodeFile::read_rate() {
  double& rate = info_.rate_hz;
  if (!h5::read_attr(file_.get(), "rate_hz", rate)) {
    throw std::runtime_error("no attribute rate_hz (not an episode written by ulna run --record-episode?)");
  }
  if (!(rate >= 1e-3 && rate <= 1e6))
    throw std::runtime_error("attribute rate_hz: " + num(rate) + ", expected a rate in [0.001, 1e6] Hz");
}

std::vector<hsize_t> EpisodeFile::shape(const char* name, h5::Kind kind, std::size_t rank) {
  const h5::Handle ds = open_dataset(name);
  const std::vector<hsize_t> d = h5::dims(ds.get());
  const h5::Handle t(H5Dget_type(ds.get()));
  if (!t) throw std::runtime_error(std::string(name) + ": its type cannot be read");
  auto& list = info_.datasets;
  if (std::none_of(list.begin(), list.end(), [&](const DatasetInfo& x) { return x.path == name; })) {
    list.push_back({name, std::vector<std::uint64_t>(d.begin(), d.end()), type_name(t.get())});
  }
  const Kind k = h5::kind_of(t.get());
  if (k != kind || (kind == Kind::kInteger && H5Tget_size(t.get()) > 8)) {
    throw std::runtime_error(std::string(name) + ": " + type_name(t.get()) + ", expected " +
                             (kind == Kind::kFloat ? "floating-point numbers (float64)" : "integers"));
  }
  if (d.size() != rank) {
    throw std::runtime_error(std::string(name) + ": rank " + std::to_string(d.size()) + ", expected " + std::to_string(rank));
  }
  if (const std::string why = h5::storage_problem(ds.get(), file_bytes_); !why.empty()) {
    throw std::runtime_error(std::string(name) + ": " + why);
  }
  for (std::size_t k2 = 1; k2 < d.size(); ++k2) {
    if (d[k2] == 0 || d[k2] > kMaxJoints * 16)
      throw std::runtime_error(std::string(name) + ": axis " + std::to_string(k2) + " of " + std::to_string(d[k2]));
  }
  return d;
}

void EpisodeFile::check_shapes() {
  const hid_t f = file_.get();
  for (const char* name : {L::kTimestamps, L::kAction, L::kQpos, L::kQvel, L::kEffort}) {
    if (!h5::exists(f, name)) throw std::runtime_error(std::string("no dataset ") + name);
  }
  EpisodeInfo& I = info_;
  I.steps = shape(L::kTimestamps, Kind::kFloat, 1)[0];
  if (I.steps > kMaxSteps)
    throw std::runtime_error(std::string(L::kTimestamps) + ": " + std::to_string(I.steps) +
                             " steps, more than the reader's limit");
  const hsize_t n = shape(L::kQpos, Kind::kFloat, 2)[1];
  if (n > kMaxJoints)
    throw std::runtime_error(std::string(L::kQpos) + ": " + std::to_string(n) + " columns, at most 4096 expected");
  check_step_datasets(n);
  check_images();
  check_control(n);
}

void EpisodeFile::check_step_datasets(hsize_t n) {
  const hid_t f = file_.get();
  const EpisodeInfo& I = info_;
  // each per-step dataset: its rows (a run killed inside a step leaves one more than
  // /timestamps, which is appended last), its rank and the columns the schema gives it (the
  // joints': n; the touch sensors' and the simulator's: any)
  for (const L::Dataset& r : L::kDatasets) {
    if (r.rate != L::kStep || !numeric(r) || r.name == std::string_view(L::kTimestamps) || !h5::exists(f, r.name)) continue;
    std::vector<hsize_t> row;
    for (int k = 0; k < r.rank; ++k) {
      const int dim = r.row[static_cast<std::size_t>(k)];
      row.push_back(dim == L::kJoints ? n : dim > 0 ? static_cast<hsize_t>(dim) : 0);  // 0: any
    }
    const auto d = shape(r.name, r.type == L::kInt8 ? Kind::kInteger : Kind::kFloat, 1 + row.size());
    if (d[0] < I.steps || d[0] > I.steps + 1) {
      throw std::runtime_error(std::string(r.name) + ": " + std::to_string(d[0]) + " rows, /timestamps has " +
                               std::to_string(I.steps));
    }
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (row[k] != 0 && d[k + 1] != row[k]) {
        throw std::runtime_error(std::string(r.name) + ": axis " + std::to_string(k + 1) + " of " + std::to_string(d[k + 1]) +
                                 ", expected " + std::to_string(row[k]) + " (docs/episodes.md)");
      }
    }
  }
}

void EpisodeFile::check_images() {
  const hid_t f = file_.get();
  EpisodeInfo& I = info_;
  const bool left = h5::exists(f, L::kImageLeft), right = h5::exists(f, L::kImageRight);
  if (left != right)
    throw std::runtime_error(std::string("no dataset ") + (left ? L::kImageRight : L::kImageLeft) + " beside the other camera's");
  for (const char* name : {L::kImageLeft, L::kImageRight}) {
    if (!left) break;
    const auto d = shape(name, Kind::kInteger, 4);
    const h5::Handle ds = open_dataset(name);
    const h5::Handle t(H5Dget_type(ds.get()));
    if (H5Tget_size(t.get()) != 1 || H5Tget_sign(t.get()) != H5T_SGN_NONE)
      throw std::runtime_error(std::string(name) + ": expected uint8");
    if (d[3] != 3 || d[1] > kMaxImageSide || d[2] > kMaxImageSide)
      throw std::runtime_error(std::string(name) + ": expected (T, H, W, 3) with H, W <= 8192");
    if (d[0] < I.steps || d[0] > I.steps + 1) throw std::runtime_error(std::string(name) + ": not one image per step");
    if (I.images && (I.image_height != d[1] || I.image_width != d[2]))
      throw std::runtime_error("the left and right images differ in size");
    I.image_height = d[1];
    I.image_width = d[2];
    I.images = true;
  }
}

void EpisodeFile::check_control(hsize_t n) {
  const hid_t f = file_.get();
  EpisodeInfo& I = info_;
  // the control-rate datasets but their time: all of them beside /ulna/control/t, or none
  std::vector<const char*> control;
  for (const L::Dataset& d : L::kDatasets) {
    if (d.rate == L::kControl && d.name != std::string_view(L::kControlT)) control.push_back(d.name);
  }
  if (!h5::exists(f, L::kControlT)) {
    for (const char* name : control) {
      if (h5::exists(f, name)) throw std::runtime_error(std::string("no dataset ") + L::kControlT + " beside " + name);
    }
    return;
  }
  I.control_rows = shape(L::kControlT, Kind::kFloat, 1)[0];
  for (const char* name : control) {
    if (!h5::exists(f, name)) throw std::runtime_error(std::string("no dataset ") + name);
    const auto e = shape(name, Kind::kFloat, 2);
    if (e[1] != n)
      throw std::runtime_error(std::string(name) + ": " + std::to_string(e[1]) + " columns, /observations/qpos has " +
                               std::to_string(n));
    I.control_rows = std::min<std::uint64_t>(I.control_rows, e[0]);
  }
}

namespace {
/// The attribute `ended`, when there: one of the ways a run ends (docs/episodes.md).
void check_ended(const std::string& ended) {
  for (const char* known : {"", "input_done", "interrupted", "fault", "error"}) {
    if (ended == known) return;
  }
  throw std::runtime_error("attribute ended: '" + ended + "', expected input_done, interrupted, fault or error");
}
}  // namespace

void EpisodeFile::read_attributes() {
  EpisodeInfo& I = info_;
  const hid_t f = file_.get();
  auto flag = [&](const char* name, bool absent) {
    double v = 0;
    if (!h5::read_attr(f, name, v)) return absent;
    if (v != 0.0 && v != 1.0) throw std::runtime_error(std::string("attribute ") + name + ": " + num(v) + ", expected a boolean");
    return v != 0.0;
  };
  I.complete = flag("complete", false);
  I.sim = flag("sim", true);
  if (!h5::read_attr(f, "control_period_s", I.control_period_s)) throw std::runtime_error("no attribute control_period_s");
  const double p = I.control_period_s, per = 1.0 / (I.rate_hz * p);
  if (!(p >= 1e-6 && p <= 1.0))
    throw std::runtime_error("attribute control_period_s: " + num(p) + ", expected a period in [1e-6, 1] s");
  if (!(per >= 1.0 - 1e-9) || std::abs(per - std::round(per)) > 1e-6 * per) {
    throw std::runtime_error("attributes rate_hz and control_period_s: a step rate of " + num(I.rate_hz) +
                             " Hz is not the control rate (" + num(1.0 / p) + " Hz) divided by a whole number");
  }
  auto count = [&](const char* name, long& out) {
    double v = 0;
    if (!h5::read_attr(f, name, v)) return false;
    if (!(v >= 0 && v <= 1e12) || v != std::floor(v))
      throw std::runtime_error(std::string("attribute ") + name + ": " + num(v) + ", expected a count");
    out = static_cast<long>(v);
    return true;
  };
  long steps = 0;
  count("dropped_steps", I.dropped_steps);
  count("dropped_control_rows", I.dropped_control_rows);
  if (count("steps", steps) &&
      (I.complete ? static_cast<std::uint64_t>(steps) != I.steps : static_cast<std::uint64_t>(steps) > I.steps)) {
    throw std::runtime_error("attribute steps: " + std::to_string(steps) + ", /timestamps has " + std::to_string(I.steps) +
                             " rows");
  }
  // every step is a control cycle: a complete episode has no more cycles than its steps,
  // written or dropped, span (in one cut short the cycles run ahead of the rendered steps)
  const double spanned =
      I.complete ? (static_cast<double>(I.steps) + 1.0 + static_cast<double>(std::max(0L, I.dropped_steps))) * std::round(per)
                 : static_cast<double>(kMaxSteps) * 100.0;
  if (static_cast<double>(I.control_rows) > spanned) {
    throw std::runtime_error(std::string(L::kControlT) + ": " + std::to_string(I.control_rows) + " rows, more than the " +
                             num(spanned) + " cycles its steps span");
  }
  const struct {
    const char* name;
    std::string* out;
    std::size_t max;
  } texts[] = {{"format", &I.format, kMaxNameBytes},
               {"robot_model", &I.robot_model, kMaxTextBytes},
               {"robot_model_name", &I.robot_model_name, kMaxTextBytes},
               {"robot_model_sha256", &I.robot_model_sha256, 64},
               {"ulna_version", &I.ulna_version, kMaxNameBytes},
               {"created", &I.created, kMaxNameBytes},
               {"operator_calibration", &I.operator_calibration, io::kMaxJsonFileBytes},
               {"camera_intrinsics", &I.camera_intrinsics, io::kMaxJsonFileBytes},
               {"control_config", &I.control_config, io::kMaxJsonFileBytes},
               {"ended", &I.ended, kMaxNameBytes}};
  for (const auto& t : texts) {
    if (h5::read_attr(f, t.name, *t.out, t.max)) check_utf8(std::string("attribute ") + t.name, *t.out);
  }
  check_ended(I.ended);
  for (const auto& [name, text] :
       {std::pair{"operator_calibration", &I.operator_calibration}, std::pair{"camera_intrinsics", &I.camera_intrinsics},
        std::pair{"control_config", &I.control_config}}) {
    std::string why;
    if (!text->empty() && io::parse_json(*text, {io::kMaxJsonFileBytes, io::kMaxJsonFileDepth}, why).is_discarded()) {
      throw std::runtime_error(std::string("attribute ") + name + ": " + why);
    }
  }
  for (const char* kind : {"scenario", "session"}) {
    if (!h5::read_attr(f, kind, I.source, kMaxTextBytes)) continue;
    if (!I.source_kind.empty()) throw std::runtime_error("attributes scenario and session: both, expected one");
    check_utf8(std::string("attribute ") + kind, I.source);
    I.source_kind = kind;
  }
}

void EpisodeFile::read_names() {
  EpisodeInfo& I = info_;
  const hid_t f = file_.get();
  // each list of names: the columns it names, when the dataset is there
  auto names = [&](const char* attr, std::vector<std::string>& out, long columns, bool required) {
    if (!h5::read_attr(f, attr, out, kMaxJoints, kMaxNameBytes)) {
      if (required) throw std::runtime_error(std::string("no attribute ") + attr);
      return;
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
      const std::string what = std::string("attribute ") + attr + ": name " + std::to_string(i);
      check_utf8(what, out[i]);
      if (out[i].empty()) throw std::runtime_error(what + " is empty");
    }
    if (columns >= 0 && out.size() != static_cast<std::size_t>(columns)) {
      throw std::runtime_error(std::string("attribute ") + attr + ": " + std::to_string(out.size()) + " names for " +
                               std::to_string(columns) + " columns");
    }
  };
  const auto columns = [&](const char* ds) {
    return h5::exists(f, ds) ? static_cast<long>(h5::dims(open_dataset(ds).get())[1]) : 0L;
  };
  names("joint_names", I.joint_names, columns(L::kQpos), true);
  names("touch_names", I.touch_names, columns(L::kTouch), false);
  names("camera_names", I.camera_names, I.images ? 2 : -1, false);
  std::vector<std::string> sides;
  names("side_names", sides, 2, false);
  if (h5::exists(f, L::kReport)) {
    const h5::Handle ds = open_dataset(L::kReport);
    const h5::Handle t(H5Dget_type(ds.get())), space(H5Dget_space(ds.get()));
    if (!t || h5::kind_of(t.get()) != Kind::kString || H5Tis_variable_str(t.get()) <= 0 || !space ||
        H5Sget_simple_extent_ndims(space.get()) != 0) {
      throw std::runtime_error(std::string(L::kReport) + ": expected a scalar string (the run's report, JSON)");
    }
  }
}

void EpisodeFile::check_values() const {
  const EpisodeInfo& I = info_;
  for (const L::Dataset& rule : L::kDatasets) {
    if (!numeric(rule) || !h5::exists(file_.get(), rule.name)) continue;
    const std::vector<hsize_t> d = h5::dims(open_dataset(rule.name).get());
    std::size_t row = 1;
    for (std::size_t k = 1; k < d.size(); ++k) row *= d[k];
    const std::uint64_t total = rule.rate == L::kControl ? I.control_rows : I.steps;
    const std::uint64_t block = std::max<std::uint64_t>(1, (std::uint64_t{1} << 20) / row);  // 8 MiB of doubles at a time
    ValueScan scan{rule};
    if (rule.per_joint) scan.columns = &I.joint_names;
    for (std::uint64_t first = 0; first < total; first += block) {
      scan.block(rows(rule.name, first, std::min(block, total - first)), row, first);
    }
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
  return rows(name, 0,
              d.empty() ? 0
                        : std::min<std::uint64_t>(
                              d[0], std::string(name).rfind("/ulna/control", 0) == 0 ? info_.control_rows : info_.steps));
}

void EpisodeFile::image(bool right, std::uint64_t i, std::vector<std::uint8_t>& rgb) const {
  if (!info_.images) fail("no images");
  if (i >= info_.steps) fail("image " + std::to_string(i) + " past the last step");
  const char* name = right ? L::kImageRight : L::kImageLeft;
  const h5::Handle ds = open_dataset(name);
  try {
    h5::read_rows(ds.get(), i, 1, rgb);
  } catch (const std::exception& e) {
    fail(std::string(name) + ": image " + std::to_string(i) + ": " + e.what() + " (a damaged chunk)");
  }
}

nlohmann::json EpisodeFile::report() const {
  if (!h5::exists(file_.get(), L::kReport)) return nullptr;
  const h5::Handle ds = open_dataset(L::kReport);
  std::string s, why;
  try {
    s = h5::read_string(ds.get(), io::kMaxJsonFileBytes);  // 64 MiB, like every JSON document of ulna
  } catch (const std::exception& e) {
    fail(std::string(L::kReport) + ": " + e.what());
  }
  const nlohmann::json j = io::parse_json(s, {io::kMaxJsonFileBytes, io::kMaxJsonFileDepth}, why);
  if (j.is_discarded()) fail(std::string(L::kReport) + ": " + why);
  if (!j.is_object()) fail(std::string(L::kReport) + ": " + j.type_name() + ", expected a run report (a JSON object)");
  return j;
}

nlohmann::json EpisodeFile::summary() const {
  const EpisodeInfo& I = info_;
  nlohmann::json ds = nlohmann::json::array();
  for (const auto& d : I.datasets) ds.push_back({{"path", d.path}, {"shape", d.dims}, {"dtype", d.type}});
  return {{"path", I.path},
          {"complete", I.complete},
          {"ended", I.ended.empty() ? nlohmann::json(nullptr) : nlohmann::json(I.ended)},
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
