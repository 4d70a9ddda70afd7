#include "episode/h5.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace ulna::h5 {
namespace {

void check(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error("HDF5: cannot " + what);
}

hid_t checked(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  return id;
}

Handle scalar_space() { return Handle(checked(H5Screate(H5S_SCALAR), "create a dataspace")); }

Handle simple_space(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return scalar_space();
  return Handle(checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create a dataspace"));
}

/// Replaces an existing attribute (the writer rewrites "complete", "steps" at the end).
Handle create_attr(hid_t obj, const std::string& name, hid_t type, hid_t space) {
  if (H5Aexists(obj, name.c_str()) > 0) check(H5Adelete(obj, name.c_str()), "replace attribute " + name);
  return Handle(checked(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name));
}

}  // namespace

void Handle::reset() noexcept {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = H5I_INVALID_HID;
}

void quiet_errors() noexcept { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Handle bool_type() {
  Handle t(checked(H5Tenum_create(H5T_NATIVE_INT8), "create the bool type"));
  const std::int8_t f = 0, tr = 1;
  check(H5Tenum_insert(t.get(), "FALSE", &f), "create the bool type");
  check(H5Tenum_insert(t.get(), "TRUE", &tr), "create the bool type");
  return t;
}

Handle string_type() {
  Handle t(checked(H5Tcopy(H5T_C_S1), "create the string type"));
  check(H5Tset_size(t.get(), H5T_VARIABLE), "create the string type");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "create the string type");
  return t;
}

void write_attr(hid_t obj, const std::string& name, const std::string& value) {
  const Handle type = string_type(), space = scalar_space();
  const Handle a = create_attr(obj, name, type.get(), space.get());
  const char* p = value.c_str();
  check(H5Awrite(a.get(), type.get(), &p), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, double value) {
  const Handle space = scalar_space();
  const Handle a = create_attr(obj, name, H5T_IEEE_F64LE, space.get());
  check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, long value) {
  const Handle space = scalar_space();
  const Handle a = create_attr(obj, name, H5T_STD_I64LE, space.get());
  check(H5Awrite(a.get(), H5T_NATIVE_LONG, &value), "write attribute " + name);
}

void write_attr_bool(hid_t obj, const std::string& name, bool value) {
  const Handle type = bool_type(), space = scalar_space();
  const Handle a = create_attr(obj, name, type.get(), space.get());
  const std::int8_t v = value ? 1 : 0;
  check(H5Awrite(a.get(), type.get(), &v), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, std::span<const double> values, std::vector<hsize_t> dims) {
  if (dims.empty()) dims = {values.size()};
  const Handle space = simple_space(dims);
  const Handle a = create_attr(obj, name, H5T_IEEE_F64LE, space.get());
  check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, values.data()), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, const std::vector<std::string>& values) {
  const Handle type = string_type(), space = simple_space({values.size()});
  const Handle a = create_attr(obj, name, type.get(), space.get());
  std::vector<const char*> p;
  for (const auto& v : values) p.push_back(v.c_str());
  if (p.empty()) return;  // an empty list: the attribute with no elements (nothing to write)
  check(H5Awrite(a.get(), type.get(), p.data()), "write attribute " + name);
}

Growing::Growing(hid_t parent, const std::string& name, hid_t mem_type, std::vector<hsize_t> row, hsize_t chunk_rows, int level)
    : type_(mem_type), row_(std::move(row)), name_(name) {
  for (hsize_t d : row_) {
    if (d == 0) throw std::runtime_error("HDF5: dataset " + name + " would have rows of no values");
  }
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{chunk_rows};
  for (hsize_t d : row_) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const Handle space(
      checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()), "create the dataspace of " + name));
  const Handle props(checked(H5Pcreate(H5P_DATASET_CREATE), "create " + name));
  check(H5Pset_chunk(props.get(), static_cast<int>(chunk.size()), chunk.data()), "chunk " + name);
  if (level > 0) check(H5Pset_deflate(props.get(), static_cast<unsigned>(level)), "compress " + name);
  // the file's type: little-endian IEEE doubles or unsigned bytes, whatever the machine's
  const hid_t file_type = H5Tequal(mem_type, H5T_NATIVE_UINT8) > 0  ? H5T_STD_U8LE
                          : H5Tequal(mem_type, H5T_NATIVE_INT8) > 0 ? H5T_STD_I8LE
                                                                    : H5T_IEEE_F64LE;
  ds_ = Handle(checked(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, props.get(), H5P_DEFAULT),
                       "create dataset " + name));
}

