#include "graspflow/dataset/grasp_fields.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <type_traits>
#include <variant>

#include "graspflow/core/enum_names.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/shard.h"
#include "graspflow/objects/grasp_io.h"

namespace graspflow::dataset {

using sim::CandidateSource;
using sim::GraspRecord;
using sim::kCandidateSourceNames;
using sim::kOutcomeNames;
using sim::Outcome;
namespace {

// A field's accessors: the value of a record and, where it is not derived from others, how a
// read value is stored.
template <class T>
struct Access {
  T (*get)(const GraspRecord&);
  void (*set)(GraspRecord&, T);  // null: derived (label = outcome is held)
};
using AnyAccess = std::variant<Access<Pose>, Access<std::int32_t>, Access<std::int64_t>,
                               Access<std::int8_t>, Access<double>>;

// numpy's name of an element type (a pose is stored as 4x4 float64).
template <class T>
constexpr const char* dtype_name() {
  if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Pose>)
    return "float64";
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return "int64";
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return "int32";
  else
    return "int8";
}

struct Decl {
  GraspField info;
  AnyAccess access;
};

// A place of a field as the table writes it: name and dtype default to the field's.
struct Place {
  FieldGroup group;
  const char* name = nullptr;
  const char* dtype = nullptr;
};

template <class T>
Decl field(const char* name, const char* unit, std::string meaning, Access<T> access,
           std::initializer_list<Place> places, int since_protocol = 1) {
  constexpr bool pose = std::is_same_v<T, Pose>;
  Decl d{{}, access};
  d.info.name = name;
  d.info.dtype = dtype_name<T>();
  d.info.shape = pose ? "(N,4,4)" : "(N,)";
  if (pose) d.info.row_dims = {4, 4};
  d.info.unit = unit;
  d.info.meaning = std::move(meaning);
  d.info.since_protocol = since_protocol;
  for (const Place& p : places)
    d.info.places.push_back({p.group, p.name ? p.name : name, p.dtype ? p.dtype : d.info.dtype});
  return d;
}

// A field of an enum's codes: its names and the attribute holding them; the meaning lists them
// ("0 held, 1 dropped, ... (attribute outcome_names)").
template <class E, std::size_t N>
Decl coded(Decl d, const EnumNames<E, N>& names, const char* names_attribute) {
  static_assert(N > 0);
  std::string meaning;
  for (const auto& [value, value_name] : names.entries()) {
    d.info.value_names.push_back(value_name);
    meaning +=
        fmt::format("{}{} {}", meaning.empty() ? "" : ", ", static_cast<int>(value), value_name);
  }
  d.info.names_attribute = names_attribute;
  d.info.meaning = meaning + fmt::format(" (attribute {})", names_attribute);
  return d;
}

using G = FieldGroup;

// The table: every per-grasp field, in a shard's column order.
std::vector<Decl> declare() {
  return {
      field<Pose>(
          "transforms", "m", "X_OG, the grasp frame G in the object frame O, row-major",
          {[](const GraspRecord& r) { return r.X_OG; }, [](GraspRecord& r, Pose X) { r.X_OG = X; }},
          {{G::kShard}, {G::kAcronymGrasps}, {G::kTrace, "X_OG"}}),
      field<std::int32_t>("object_index", "", "row of objects/*",
                          {[](const GraspRecord& r) { return r.object_index; },
                           [](GraspRecord& r, std::int32_t v) { r.object_index = v; }},
                          {{G::kShard}}),
      field<std::int64_t>("grasp_index", "", "candidate index within its object",
                          {[](const GraspRecord& r) { return r.grasp_index; },
                           [](GraspRecord& r, std::int64_t v) { r.grasp_index = v; }},
                          {{G::kShard}, {G::kTrace}}),
      coded(field<std::int8_t>(
                "source", "", "",
                {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.source); },
                 [](GraspRecord& r, std::int8_t v) { r.source = static_cast<CandidateSource>(v); }},
                {{G::kShard}}),
            kCandidateSourceNames, "source_names"),
      // ACRONYM's success label (int64 there).
      field<std::int8_t>(
          "label", "", "1 = held",
          {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.result.held()); }, nullptr},
          {{G::kShard}, {G::kAcronymQualities, "object_in_gripper", "int64"}}),
      // graspflow's addition to ACRONYM's qualities, not a shard column (the shard has the
      // counts): the share of replicas held beside the label (robust labels; 0 or 1 with one).
      field<double>("success_fraction", "", "replica_successes / replica_trials (0 without)",
                    {[](const GraspRecord& r) { return replica_success_fraction(r); }, nullptr},
                    {{G::kAcronymQualities}}),
      coded(field<std::int8_t>(
                "outcome", "", "",
                {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.result.outcome); },
                 [](GraspRecord& r, std::int8_t v) { r.result.outcome = static_cast<Outcome>(v); }},
                {{G::kShard},
                 {G::kRelabelOwn},
                 {G::kTrace, "outcome", "str"},
                 {G::kTrace, "outcome_code", "int64"}}),
            kOutcomeNames, "outcome_names"),
      field<double>("object_motion_during_closing_linear", "m",
                    "mesh origin's motion while the fingers close (ACRONYM's)",
                    {[](const GraspRecord& r) { return r.result.closing_linear_m; },
                     [](GraspRecord& r, double v) { r.result.closing_linear_m = v; }},
                    {{G::kShard}, {G::kAcronymQualities}, {G::kTrace}}),
      field<double>("object_motion_during_closing_angular", "rad",
                    "object rotation while the fingers close",
                    {[](const GraspRecord& r) { return r.result.closing_angular_rad; },
                     [](GraspRecord& r, double v) { r.result.closing_angular_rad = v; }},
                    {{G::kShard}, {G::kAcronymQualities}, {G::kTrace}}),
      field<double>("object_motion_during_shaking_linear", "m",
                    "mesh origin's motion in the hand while shaking (ACRONYM's)",
                    {[](const GraspRecord& r) { return r.result.shaking_linear_m; },
                     [](GraspRecord& r, double v) { r.result.shaking_linear_m = v; }},
                    {{G::kShard}, {G::kAcronymQualities}, {G::kTrace}}),
      field<double>("object_motion_during_shaking_angular", "rad",
                    "object rotation in the hand while shaking",
                    {[](const GraspRecord& r) { return r.result.shaking_angular_rad; },
                     [](GraspRecord& r, double v) { r.result.shaking_angular_rad = v; }},
                    {{G::kShard}, {G::kAcronymQualities}, {G::kTrace}}),
      field<double>("object_com_motion_during_closing", "m",
                    "centre of mass motion while the fingers close",
                    {[](const GraspRecord& r) { return r.result.closing_com_m; },
                     [](GraspRecord& r, double v) { r.result.closing_com_m = v; }},
                    {{G::kShard}, {G::kRelabelOwn}}, 2),
      field<double>("object_com_motion_during_shaking", "m",
                    "centre of mass motion in the hand while shaking",
                    {[](const GraspRecord& r) { return r.result.shaking_com_m; },
                     [](GraspRecord& r, double v) { r.result.shaking_com_m = v; }},
                    {{G::kShard}, {G::kRelabelOwn}}, 2),
      field<double>("final_width", "m", "finger opening at the end",
                    {[](const GraspRecord& r) { return r.result.final_width_m; },
                     [](GraspRecord& r, double v) { r.result.final_width_m = v; }},
                    {{G::kShard}, {G::kRelabelOwn}, {G::kTrace}}),
      field<double>("sim_time", "s", "simulated time of the trial",
                    {[](const GraspRecord& r) { return r.result.sim_time_s; },
                     [](GraspRecord& r, double v) { r.result.sim_time_s = v; }},
                    {{G::kShard}}),
      field<std::int32_t>(
          "replica_successes", "",
          "replicas held (config robust: perturbed copies of the grasp, replica 0 the nominal one)",
          {[](const GraspRecord& r) { return r.replica_successes; },
           [](GraspRecord& r, std::int32_t v) { r.replica_successes = v; }},
          {{G::kShard}, {G::kRelabelOwn}}, 2),
      field<std::int32_t>(
          "replica_trials", "",
          "replicas run (0: the nominal pose is in collision or empty; fewer than robust.replicas "
          "once the label was decided)",
          {[](const GraspRecord& r) { return r.replica_trials; },
           [](GraspRecord& r, std::int32_t v) { r.replica_trials = v; }},
          {{G::kShard}, {G::kRelabelOwn}}, 2),
  };
}

