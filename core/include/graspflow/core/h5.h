// A thin RAII layer over the HDF5 C API: files, groups, whole-array datasets (chunked and
// compressed), string tables and attributes. Every failure throws Error naming the file and
// the dataset. Layouts are documented in docs/output-formats.md.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace graspflow::h5 {

// Owns one HDF5 identifier.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept;
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { reset(); }
  hid_t get() const { return id_; }
  void reset();
  // Gives up ownership without closing.
  hid_t release() {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

// A group or file, with the file name kept for error messages. Groups close with their last
// Location copy (files are opened with H5F_CLOSE_STRONG, so closing the file closes them too).
struct Location {
  hid_t id;
  std::string file;
  std::shared_ptr<Id> owner;  // null for a file's root
};

class File {
 public:
  static File create(const std::filesystem::path& path);  // truncates
  static File open_read(const std::filesystem::path& path);
  // An existing file, to add to or change (graspflow label --acronym adds a quality group to
  // a copy of its input).
  static File open_write(const std::filesystem::path& path);
  Location root() const { return {id_.get(), path_, nullptr}; }
  const std::string& path() const { return path_; }
  void close();  // flushes; throws on failure (a full disk shows here)

 private:
  Id id_;
  std::string path_;
};

struct WriteOptions {
  std::size_t chunk_rows = 4096;  // rows along the first dimension per chunk
  int deflate_level = 4;          // 0 disables compression
};

Location group(const Location& parent, const std::string& path);  // creates missing groups
bool exists(const Location& loc, const std::string& path);
// Number of rows (first dimension) of a dataset; all its dims through `dims`.
std::vector<hsize_t> dims(const Location& loc, const std::string& name);

template <class T>
void write(const Location& loc, const std::string& name, std::span<const T> data,
           const std::vector<hsize_t>& shape, const WriteOptions& options = {});
template <class T>
std::vector<T> read(const Location& loc, const std::string& name,
                    std::vector<hsize_t>* shape = nullptr);

void write_strings(const Location& loc, const std::string& name,
                   const std::vector<std::string>& values);
std::vector<std::string> read_strings(const Location& loc, const std::string& name);
// A scalar variable-length string dataset (ACRONYM stores /object/file and /gripper/type so).
void write_string(const Location& loc, const std::string& name, const std::string& value);
// One string: a scalar or one-element dataset of variable- or fixed-length strings (files
// written by h5py use either). Fails naming the file and dataset for anything else.
std::string read_string(const Location& loc, const std::string& name);
// Unlinks the group or dataset `path` (its space in the file is not reclaimed).
void remove(const Location& loc, const std::string& path);

void set_attr(const Location& loc, const std::string& name, const std::string& value);
void set_attr(const Location& loc, const std::string& name, std::int64_t value);
void set_attr(const Location& loc, const std::string& name, double value);
bool has_attr(const Location& loc, const std::string& name);
std::string attr_string(const Location& loc, const std::string& name);
std::int64_t attr_int(const Location& loc, const std::string& name);
double attr_double(const Location& loc, const std::string& name);

// The format of a graspflow file (or group): attributes `schema` (the name) and
// `schema_version`. Every format declares one Schema; writers stamp it, readers require it.
struct Schema {
  const char* name;      // "graspflow.shard"
  std::int64_t version;  // the one this build reads and writes
  const char* what;      // for messages: "shard", "observation", "grasp file"
};
void stamp_schema(const Location& loc, const Schema& schema);
// Whether `loc` says it is of `schema`'s format (any version).
bool has_schema(const Location& loc, const Schema& schema);
// Empty if `loc` is of `schema`'s format and version, else the problem: "not a graspflow shard
// (attribute 'schema' is not 'graspflow.shard')" or "shard schema version 2 is not the
// supported version 1".
std::string schema_problem(const Location& loc, const Schema& schema);
// Throws Error naming the file with schema_problem().
void require_schema(const Location& loc, const Schema& schema);

// Every dataset below `loc` (recursing into groups), as paths relative to it, sorted.
std::vector<std::string> dataset_paths(const Location& loc);
// Reads every element of a dataset through its filters, so fletcher32 checksums catch flipped
// bytes; throws Error naming the file and dataset on any failure. Returns the dims.
std::vector<hsize_t> read_through(const Location& loc, const std::string& name);

// Content digests: what a reader of the file sees, hashed (FNV-1a, core/hash.h) so a changed
// byte anywhere is found, including where HDF5 keeps no checksum (variable-length strings live
// in a heap fletcher32 does not cover; attributes; the names of datasets). One digest per
// dataset (key: its path; its element type, shape and every value, strings included) and one
// per attribute of every group and dataset (key: "PATH@NAME", "@NAME" on `loc` itself), except
// the attribute kDigestsAttribute of `loc`, which stores them (one "KEY<TAB>DIGEST" line each).
// Computing them reads every value through its filters, so a checksum failure throws, naming
// the dataset.
inline constexpr const char* kDigestsAttribute = "content_digests";
std::map<std::string, std::string> content_digests(const Location& loc);
// Stores content_digests(loc) in `loc`'s attribute kDigestsAttribute (set it after the rest).
void set_content_digests(const Location& loc);
bool has_content_digests(const Location& loc);
// Empty if everything below `loc` matches its stored digests, else the first difference (one
// line: a changed, missing or unexpected dataset or attribute). Without stored digests: says so.
std::string digest_problem(const Location& loc);

// One part of a dataset concatenated along its first dimension.
struct ConcatSource {
  std::filesystem::path file;  // opened to read it
  std::string link;            // the file name a virtual dataset records (relative: to its file)
  std::string dataset;
  std::vector<hsize_t> dims;
};
// Creates dataset `name` in `loc` as the concatenation of `sources` along the first dimension,
// with the element type of the first source. Virtual: an HDF5 virtual dataset mapping each
// source (no data copied). Copy: the data are read and written, with the first source's
// creation properties (chunks, filters, checksums), one source in memory at a time.
void write_concat(const Location& loc, const std::string& name,
                  const std::vector<ConcatSource>& sources, bool virtual_dataset);
// Copies object `name` (group or dataset, recursively) from `src` to `dst`.
void copy_object(const Location& src, const std::string& name, const Location& dst);
// Whether a dataset is virtual.
bool is_virtual(const Location& loc, const std::string& name);

// Silences HDF5's own error printing (errors are rethrown as Error). Called by File.
void silence_hdf5_errors();

}  // namespace graspflow::h5
