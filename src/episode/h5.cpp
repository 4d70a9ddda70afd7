#include "episode/h5.hpp"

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
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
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

Growing::Growing(hid_t parent, const std::string& name, hid_t mem_type, std::vector<hsize_t> row, hsize_t chunk_rows,
                 int level)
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
  const Handle space(checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()),
                             "create the dataspace of " + name));
  const Handle props(checked(H5Pcreate(H5P_DATASET_CREATE), "create " + name));
  check(H5Pset_chunk(props.get(), static_cast<int>(chunk.size()), chunk.data()), "chunk " + name);
  if (level > 0) check(H5Pset_deflate(props.get(), static_cast<unsigned>(level)), "compress " + name);
  // the file's type: little-endian IEEE doubles or unsigned bytes, whatever the machine's
  const hid_t file_type = H5Tequal(mem_type, H5T_NATIVE_UINT8) > 0   ? H5T_STD_U8LE
                          : H5Tequal(mem_type, H5T_NATIVE_INT8) > 0  ? H5T_STD_I8LE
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

namespace {

/// The attribute's element count (bounded), or -1 when absent or too large.
long attr_count(hid_t a, std::size_t limit) {
  const Handle space(H5Aget_space(a));
  if (!space) return -1;
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  return n < 0 || static_cast<std::size_t>(n) > limit ? -1 : static_cast<long>(n);
}

}  // namespace

bool read_attr(hid_t obj, const std::string& name, std::string& out) {
  if (H5Aexists(obj, name.c_str()) <= 0) return false;
  const Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!a) return false;
  const Handle t(H5Aget_type(a.get()));
  if (!t || H5Tget_class(t.get()) != H5T_STRING || attr_count(a.get(), 1) != 1) return false;
  if (H5Tis_variable_str(t.get()) > 0) {
    const Handle mt = string_type();
    char* p = nullptr;
    if (H5Aread(a.get(), mt.get(), &p) < 0) return false;
    out = p ? std::string(p) : std::string();
    if (p) H5free_memory(p);
    return true;
  }
  const std::size_t size = H5Tget_size(t.get());
  if (size == 0 || size > (1u << 20)) return false;
  std::string buf(size, '\0');
  if (H5Aread(a.get(), t.get(), buf.data()) < 0) return false;
  out = buf.substr(0, buf.find('\0'));
  return true;
}

bool read_attr(hid_t obj, const std::string& name, std::vector<double>& out) {
  if (H5Aexists(obj, name.c_str()) <= 0) return false;
  const Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!a) return false;
  const Handle t(H5Aget_type(a.get()));
  const H5T_class_t c = t ? H5Tget_class(t.get()) : H5T_NO_CLASS;
  if (c != H5T_FLOAT && c != H5T_INTEGER && c != H5T_ENUM) return false;
  const long n = attr_count(a.get(), 1u << 16);
  if (n < 0) return false;
  out.assign(static_cast<std::size_t>(n), 0.0);
  if (c == H5T_ENUM) {
    std::vector<std::int8_t> raw(static_cast<std::size_t>(n));
    if (H5Tget_size(t.get()) != 1 || H5Aread(a.get(), t.get(), raw.data()) < 0) return false;
    for (long i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = raw[static_cast<std::size_t>(i)];
    return true;
  }
  return n == 0 || H5Aread(a.get(), H5T_NATIVE_DOUBLE, out.data()) >= 0;
}

bool read_attr(hid_t obj, const std::string& name, double& out) {
  std::vector<double> v;
  if (!read_attr(obj, name, v) || v.size() != 1) return false;
  out = v[0];
  return true;
}

bool read_attr(hid_t obj, const std::string& name, std::vector<std::string>& out) {
  if (H5Aexists(obj, name.c_str()) <= 0) return false;
  const Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!a) return false;
  const Handle t(H5Aget_type(a.get()));
  if (!t || H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) <= 0) return false;
  const long n = attr_count(a.get(), 1u << 16);
  if (n < 0) return false;
  const Handle mt = string_type();
  std::vector<char*> p(static_cast<std::size_t>(n), nullptr);
  if (n > 0 && H5Aread(a.get(), mt.get(), p.data()) < 0) return false;
  out.clear();
  for (char* s : p) {
    out.emplace_back(s ? s : "");
    if (s) H5free_memory(s);
  }
  return true;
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