// The table, checked once: unique names per group, types each format can store.
const std::vector<Decl>& decls() {
  static const std::vector<Decl> table = [] {
    std::vector<Decl> t = declare();
    std::set<std::pair<int, std::string>> seen;
    std::set<std::string> names;
    for (const Decl& d : t) {
      const GraspField& f = d.info;
      if (!names.insert(f.name).second) fail("grasp fields", "'{}' is declared twice", f.name);
      const bool pose = std::holds_alternative<Access<Pose>>(d.access);
      for (const FieldPlace& p : f.places) {
        if (!seen.insert({static_cast<int>(p.group), p.name}).second)
          fail("grasp fields", "'{}' is stored twice in {}", p.name, field_group_name(p.group));
        const bool ok =
            pose ? p.dtype == "float64"
            : p.dtype == "str"
                ? p.group == FieldGroup::kTrace && !f.value_names.empty()
                : (p.dtype == "float64" || p.dtype == "int64" ||
                   (p.group != FieldGroup::kTrace && (p.dtype == "int32" || p.dtype == "int8")));
        if (!ok)
          fail("grasp fields", "'{}' cannot be stored as {} in {}", f.name, p.dtype,
               field_group_name(p.group));
      }
    }
    return t;
  }();
  return table;
}

// Calls f(std::type_identity<U>{}) for the element type U named `dtype`.
template <class F>
void with_dtype(const std::string& dtype, F&& f) {
  if (dtype == "float64")
    f(std::type_identity<double>{});
  else if (dtype == "int64")
    f(std::type_identity<std::int64_t>{});
  else if (dtype == "int32")
    f(std::type_identity<std::int32_t>{});
  else if (dtype == "int8")
    f(std::type_identity<std::int8_t>{});
  else
    fail("grasp fields", "no element type '{}'", dtype);
}

