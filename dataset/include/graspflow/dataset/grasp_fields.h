// The per-grasp fields of a labeled grasp (sim::GraspRecord, sim/grasp_record.h), declared once in
// grasp_fields.cc: name, type, shape, unit, meaning, how the value is got from (and stored into)
// a record, and every place a graspflow file stores it, under the name and type it has there:
//   kShard             a shard's columns (shard.h; `graspflow schema shard`), in table order
//   kAcronymGrasps     grasps/<name> of an ACRONYM export (the poses)
//   kAcronymQualities  grasps/qualities/<group>/<name>: ACRONYM's quality datasets, as
//                      `export --acronym` writes them (group flex) and `label --acronym` adds
//                      them (group mujoco)
//   kRelabelOwn        graspflow/qualities/mujoco/<name> of a relabel output (acronym_relabel.h)
//   kTrace             a trial trace's root attributes (trial_trace.h)
// The shard, the ACRONYM export, the relabel output and the trace take every per-grasp name,
// type and value from here: a field added, renamed or retyped here is so in every format.
//
// A field whose values are codes of an enum (source, outcome) lists the enum's names (its
// EnumNames table, core/enum_names.h), and a file stores them, joined by ",", in the field's
// names_attribute beside the codes; a trace stores the value's name (dtype "str") as well as
// its code.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/sim/grasp_record.h"

namespace graspflow::dataset {

enum class FieldGroup { kShard, kAcronymGrasps, kAcronymQualities, kRelabelOwn, kTrace };
// "shard", "acronym grasps", ... (for messages).
const char* field_group_name(FieldGroup group);

// Where a field is stored: a dataset of N rows (the field's row dims after N) or, in kTrace, an
// attribute of the field's row dims (a scalar, or 4x4 for a pose).
struct FieldPlace {
  FieldGroup group;
  std::string name;   // the dataset or attribute
  std::string dtype;  // numpy's name: float64, int64, int32, int8; "str": the code's name
};

struct GraspField {
  std::string name;               // graspflow's name: the shard's column
  std::string dtype;              // numpy's name of the element type: float64, int64, int32, int8
  std::string shape;              // "(N,)" or "(N,4,4)"
  std::vector<hsize_t> row_dims;  // the dims after N: {} or {4, 4}
  std::string unit;               // "m", "rad", "s", or "" (none)
  std::string meaning;            // one line
  // Written from this label protocol on: a shard of an older protocol lacks the column, and
  // read, verify and merge pass over it there (its values read as the record's defaults).
  int since_protocol = 1;
  // An enum's names, value_names[code] (empty for a field that is not a code), and the
  // attribute storing them joined by "," beside the codes.
  std::vector<std::string> value_names;
  std::string names_attribute;
  std::vector<FieldPlace> places;  // in the order of FieldGroup, one per place

  std::vector<hsize_t> dims(hsize_t n) const;  // {n, row dims...}
  bool in(FieldGroup group) const;
  // Its places in `group` (a trace stores an enum's name and code: two).
  std::vector<FieldPlace> places_in(FieldGroup group) const;
  // Its one dataset's name in `group` (throws if it has none there).
  const std::string& name_in(FieldGroup group) const;
  std::string value_names_joined() const;  // "held,dropped,collision,empty,sim_unstable"
};

// Every field, in table order (a shard's column order).
const std::vector<GraspField>& grasp_fields();
// The fields stored in `group`, in table order.
std::vector<GraspField> grasp_fields_in(FieldGroup group);
// The field named `name` (graspflow's name); throws naming it if there is none.
const GraspField& grasp_field(const std::string& name);

// Writes the datasets of the fields placed in `group` (not kTrace) for `records`, in table
// order, at `loc`.
void write_grasp_fields(const h5::Location& loc, FieldGroup group,
                        std::span<const sim::GraspRecord> records, const h5::WriteOptions& options);
// Sets the names attribute of each enum field placed in `group` on `loc`.
void write_value_names(const h5::Location& loc, FieldGroup group);
// Reads a shard's columns of label protocol `label_protocol` (the others keep the record's
// defaults); the first column gives the row count, which the others must have; a code outside
// its enum's names is an error naming the dataset and the row.
std::vector<sim::GraspRecord> read_shard_fields(const h5::Location& root, int label_protocol);
// Sets the trace attributes (kTrace) of `record` on `loc`.
void write_trace_fields(const h5::Location& loc, const sim::GraspRecord& record);

}  // namespace graspflow::dataset
