// ulna — a thin layer over HDF5's C API (Debian's libhdf5-dev) for episodes: handles that
// close themselves, attributes, and datasets that grow along their first axis. Errors throw
// std::runtime_error naming the file and the object; HDF5's own error stack is not printed.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ulna::h5 {

/// An HDF5 identifier closed by its destructor (H5Oclose / H5Sclose / H5Tclose / H5Pclose /
/// H5Aclose / H5Fclose, by its type).
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) noexcept : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const noexcept { return id_; }
  explicit operator bool() const noexcept { return id_ >= 0; }
  void reset() noexcept;

 private:
  hid_t id_ = H5I_INVALID_HID;
};

/// Turns off HDF5's printing of its error stack (ulna reports errors itself); once per process.
void quiet_errors() noexcept;

/// h5py's boolean: an 8-bit enum {FALSE = 0, TRUE = 1} (numpy reads it as bool).
Handle bool_type();
/// A variable-length UTF-8 string type.
Handle string_type();

// --- attributes (on a file, group or dataset) ---
void write_attr(hid_t obj, const std::string& name, const std::string& value);
void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, long value);
void write_attr_bool(hid_t obj, const std::string& name, bool value);
void write_attr(hid_t obj, const std::string& name, std::span<const double> values, std::vector<hsize_t> dims = {});
void write_attr(hid_t obj, const std::string& name, const std::vector<std::string>& values);

/// A dataset growing along axis 0: rows of shape `row` (e.g. {H, W, 3} for images, {n} for
/// joint vectors, {} for scalars), chunked `chunk_rows` rows per chunk, deflate `level` (0:
/// none). append() writes whole rows at the end.
class Growing {
 public:
  Growing() = default;
  Growing(hid_t parent, const std::string& name, hid_t mem_type, std::vector<hsize_t> row, hsize_t chunk_rows, int level);
  /// Appends `rows` rows from `data` (rows * row size values of the dataset's type).
  void append(const void* data, hsize_t rows);
  hsize_t rows() const noexcept { return rows_; }
  hid_t id() const noexcept { return ds_.get(); }
  const std::string& name() const noexcept { return name_; }

 private:
  Handle ds_;
  hid_t type_ = H5I_INVALID_HID;
  std::vector<hsize_t> row_;
  hsize_t rows_ = 0;
  std::string name_;
};

/// Creates group `path` (its parents must exist).
Handle create_group(hid_t parent, const std::string& path);

// --- reading ---
/// Whether `path` names an object in the file (every link on the way checked).
bool exists(hid_t file, const std::string& path);
/// A dataset's dimensions.
std::vector<hsize_t> dims(hid_t dataset);
/// The kind of values a dataset or attribute holds.
enum class Kind { kFloat, kInteger, kBool, kString, kOther };
Kind kind_of(hid_t type);

/// Attributes: false when absent. Present but not what is asked (a string where numbers are
/// asked, an array where one value is, longer than `max_bytes`, unreadable) throws
/// std::runtime_error "attribute NAME: why". Numbers: floats, integers or h5py's bools.
/// Strings: variable or fixed length, scalar or of one element; the bytes as stored (the
/// caller checks their encoding). A variable-length string's size is known only once read:
/// it is bounded by the file's size while read, then held to `max_bytes`.
bool read_attr(hid_t obj, const std::string& name, std::string& out, std::size_t max_bytes);
bool read_attr(hid_t obj, const std::string& name, double& out);
bool read_attr(hid_t obj, const std::string& name, std::vector<double>& out);
/// A one-axis array of strings, at most `max_count` of at most `max_bytes` each.
bool read_attr(hid_t obj, const std::string& name, std::vector<std::string>& out, std::size_t max_count, std::size_t max_bytes);

/// A scalar string dataset (the run report), refused when it is longer than `max_bytes`:
/// before HDF5 reads it (the length stored in a contiguous dataset's descriptor), else before
/// it is copied out of HDF5 (what HDF5 reads is then bounded by the file's size). Throws
/// std::runtime_error saying why.
std::string read_string(hid_t dataset, std::size_t max_bytes);

/// Why a dataset's declared extent cannot be what a file of `file_bytes` holds, or "": a
/// contiguous dataset whose bytes are not all stored in the file, a chunked one declaring more
/// chunks than the file could index, or with chunks never written.
std::string storage_problem(hid_t dataset, std::uint64_t file_bytes);

/// Rows [first, first + count) of a dataset, converted to double (numeric datasets) /
/// uint8 (images).
void read_rows(hid_t dataset, hsize_t first, hsize_t count, std::vector<double>& out);
void read_rows(hid_t dataset, hsize_t first, hsize_t count, std::vector<std::uint8_t>& out);

}  // namespace ulna::h5