// A small numeric array attribute (h5.h has scalars only): a pose, row-major.
void set_pose_attr(const h5::Location& loc, const std::string& name, const Pose& X) {
  const hsize_t dims[2] = {4, 4};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const hid_t attr =
      H5Acreate2(loc.id, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  double values[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) values[4 * r + c] = X.matrix()(r, c);
  const herr_t status = attr < 0 ? -1 : H5Awrite(attr, H5T_NATIVE_DOUBLE, values);
  if (attr >= 0) H5Aclose(attr);
  H5Sclose(space);
  if (status < 0) fail(loc.file, "cannot write attribute {}", name);
}

// value_names[code], or kUnknownName for a code outside them.
std::string value_name(const GraspField& f, std::int64_t code) {
  return code >= 0 && code < static_cast<std::int64_t>(f.value_names.size())
             ? f.value_names[static_cast<std::size_t>(code)]
             : kUnknownName;
}

}  // namespace

const char* field_group_name(FieldGroup group) {
  static constexpr auto kNames = enum_names<FieldGroup>({
      {FieldGroup::kShard, "shard"},
      {FieldGroup::kAcronymGrasps, "acronym grasps"},
      {FieldGroup::kAcronymQualities, "acronym qualities"},
      {FieldGroup::kRelabelOwn, "relabel own group"},
      {FieldGroup::kTrace, "trace"},
  });
  static_assert(kNames.unique());
  return kNames.name(group);
}

std::vector<hsize_t> GraspField::dims(hsize_t n) const {
  std::vector<hsize_t> all = {n};
  all.insert(all.end(), row_dims.begin(), row_dims.end());
  return all;
}

bool GraspField::in(FieldGroup group) const {
  return std::any_of(places.begin(), places.end(),
                     [&](const FieldPlace& p) { return p.group == group; });
}

std::vector<FieldPlace> GraspField::places_in(FieldGroup group) const {
  std::vector<FieldPlace> out;
  for (const FieldPlace& p : places)
    if (p.group == group) out.push_back(p);
  return out;
}

const std::string& GraspField::name_in(FieldGroup group) const {
  for (const FieldPlace& p : places)
    if (p.group == group) return p.name;
  fail("grasp fields", "'{}' is not stored in {}", name, field_group_name(group));
}