void Growing::append(const void* data, hsize_t rows) {
  if (rows == 0) return;
  std::vector<hsize_t> dims{rows_ + rows}, start{rows_}, count{rows};
  for (hsize_t d : row_) {
    dims.push_back(d);
    start.push_back(0);
    count.push_back(d);
  }
  check(H5Dset_extent(ds_.get(), dims.data()), "extend " + name_);
  const Handle file_space(checked(H5Dget_space(ds_.get()), "select in " + name_));
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
        "select in " + name_);
  const Handle mem_space = simple_space(count);
  check(H5Dwrite(ds_.get(), type_, mem_space.get(), file_space.get(), H5P_DEFAULT, data), "write " + name_);
  rows_ += rows;
}

Handle create_group(hid_t parent, const std::string& path) {
  return Handle(checked(H5Gcreate2(parent, path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + path));
}

bool exists(hid_t file, const std::string& path) {
  if (path.empty() || path[0] != '/') return false;
  std::size_t pos = 1;
  while (true) {
    const std::size_t next = path.find('/', pos);
    const std::string prefix = path.substr(0, next);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (H5Oexists_by_name(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

std::vector<hsize_t> dims(hid_t dataset) {
  const Handle space(checked(H5Dget_space(dataset), "read a dataspace"));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 8) throw std::runtime_error("HDF5: a dataset of rank " + std::to_string(rank));
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  return d;
}

Kind kind_of(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_FLOAT:
      return Kind::kFloat;
    case H5T_INTEGER:
      return Kind::kInteger;
    case H5T_ENUM:
      return H5Tget_size(type) == 1 && H5Tget_nmembers(type) == 2 ? Kind::kBool : Kind::kOther;
    case H5T_STRING:
      return Kind::kString;
    default:
      return Kind::kOther;
  }
}

namespace {

std::string count_text(long double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.0Lf", v);
  return b;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kFloat:
      return "floating-point numbers";
    case Kind::kInteger:
      return "integers";
    case Kind::kBool:
      return "a boolean";
    case Kind::kString:
      return "a string";
    default:
      return "values of another type";
  }
}

/// An open attribute with its type and element count; `found` false when absent.
struct Attr {
  Handle a, type;
  Kind kind = Kind::kOther;
  hssize_t count = 0;
  bool found = false;
};

Attr open_attr(hid_t obj, const std::string& name) {
  Attr r;
  if (H5Aexists(obj, name.c_str()) <= 0) return r;
  const auto fail = [&](const std::string& why) { return std::runtime_error("attribute " + name + ": " + why); };
  r.a = Handle(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!r.a) throw fail("cannot be opened");
  r.type = Handle(H5Aget_type(r.a.get()));
  const Handle space(H5Aget_space(r.a.get()));
  if (!r.type || !space) throw fail("cannot be read");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  r.count = H5Sget_simple_extent_npoints(space.get());
  if (rank < 0 || rank > 1 || r.count < 0) throw fail("not a value or a list of values (rank " + std::to_string(rank) + ")");
  r.kind = kind_of(r.type.get());
  r.found = true;
  return r;
}

/// One string element of `type` (variable or fixed length) from `buf`, bounded.
std::string checked_string(const std::string& name, const char* p, std::size_t max_bytes) {
  const std::size_t len = p ? std::strlen(p) : 0;
  if (len > max_bytes) {
    throw std::runtime_error("attribute " + name + ": " + std::to_string(len) + " bytes, at most " + std::to_string(max_bytes) +
                             " expected");
  }
  return p ? std::string(p, len) : std::string();
}

/// Every string of an attribute (count elements), each at most max_bytes.
std::vector<std::string> read_strings(const Attr& at, const std::string& name, std::size_t max_bytes) {
  const auto fail = [&](const std::string& why) { return std::runtime_error("attribute " + name + ": " + why); };
  if (at.kind != Kind::kString) throw fail(std::string(kind_name(at.kind)) + ", expected text");
  const auto n = static_cast<std::size_t>(at.count);
  std::vector<std::string> out;
  if (H5Tis_variable_str(at.type.get()) > 0) {
    const Handle mt = string_type();
    std::vector<char*> p(n, nullptr);
    if (n > 0 && H5Aread(at.a.get(), mt.get(), p.data()) < 0) throw fail("cannot be read");
    std::string error;
    for (char* s : p) {
      try {
        if (error.empty()) out.push_back(checked_string(name, s, max_bytes));
      } catch (const std::exception& e) {
        error = e.what();
      }
      if (s) H5free_memory(s);
    }
    if (!error.empty()) throw std::runtime_error(error);
    return out;
  }
  const std::size_t size = H5Tget_size(at.type.get());
  if (size == 0 || size > max_bytes + 1)
    throw fail(std::to_string(size) + " bytes a string, at most " + std::to_string(max_bytes) + " expected");
  std::vector<char> buf(n * size + 1, '\0');
  if (n > 0 && H5Aread(at.a.get(), at.type.get(), buf.data()) < 0) throw fail("cannot be read");
  for (std::size_t i = 0; i < n; ++i) {
    const char* s = buf.data() + i * size;
    out.emplace_back(s, strnlen(s, size));
  }
  return out;
}

}  // namespace

bool read_attr(hid_t obj, const std::string& name, std::string& out, std::size_t max_bytes) {
  const Attr at = open_attr(obj, name);
  if (!at.found) return false;
  if (at.count != 1) throw std::runtime_error("attribute " + name + ": " + std::to_string(at.count) + " strings, expected one");
  out = read_strings(at, name, max_bytes).at(0);
  return true;
}

bool read_attr(hid_t obj, const std::string& name, std::vector<double>& out) {
  const Attr at = open_attr(obj, name);
  if (!at.found) return false;
  const auto fail = [&](const std::string& why) { return std::runtime_error("attribute " + name + ": " + why); };
  if (at.kind != Kind::kFloat && at.kind != Kind::kInteger && at.kind != Kind::kBool) {
    throw fail(std::string(kind_name(at.kind)) + ", expected numbers");
  }
  if (at.count > (1 << 16)) throw fail(std::to_string(at.count) + " values, at most 65536 expected");
  const auto n = static_cast<std::size_t>(at.count);
  out.assign(n, 0.0);
  if (n == 0) return true;
  if (at.kind == Kind::kBool) {
    std::vector<std::int8_t> raw(n);
    if (H5Aread(at.a.get(), at.type.get(), raw.data()) < 0) throw fail("cannot be read");
    for (std::size_t i = 0; i < n; ++i) out[i] = raw[i];
    return true;
  }
  if (H5Aread(at.a.get(), H5T_NATIVE_DOUBLE, out.data()) < 0) throw fail("cannot be read as numbers");
  return true;
}

bool read_attr(hid_t obj, const std::string& name, double& out) {
  std::vector<double> v;
  if (!read_attr(obj, name, v)) return false;
  if (v.size() != 1) throw std::runtime_error("attribute " + name + ": " + std::to_string(v.size()) + " values, expected one");
  out = v[0];
  return true;
}

bool read_attr(hid_t obj, const std::string& name, std::vector<std::string>& out, std::size_t max_count, std::size_t max_bytes) {
  const Attr at = open_attr(obj, name);
  if (!at.found) return false;
  if (static_cast<std::size_t>(at.count) > max_count) {
    throw std::runtime_error("attribute " + name + ": " + std::to_string(at.count) + " strings, at most " +
                             std::to_string(max_count) + " expected");
  }
  out = read_strings(at, name, max_bytes);
  return true;
}

namespace {

/// HDF5's allocator for variable-length data, refusing more than `max` bytes (the read then
/// fails before the string is copied out or used).
struct VlenLimit {
  std::size_t max = 0, asked = 0;
};

void* limited_alloc(std::size_t size, void* info) {
  auto* limit = static_cast<VlenLimit*>(info);
  limit->asked = std::max(limit->asked, size);
  return size > limit->max ? nullptr : std::malloc(size);
}

void limited_free(void* p, void*) { std::free(p); }

}  // namespace

std::string read_string(hid_t dataset, std::size_t max_bytes) {
  const Handle t(H5Dget_type(dataset)), space(H5Dget_space(dataset));
  if (!t || !space) throw std::runtime_error("cannot be read");
  if (kind_of(t.get()) != Kind::kString || H5Tis_variable_str(t.get()) <= 0) {
    throw std::runtime_error(std::string(kind_name(kind_of(t.get()))) + ", expected a variable-length string");
  }
  if (H5Sget_simple_extent_npoints(space.get()) != 1) throw std::runtime_error("not one string");
  // a contiguous dataset's raw data is the string's descriptor: its length (4 bytes,
  // little-endian), then where it is in the global heap; read here, before HDF5 reads it
  if (const haddr_t at = H5Dget_offset(dataset); at != HADDR_UNDEF) {
    std::string file(static_cast<std::size_t>(std::max<ssize_t>(0, H5Fget_name(dataset, nullptr, 0))), '\0');
    H5Fget_name(dataset, file.data(), file.size() + 1);
    std::uint8_t b[4] = {0, 0, 0, 0};
    if (std::FILE* fp = std::fopen(file.c_str(), "rb")) {
      const bool got = std::fseek(fp, static_cast<long>(at), SEEK_SET) == 0 && std::fread(b, 1, 4, fp) == 4;
      std::fclose(fp);
      const std::uint64_t len = got ? b[0] | b[1] << 8 | b[2] << 16 | static_cast<std::uint64_t>(b[3]) << 24 : 0;
      if (len > max_bytes) {
        throw std::runtime_error(std::to_string(len) + " bytes, at most " + std::to_string(max_bytes) + " expected");
      }
    }
  }
  const Handle mt = string_type();
  VlenLimit limit{max_bytes + 1};  // the string and its terminating NUL (what is left to a damaged descriptor)
  const Handle dxpl(checked(H5Pcreate(H5P_DATASET_XFER), "read a string"));
  check(H5Pset_vlen_mem_manager(dxpl.get(), limited_alloc, &limit, limited_free, nullptr), "read a string");
  char* p = nullptr;
  if (H5Dread(dataset, mt.get(), H5S_ALL, H5S_ALL, dxpl.get(), &p) < 0) {
    if (limit.asked > limit.max) {
      throw std::runtime_error(std::to_string(limit.asked - 1) + " bytes, at most " + std::to_string(max_bytes) + " expected");
    }
    throw std::runtime_error("cannot be read");
  }
  std::string s = p ? std::string(p, strnlen(p, max_bytes + 1)) : std::string();
  std::free(p);
  if (s.size() > max_bytes) throw std::runtime_error("longer than " + std::to_string(max_bytes) + " bytes");
  return s;
}

std::string storage_problem(hid_t dataset, std::uint64_t file_bytes) {
  const Handle space(H5Dget_space(dataset)), type(H5Dget_type(dataset)), dcpl(H5Dget_create_plist(dataset));
  if (!space || !type || !dcpl) return "its storage cannot be read";
  const std::vector<hsize_t> d = dims(dataset);
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  if (layout == H5D_CONTIGUOUS) {
    long double bytes = static_cast<long double>(H5Tget_size(type.get()));
    for (hsize_t x : d) bytes *= static_cast<long double>(x);
    if (bytes > static_cast<long double>(file_bytes) || H5Dget_storage_size(dataset) < static_cast<hsize_t>(bytes)) {
      return "declares " + count_text(bytes) + " bytes, which a file of " + std::to_string(file_bytes) + " bytes does not hold";
    }
    return "";
  }
  if (layout != H5D_CHUNKED) return "";  // compact: in the object's header
  std::vector<hsize_t> chunk(d.size(), 1);
  if (H5Pget_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) != static_cast<int>(d.size())) {
    return "its chunks cannot be read";
  }
  long double spanned = 1;
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (chunk[k] == 0) return "a chunk of no size";
    spanned *= static_cast<long double>((d[k] + chunk[k] - 1) / chunk[k]);
  }
  // every chunk has an entry in the file's chunk index (more than 8 bytes each)
  if (spanned > static_cast<long double>(file_bytes) / 8) {
    return "declares " + count_text(spanned) + " chunks, more than a file of " + std::to_string(file_bytes) + " bytes can hold";
  }
  hsize_t written = 0;
  if (H5Dget_num_chunks(dataset, space.get(), &written) < 0) return "its chunks cannot be counted";
  // the writer writes whole rows; a run killed mid-step may leave the last chunk unwritten
  if (static_cast<long double>(written) + 1 < spanned) {
    return "declares " + count_text(spanned) + " chunks of which " + std::to_string(written) + " were written";
  }
  return "";
}

