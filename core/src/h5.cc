#include "graspflow/core/h5.h"

#include <mutex>

#include "graspflow/core/error.h"

namespace graspflow::h5 {
namespace {

template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, float>)
    return H5T_NATIVE_FLOAT;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return H5T_NATIVE_UINT64;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return H5T_NATIVE_UINT8;
  else if constexpr (std::is_same_v<T, std::int8_t>)
    return H5T_NATIVE_INT8;
  else
    static_assert(sizeof(T) == 0, "unsupported HDF5 element type");
}

hid_t check(hid_t id, const Location& loc, const std::string& what) {
  if (id < 0) fail(loc.file, "HDF5 failed to {}", what);
  return id;
}
void check(herr_t status, const Location& loc, const std::string& what, int) {
  if (status < 0) fail(loc.file, "HDF5 failed to {}", what);
}

Id string_type() {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return Id(type, H5Tclose);
}

Id untimed_dataset_props() {
  Id props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(props.get(), 0);
  return props;
}

Id open_dataset(const Location& loc, const std::string& name) {
  if (!exists(loc, name)) fail(loc.file, "missing dataset '{}'", name);
  return Id(check(H5Dopen2(loc.id, name.c_str(), H5P_DEFAULT), loc, "open dataset " + name),
            H5Dclose);
}

Id strong_close() {
  Id props(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_fclose_degree(props.get(), H5F_CLOSE_STRONG);
  return props;
}

}  // namespace

Id& Id::operator=(Id&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Id::reset() {
  if (id_ >= 0 && close_) close_(id_);
  id_ = H5I_INVALID_HID;
}

void silence_hdf5_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

File File::create(const std::filesystem::path& path) {
  silence_hdf5_errors();
  File f;
  f.path_ = path.string();
  const hid_t id = H5Fcreate(f.path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, strong_close().get());
  if (id < 0) fail(f.path_, "cannot create HDF5 file");
  f.id_ = Id(id, H5Fclose);
  return f;
}

File File::open_read(const std::filesystem::path& path) {
  silence_hdf5_errors();
  File f;
  f.path_ = path.string();
  if (!std::filesystem::exists(path)) fail(f.path_, "file does not exist");
  const hid_t id = H5Fopen(f.path_.c_str(), H5F_ACC_RDONLY, strong_close().get());
  if (id < 0) fail(f.path_, "not a readable HDF5 file (truncated or corrupt?)");
  f.id_ = Id(id, H5Fclose);
  return f;
}

void File::close() {
  if (id_.get() < 0) return;
  const herr_t flushed = H5Fflush(id_.get(), H5F_SCOPE_GLOBAL);
  const herr_t closed = H5Fclose(id_.get());
  id_ = Id();
  if (flushed < 0 || closed < 0) fail(path_, "HDF5 failed to flush and close (disk full?)");
}

Location group(const Location& parent, const std::string& path) {
  hid_t current = parent.id;
  std::vector<Id> opened;
  std::size_t start = 0;
  while (start < path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string part = path.substr(start, end - start);
    start = end + 1;
    if (part.empty()) continue;
    hid_t next;
    if (H5Lexists(current, part.c_str(), H5P_DEFAULT) > 0)
      next = H5Gopen2(current, part.c_str(), H5P_DEFAULT);
    else {
      Id group_props(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
      H5Pset_obj_track_times(group_props.get(), 0);
      next = H5Gcreate2(current, part.c_str(), H5P_DEFAULT, group_props.get(), H5P_DEFAULT);
    }
    check(next, parent, "open group " + path);
    opened.emplace_back(next, H5Gclose);
    current = next;
  }
  if (opened.empty()) return parent;
  auto owner = std::make_shared<Id>(std::move(opened.back()));
  return {owner->get(), parent.file, owner};
}

bool exists(const Location& loc, const std::string& path) {
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos) {
    if (H5Lexists(loc.id, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return H5Lexists(loc.id, path.c_str(), H5P_DEFAULT) > 0;
}

std::vector<hsize_t> dims(const Location& loc, const std::string& name) {
  Id dataset = open_dataset(loc, name);
  Id space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> shape(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), shape.data(), nullptr);
  return shape;
}

template <class T>
void write(const Location& loc, const std::string& name, std::span<const T> data,
           const std::vector<hsize_t>& shape, const WriteOptions& options) {
  hsize_t count = 1;
  for (hsize_t d : shape) count *= d;
  if (count != data.size())
    fail(loc.file, "dataset '{}': {} values do not fill shape of {} elements", name, data.size(),
         count);
  // An empty shape is a scalar dataset (ACRONYM stores /object/mass and friends so).
  Id space(
      check(shape.empty() ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
            loc, "create dataspace for " + name),
      H5Sclose);
  Id props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!shape.empty() && shape[0] > 0) {
    std::vector<hsize_t> chunk = shape;
    chunk[0] = std::min<hsize_t>(shape[0], options.chunk_rows);
    H5Pset_chunk(props.get(), static_cast<int>(chunk.size()), chunk.data());
    if (options.deflate_level > 0) {
      H5Pset_shuffle(props.get());
      H5Pset_deflate(props.get(), static_cast<unsigned>(options.deflate_level));
    }
    H5Pset_fletcher32(props.get());  // checksums let `verify` catch flipped bytes
  }
  H5Pset_obj_track_times(props.get(), 0);  // no timestamps: same data, same bytes
  Id dataset(check(H5Dcreate2(loc.id, name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                              props.get(), H5P_DEFAULT),
                   loc, "create dataset " + name),
             H5Dclose);
  if (count > 0)
    check(H5Dwrite(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
          loc, "write dataset " + name + " (disk full?)", 0);
}

template <class T>
std::vector<T> read(const Location& loc, const std::string& name, std::vector<hsize_t>* shape) {
  Id dataset = open_dataset(loc, name);
  Id type(H5Dget_type(dataset.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5Tget_class(native_type<T>()))
    fail(loc.file, "dataset '{}' has the wrong element type", name);
  std::vector<hsize_t> s = dims(loc, name);
  hsize_t count = 1;
  for (hsize_t d : s) count *= d;
  std::vector<T> out(count);
  if (count > 0)
    check(H5Dread(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), loc,
          "read dataset " + name + " (corrupt data?)", 0);
  if (shape) *shape = std::move(s);
  return out;
}

#define GRASPFLOW_H5_INSTANTIATE(T)                                               \
  template void write<T>(const Location&, const std::string&, std::span<const T>, \
                         const std::vector<hsize_t>&, const WriteOptions&);       \
  template std::vector<T> read<T>(const Location&, const std::string&, std::vector<hsize_t>*);
GRASPFLOW_H5_INSTANTIATE(double)
GRASPFLOW_H5_INSTANTIATE(float)
GRASPFLOW_H5_INSTANTIATE(std::int64_t)
GRASPFLOW_H5_INSTANTIATE(std::int32_t)
GRASPFLOW_H5_INSTANTIATE(std::uint64_t)
GRASPFLOW_H5_INSTANTIATE(std::uint8_t)
GRASPFLOW_H5_INSTANTIATE(std::int8_t)
#undef GRASPFLOW_H5_INSTANTIATE

void write_strings(const Location& loc, const std::string& name,
                   const std::vector<std::string>& values) {
  std::vector<const char*> pointers;
  pointers.reserve(values.size());
  for (const auto& v : values) pointers.push_back(v.c_str());
  const hsize_t n = values.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id type = string_type();
  Id dataset(check(H5Dcreate2(loc.id, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                              untimed_dataset_props().get(), H5P_DEFAULT),
                   loc, "create dataset " + name),
             H5Dclose);
  if (n > 0)
    check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), loc,
          "write dataset " + name, 0);
}

void write_string(const Location& loc, const std::string& name, const std::string& value) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id type = string_type();
  Id dataset(check(H5Dcreate2(loc.id, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                              untimed_dataset_props().get(), H5P_DEFAULT),
                   loc, "create dataset " + name),
             H5Dclose);
  const char* pointer = value.c_str();
  check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &pointer), loc,
        "write dataset " + name, 0);
}