std::string GraspField::value_names_joined() const {
  std::string out;
  for (const std::string& n : value_names) out += (out.empty() ? "" : ",") + n;
  return out;
}

const std::vector<GraspField>& grasp_fields() {
  static const std::vector<GraspField> infos = [] {
    std::vector<GraspField> out;
    for (const Decl& d : decls()) out.push_back(d.info);
    return out;
  }();
  return infos;
}

std::vector<GraspField> grasp_fields_in(FieldGroup group) {
  std::vector<GraspField> out;
  for (const GraspField& f : grasp_fields())
    if (f.in(group)) out.push_back(f);
  return out;
}

const GraspField& grasp_field(const std::string& name) {
  for (const GraspField& f : grasp_fields())
    if (f.name == name) return f;
  fail("grasp fields", "no field '{}'", name);
}

void write_grasp_fields(const h5::Location& loc, FieldGroup group,
                        std::span<const GraspRecord> records, const h5::WriteOptions& options) {
  if (group == FieldGroup::kTrace) fail("grasp fields", "a trace stores attributes, not rows");
  for (const Decl& d : decls())
    for (const FieldPlace& place : d.info.places_in(group))
      std::visit(
          [&]<class T>(const Access<T>& access) {
            if constexpr (std::is_same_v<T, Pose>) {
              std::vector<Pose> values;
              values.reserve(records.size());
              for (const GraspRecord& r : records) values.push_back(access.get(r));
              objects::write_grasp_poses(loc, values, place.name);
            } else {
              with_dtype(place.dtype, [&]<class U>(std::type_identity<U>) {
                std::vector<U> values;
                values.reserve(records.size());
                for (const GraspRecord& r : records)
                  values.push_back(static_cast<U>(access.get(r)));
                h5::write<U>(loc, place.name, values, {records.size()}, options);
              });
            }
          },
          d.access);
}

void write_value_names(const h5::Location& loc, FieldGroup group) {
  for (const GraspField& f : grasp_fields())
    if (f.in(group) && !f.names_attribute.empty())
      h5::set_attr(loc, f.names_attribute, f.value_names_joined());
}

std::vector<GraspRecord> read_shard_fields(const h5::Location& root, int label_protocol) {
  std::vector<GraspRecord> records;
  std::string first;  // the column that gave the row count
  for (const Decl& d : decls()) {
    const GraspField& f = d.info;
    if (!f.in(FieldGroup::kShard) || f.since_protocol > label_protocol) continue;
    const std::string& name = f.name_in(FieldGroup::kShard);
    std::visit(
        [&]<class T>(const Access<T>& access) {
          if (!access.set) return;
          std::vector<T> values;
          if constexpr (std::is_same_v<T, Pose>)
            values = objects::read_grasp_poses(root, name);
          else
            values = h5::read<T>(root, name);
          if (first.empty()) {
            first = name;
            records.resize(values.size());
          }
          if (values.size() != records.size())
            fail(root.file, "dataset '{}' has {} rows, {} has {}", name, values.size(), first,
                 records.size());
          for (std::size_t i = 0; i < values.size(); ++i) {
            if constexpr (std::is_integral_v<T>)
              if (!f.value_names.empty() &&
                  (values[i] < 0 || static_cast<std::size_t>(values[i]) >= f.value_names.size()))
                fail(root.file, "dataset '{}' row {}: invalid value {}", name, i,
                     static_cast<std::int64_t>(values[i]));
            access.set(records[i], values[i]);
          }
        },
        d.access);
  }
  return records;
}

void write_trace_fields(const h5::Location& loc, const GraspRecord& record) {
  for (const Decl& d : decls())
    for (const FieldPlace& place : d.info.places_in(FieldGroup::kTrace))
      std::visit(
          [&]<class T>(const Access<T>& access) {
            const T value = access.get(record);
            if constexpr (std::is_same_v<T, Pose>)
              set_pose_attr(loc, place.name, value);
            else if (place.dtype == "str")
              h5::set_attr(loc, place.name, value_name(d.info, static_cast<std::int64_t>(value)));
            else if (place.dtype == "int64")
              h5::set_attr(loc, place.name, static_cast<std::int64_t>(value));
            else
              h5::set_attr(loc, place.name, static_cast<double>(value));
          },
          d.access);
}

}  // namespace graspflow::dataset
