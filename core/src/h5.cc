#include "graspflow/core/h5.h"

#include <algorithm>
#include <cerrno>
#include <sstream>

#include "graspflow/core/error.h"
#include "graspflow/core/hash.h"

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

// `name` as seen from the file's root ("a/b/values" for "values" in group a/b), for messages.
std::string path_in_file(const Location& loc, const std::string& name) {
  const ssize_t size = H5Iget_name(loc.id, nullptr, 0);
  if (size <= 1) return name;  // the root ("/"), or no name to give
  std::string group(static_cast<std::size_t>(size) + 1, '\0');
  H5Iget_name(loc.id, group.data(), group.size());
  group.resize(static_cast<std::size_t>(size));
  return group.substr(1) + "/" + name;
}

// The kind of element a dataset holds, in words.
const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "floating-point";
    case H5T_STRING:
      return "string";
    default:
      return "non-numeric";
  }
}

Id open_dataset(const Location& loc, const std::string& name) {
  if (!exists(loc, name)) fail(loc.file, "missing dataset '{}'", path_in_file(loc, name));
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

namespace {
// HDF5 1.10 crashes in its atexit handler (H5F__close_cb) on a file whose H5Fclose failed, e.g.
// on a full disk. Every file is closed explicitly (RAII), so skip that handler; registered at
// static initialisation, before the library initialises itself.
const bool kNoAtexit = [] {
  H5dont_atexit();
  return true;
}();
}  // namespace

void silence_hdf5_errors() {
  (void)kNoAtexit;
  // Once per thread: a thread-safe HDF5 keeps an error stack, and its printing, per thread.
  thread_local const bool silenced = H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0;
  (void)silenced;
}

File File::create(const std::filesystem::path& path) {
  silence_hdf5_errors();
  File f;
  f.path_ = path.string();
  errno = 0;
  const hid_t id = H5Fcreate(f.path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, strong_close().get());
  if (id < 0)
    fail(f.path_, "cannot create HDF5 file{}",
         errno == ENOSPC ? ": no space left on device (disk full?)" : "");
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

File File::open_write(const std::filesystem::path& path) {
  silence_hdf5_errors();
  File f;
  f.path_ = path.string();
  if (!std::filesystem::exists(path)) fail(f.path_, "file does not exist");
  const hid_t id = H5Fopen(f.path_.c_str(), H5F_ACC_RDWR, strong_close().get());
  if (id < 0) fail(f.path_, "cannot open the HDF5 file for writing (corrupt or read-only?)");
  f.id_ = Id(id, H5Fclose);
  return f;
}

void File::close() {
  if (id_.get() < 0) return;
  // Closed exactly once: closing again after a failed H5Fclose (a full disk) crashes HDF5.
  const hid_t id = id_.release();
  const herr_t flushed = H5Fflush(id, H5F_SCOPE_GLOBAL);
  const herr_t closed = H5Fclose(id);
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
  const H5T_class_t stored = H5Tget_class(type.get()), wanted = H5Tget_class(native_type<T>());
  if (stored != wanted)
    fail(loc.file, "dataset '{}' holds {} values, expected {}", path_in_file(loc, name),
         class_name(stored), class_name(wanted));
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

std::string read_string(const Location& loc, const std::string& name) {
  Id dataset = open_dataset(loc, name);
  Id file_type(check(H5Dget_type(dataset.get()), loc, "get the type of " + name), H5Tclose);
  if (H5Tget_class(file_type.get()) != H5T_STRING)
    fail(loc.file, "dataset '{}' is not a string", name);
  hsize_t count = 1;
  for (hsize_t d : dims(loc, name)) count *= d;
  if (count != 1) fail(loc.file, "dataset '{}' holds {} strings, not one", name, count);
  if (H5Tis_variable_str(file_type.get()) > 0) return read_strings(loc, name).front();
  const std::size_t size = H5Tget_size(file_type.get());
  std::string buffer(size, '\0');
  check(H5Dread(dataset.get(), file_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), loc,
        "read dataset " + name, 0);
  buffer.resize(buffer.find('\0') == std::string::npos ? size : buffer.find('\0'));
  return buffer;
}

void remove(const Location& loc, const std::string& path) {
  check(H5Ldelete(loc.id, path.c_str(), H5P_DEFAULT), loc, "remove " + path, 0);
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
void stamp_schema(const Location& loc, const Schema& schema) {
  set_attr(loc, "schema", std::string(schema.name));
  set_attr(loc, "schema_version", schema.version);
}

bool has_schema(const Location& loc, const Schema& schema) {
  return has_attr(loc, "schema") && attr_string(loc, "schema") == schema.name;
}

std::string schema_problem(const Location& loc, const Schema& schema) {
  if (!has_schema(loc, schema))
    return fmt::format("not a graspflow {} (attribute 'schema' is not '{}')", schema.what,
                       schema.name);
  if (!has_attr(loc, "schema_version")) return "no attribute 'schema_version'";
  const std::int64_t version = attr_int(loc, "schema_version");
  if (version != schema.version)
    return fmt::format("{} schema version {} is not the supported version {}", schema.what, version,
                       schema.version);
  return "";
}

void require_schema(const Location& loc, const Schema& schema) {
  if (std::string problem = schema_problem(loc, schema); !problem.empty())
    fail(loc.file, "{}", problem);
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

namespace {
herr_t collect_dataset(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET) static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> dataset_paths(const Location& loc) {
  std::vector<std::string> paths;
  check(H5Ovisit(loc.id, H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &paths), loc,
        "list the datasets", 0);
  std::sort(paths.begin(), paths.end());
  return paths;
}

std::vector<hsize_t> read_through(const Location& loc, const std::string& name) {
  Id dataset = open_dataset(loc, name);
  const std::vector<hsize_t> shape = dims(loc, name);
  hsize_t count = 1;
  for (hsize_t d : shape) count *= d;
  if (count == 0) return shape;
  Id file_type(check(H5Dget_type(dataset.get()), loc, "get the type of " + name), H5Tclose);
  if (H5Tis_variable_str(file_type.get()) > 0) {
    std::vector<char*> pointers(count, nullptr);
    Id type = string_type();
    const herr_t status =
        H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data());
    Id space(H5Dget_space(dataset.get()), H5Sclose);
    if (status >= 0) H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, pointers.data());
    check(status, loc, "read dataset " + name + " (corrupt data?)", 0);
    return shape;
  }
  Id memory_type(check(H5Tget_native_type(file_type.get(), H5T_DIR_ASCEND), loc,
                       "get the memory type of " + name),
                 H5Tclose);
  std::vector<unsigned char> buffer(count * H5Tget_size(memory_type.get()));
  check(H5Dread(dataset.get(), memory_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
        loc, "read dataset " + name + " (corrupt data? checksum mismatch?)", 0);
  return shape;
}

void write_concat(const Location& loc, const std::string& name,
                  const std::vector<ConcatSource>& sources, bool virtual_dataset) {
  if (sources.empty()) fail(loc.file, "dataset '{}': nothing to concatenate", name);
  std::vector<hsize_t> total = sources.front().dims;
  if (total.empty()) fail(loc.file, "dataset '{}': cannot concatenate scalars", name);
  total[0] = 0;
  for (const ConcatSource& source : sources) {
    if (source.dims.size() != total.size() ||
        !std::equal(source.dims.begin() + 1, source.dims.end(), total.begin() + 1))
      fail(source.file.string(), "dataset '{}' has a shape that does not line up with {}'s",
           source.dataset, sources.front().file.string());
    total[0] += source.dims[0];
  }
  const File first = File::open_read(sources.front().file);
  const Location first_root = first.root();
  Id first_dataset = open_dataset(first_root, sources.front().dataset);
  Id file_type(check(H5Dget_type(first_dataset.get()), first_root, "get the type of " + name),
               H5Tclose);
  Id space(check(H5Screate_simple(static_cast<int>(total.size()), total.data(), nullptr), loc,
                 "create dataspace for " + name),
           H5Sclose);
  auto select_rows = [&](hsize_t offset, const std::vector<hsize_t>& part) {
    std::vector<hsize_t> start(total.size(), 0);
    start[0] = offset;
    check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, part.data(),
                              nullptr),
          loc, "select rows of " + name, 0);
  };

  if (virtual_dataset) {
    Id props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(props.get(), 0);
    hsize_t offset = 0;
    for (const ConcatSource& source : sources) {
      if (source.dims[0] == 0) continue;
      Id source_space(
          H5Screate_simple(static_cast<int>(source.dims.size()), source.dims.data(), nullptr),
          H5Sclose);
      select_rows(offset, source.dims);
      check(H5Pset_virtual(props.get(), space.get(), source.link.c_str(), source.dataset.c_str(),
                           source_space.get()),
            loc, "map " + source.link + " into virtual dataset " + name, 0);
      offset += source.dims[0];
    }
    H5Sselect_all(space.get());
    Id dataset(check(H5Dcreate2(loc.id, name.c_str(), file_type.get(), space.get(), H5P_DEFAULT,
                                props.get(), H5P_DEFAULT),
                     loc, "create virtual dataset " + name),
               H5Dclose);
    return;
  }

  Id props(
      check(H5Dget_create_plist(first_dataset.get()), first_root, "read properties of " + name),
      H5Pclose);
  Id dataset(check(H5Dcreate2(loc.id, name.c_str(), file_type.get(), space.get(), H5P_DEFAULT,
                              props.get(), H5P_DEFAULT),
                   loc, "create dataset " + name),
             H5Dclose);
  const bool strings = H5Tis_variable_str(file_type.get()) > 0;
  Id memory_type =
      strings ? string_type() : Id(H5Tget_native_type(file_type.get(), H5T_DIR_ASCEND), H5Tclose);
  const std::size_t element_size = H5Tget_size(memory_type.get());
  hsize_t offset = 0;
  for (const ConcatSource& source : sources) {
    hsize_t count = 1;
    for (hsize_t d : source.dims) count *= d;
    if (count == 0) continue;
    const File part_file = File::open_read(source.file);
    const Location part_root = part_file.root();
    Id part = open_dataset(part_root, source.dataset);
    std::vector<unsigned char> buffer(count * element_size);
    Id part_space(H5Dget_space(part.get()), H5Sclose);
    check(H5Dread(part.get(), memory_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
          part_root, "read dataset " + source.dataset + " (corrupt data?)", 0);
    select_rows(offset, source.dims);
    Id memory_space(
        H5Screate_simple(static_cast<int>(source.dims.size()), source.dims.data(), nullptr),
        H5Sclose);
    const herr_t written = H5Dwrite(dataset.get(), memory_type.get(), memory_space.get(),
                                    space.get(), H5P_DEFAULT, buffer.data());
    if (strings) H5Dvlen_reclaim(memory_type.get(), part_space.get(), H5P_DEFAULT, buffer.data());
    check(written, loc, "write dataset " + name + " (disk full?)", 0);
    offset += source.dims[0];
  }
}

void copy_object(const Location& src, const std::string& name, const Location& dst) {
  check(H5Ocopy(src.id, name.c_str(), dst.id, name.c_str(), H5P_DEFAULT, H5P_DEFAULT), dst,
        "copy " + name + " from " + src.file, 0);
}

bool is_virtual(const Location& loc, const std::string& name) {
  Id dataset = open_dataset(loc, name);
  Id props(H5Dget_create_plist(dataset.get()), H5Pclose);
  return H5Pget_layout(props.get()) == H5D_VIRTUAL;
}

}  // namespace graspflow::h5

namespace graspflow::h5 {
namespace {

struct Visited {
  std::vector<std::string> objects;  // every group and dataset, "." for the start
  std::vector<std::string> datasets;
};
herr_t collect_object(hid_t, const char* name, const H5O_info_t* info, void* data) {
  auto* visited = static_cast<Visited*>(data);
  if (info->type == H5O_TYPE_DATASET || info->type == H5O_TYPE_GROUP)
    visited->objects.push_back(name);
  if (info->type == H5O_TYPE_DATASET) visited->datasets.push_back(name);
  return 0;
}

// The element type as a reader sees it: class, size, sign; strings are hashed as text.
void mix_type(Fnv1a& hash, hid_t type) {
  hash.mix_value(static_cast<std::int32_t>(H5Tget_class(type)));
  if (H5Tget_class(type) == H5T_STRING) return;
  hash.mix_value(static_cast<std::uint64_t>(H5Tget_size(type)));
  if (H5Tget_class(type) == H5T_INTEGER)
    hash.mix_value(static_cast<std::int32_t>(H5Tget_sign(type)));
}

// Reads `count` elements of a dataset or attribute (through `read(memory_type, buffer)`) into
// the hash. Variable-length strings are read as text; everything else in its native type.
template <class Read>
void mix_values(Fnv1a& hash, hid_t file_type, hsize_t count, const Location& loc,
                const std::string& what, Read&& read) {
  if (count == 0) return;
  if (H5Tis_variable_str(file_type) > 0) {
    Id type = string_type();
    std::vector<char*> pointers(count, nullptr);
    const herr_t status = read(type.get(), pointers.data());
    for (char* p : pointers) {
      hash.mix_string(p ? std::string_view(p) : std::string_view());
      H5free_memory(p);
    }
    check(status, loc, "read " + what + " (corrupt data?)", 0);
    return;
  }
  Id memory_type(
      check(H5Tget_native_type(file_type, H5T_DIR_ASCEND), loc, "get the memory type of " + what),
      H5Tclose);
  std::vector<unsigned char> buffer(count * H5Tget_size(memory_type.get()));
  check(read(memory_type.get(), buffer.data()), loc,
        "read " + what + " (corrupt data? checksum mismatch?)", 0);
  hash.mix(buffer.data(), buffer.size());
}

hsize_t element_count(hid_t space) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  return n < 0 ? 0 : static_cast<hsize_t>(n);
}

struct AttributeWalk {
  const Location* loc;
  std::string prefix;  // "PATH@" or "@"
  bool skip_digests;
  std::map<std::string, std::string>* out;
};
herr_t digest_attribute(hid_t object, const char* name, const H5A_info_t*, void* data) {
  auto* walk = static_cast<AttributeWalk*>(data);
  if (walk->skip_digests && std::string_view(name) == kDigestsAttribute) return 0;
  const std::string what = "attribute " + walk->prefix + name;
  Id attr(check(H5Aopen(object, name, H5P_DEFAULT), *walk->loc, "open " + what), H5Aclose);
  Id type(check(H5Aget_type(attr.get()), *walk->loc, "get the type of " + what), H5Tclose);
  Id space(check(H5Aget_space(attr.get()), *walk->loc, "get the shape of " + what), H5Sclose);
  Fnv1a hash;
  mix_type(hash, type.get());
  const hsize_t count = element_count(space.get());
  hash.mix_value(static_cast<std::uint64_t>(count));
  mix_values(hash, type.get(), count, *walk->loc, what,
             [&](hid_t memory, void* buffer) { return H5Aread(attr.get(), memory, buffer); });
  (*walk->out)[walk->prefix + name] = hash.hex();
  return 0;
}

}  // namespace

std::map<std::string, std::string> content_digests(const Location& loc) {
  Visited visited;
  check(H5Ovisit(loc.id, H5_INDEX_NAME, H5_ITER_INC, collect_object, &visited), loc,
        "list the objects", 0);
  std::map<std::string, std::string> digests;
  for (const std::string& name : visited.objects) {
    const bool self = name == ".";
    Id object(check(H5Oopen(loc.id, name.c_str(), H5P_DEFAULT), loc, "open " + name), H5Oclose);
    AttributeWalk walk{&loc, self ? "@" : name + "@", self, &digests};
    hsize_t index = 0;
    check(H5Aiterate2(object.get(), H5_INDEX_NAME, H5_ITER_INC, &index, digest_attribute, &walk),
          loc, "read the attributes of " + name, 0);
  }
  for (const std::string& name : visited.datasets) {
    Id dataset = open_dataset(loc, name);
    Id type(check(H5Dget_type(dataset.get()), loc, "get the type of " + name), H5Tclose);
    Fnv1a hash;
    mix_type(hash, type.get());
    const std::vector<hsize_t> shape = dims(loc, name);
    hash.mix_value(static_cast<std::uint64_t>(shape.size()));
    hsize_t count = 1;
    for (hsize_t d : shape) {
      hash.mix_value(static_cast<std::uint64_t>(d));
      count *= d;
    }
    mix_values(hash, type.get(), count, loc, "dataset " + name, [&](hid_t memory, void* buffer) {
      return H5Dread(dataset.get(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
    });
    digests[name] = hash.hex();
  }
  return digests;
}

void set_content_digests(const Location& loc) {
  std::string text;
  for (const auto& [key, digest] : content_digests(loc)) text += key + "\t" + digest + "\n";
  set_attr(loc, kDigestsAttribute, text);
}

bool has_content_digests(const Location& loc) { return has_attr(loc, kDigestsAttribute); }

std::string digest_problem(const Location& loc) {
  const std::map<std::string, std::string> actual = content_digests(loc);
  if (!has_content_digests(loc)) return fmt::format("no attribute '{}'", kDigestsAttribute);
  std::map<std::string, std::string> stored;
  std::istringstream text(attr_string(loc, kDigestsAttribute));
  for (std::string line; std::getline(text, line);) {
    const std::size_t tab = line.rfind('\t');
    if (tab == std::string::npos)
      return fmt::format("attribute '{}' is unreadable (line '{}')", kDigestsAttribute, line);
    stored[line.substr(0, tab)] = line.substr(tab + 1);
  }
  auto describe = [](const std::string& key) {
    const std::size_t at = key.find('@');
    if (at == std::string::npos) return fmt::format("dataset '{}'", key);
    return at == 0 ? fmt::format("attribute '{}'", key.substr(1))
                   : fmt::format("attribute '{}' of '{}'", key.substr(at + 1), key.substr(0, at));
  };
  std::string missing, unexpected;
  for (const auto& [key, digest] : stored) {
    const auto it = actual.find(key);
    if (it == actual.end()) {
      if (missing.empty()) missing = key;
    } else if (it->second != digest) {
      return fmt::format("{} differs from its stored digest (changed since it was written)",
                         describe(key));
    }
  }
  for (const auto& [key, digest] : actual)
    if (!stored.count(key)) {
      unexpected = key;
      break;
    }
  if (!missing.empty() && !unexpected.empty())
    return fmt::format("{} is missing and {} is unexpected (renamed?)", describe(missing),
                       describe(unexpected));
  if (!missing.empty())
    return fmt::format("{} is missing (renamed or deleted?)", describe(missing));
  if (!unexpected.empty())
    return fmt::format("{} is unexpected (not in the stored digests)", describe(unexpected));
  return "";
}

}  // namespace graspflow::h5