namespace {

template <class T>
void read_rows_as(hid_t dataset, hsize_t first, hsize_t count, hid_t mem_type, std::vector<T>& out) {
  const std::vector<hsize_t> d = dims(dataset);
  if (d.empty() || first + count > d[0]) throw std::runtime_error("HDF5: rows past the end of a dataset");
  std::vector<hsize_t> start{first}, n{count};
  hsize_t row = 1;
  for (std::size_t i = 1; i < d.size(); ++i) {
    start.push_back(0);
    n.push_back(d[i]);
    row *= d[i];
  }
  out.resize(static_cast<std::size_t>(count * row));
  if (count == 0 || row == 0) return;
  const Handle file_space(checked(H5Dget_space(dataset), "select rows"));
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, n.data(), nullptr), "select rows");
  const Handle mem_space(checked(H5Screate_simple(static_cast<int>(n.size()), n.data(), nullptr), "select rows"));
  check(H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()), "read rows");
}

}  // namespace

void read_rows(hid_t dataset, hsize_t first, hsize_t count, std::vector<double>& out) {
  read_rows_as(dataset, first, count, H5T_NATIVE_DOUBLE, out);
}

void read_rows(hid_t dataset, hsize_t first, hsize_t count, std::vector<std::uint8_t>& out) {
  read_rows_as(dataset, first, count, H5T_NATIVE_UINT8, out);
}

}  // namespace ulna::h5