std::vector<std::string> read_strings(const Location& loc, const std::string& name) {
  Id dataset = open_dataset(loc, name);
  const std::vector<hsize_t> shape = dims(loc, name);
  const hsize_t n = shape.empty() ? 1 : shape[0];
  std::vector<char*> pointers(n, nullptr);
  Id type = string_type();
  if (n > 0)
    check(H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), loc,
          "read dataset " + name, 0);
  std::vector<std::string> out;
  out.reserve(n);
  for (char* p : pointers) {
    out.emplace_back(p ? p : "");
    H5free_memory(p);
  }
  return out;
}

namespace {
template <class T>
void set_numeric_attr(const Location& loc, const std::string& name, T value) {
  if (H5Aexists(loc.id, name.c_str()) > 0) H5Adelete(loc.id, name.c_str());
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attr(check(H5Acreate2(loc.id, name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                           H5P_DEFAULT),
                loc, "create attribute " + name),
          H5Aclose);
  check(H5Awrite(attr.get(), native_type<T>(), &value), loc, "write attribute " + name, 0);
}

Id open_attr(const Location& loc, const std::string& name) {
  if (H5Aexists(loc.id, name.c_str()) <= 0) fail(loc.file, "missing attribute '{}'", name);
  return Id(H5Aopen(loc.id, name.c_str(), H5P_DEFAULT), H5Aclose);
}

template <class T>
T numeric_attr(const Location& loc, const std::string& name) {
  Id attr = open_attr(loc, name);
  T value{};
  check(H5Aread(attr.get(), native_type<T>(), &value), loc, "read attribute " + name, 0);
  return value;
}
}  // namespace

void set_attr(const Location& loc, const std::string& name, const std::string& value) {
  if (H5Aexists(loc.id, name.c_str()) > 0) H5Adelete(loc.id, name.c_str());
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id type = string_type();
  Id attr(check(H5Acreate2(loc.id, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                loc, "create attribute " + name),
          H5Aclose);
  const char* pointer = value.c_str();
  check(H5Awrite(attr.get(), type.get(), &pointer), loc, "write attribute " + name, 0);
}
void set_attr(const Location& loc, const std::string& name, std::int64_t value) {
  set_numeric_attr(loc, name, value);
}
void set_attr(const Location& loc, const std::string& name, double value) {
  set_numeric_attr(loc, name, value);
}
bool has_attr(const Location& loc, const std::string& name) {
  return H5Aexists(loc.id, name.c_str()) > 0;
}
std::string attr_string(const Location& loc, const std::string& name) {
  Id attr = open_attr(loc, name);
  Id type = string_type();
  char* pointer = nullptr;
  check(H5Aread(attr.get(), type.get(), &pointer), loc, "read attribute " + name, 0);
  std::string value = pointer ? pointer : "";
  H5free_memory(pointer);
  return value;
}
std::int64_t attr_int(const Location& loc, const std::string& name) {
  return numeric_attr<std::int64_t>(loc, name);
}
double attr_double(const Location& loc, const std::string& name) {
  return numeric_attr<double>(loc, name);
}

}  // namespace graspflow::h5
