# Files of labeled data: the per-grasp field table and its HDF5 writers (grasp_fields.h), shards
# (shard.h), dataset folders (dataset.h), verify and merge (shard_tools.h), the ACRONYM export and
# relabeling, label comparison, trial traces, and the label protocol of every labeled output
# (provenance.h). It stores what sim/ computes (sim::GraspRecord, sim::LabelConfig); sim/ never
# includes it.
graspflow_library(graspflow_dataset
  SOURCES src/acronym.cc src/acronym_relabel.cc src/dataset.cc src/grasp_fields.cc
          src/label_compare.cc src/provenance.cc src/shard.cc src/shard_tools.cc
          src/trial_trace.cc
  PUBLIC_DEPS graspflow_sim graspflow_grasp_io graspflow_h5
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
