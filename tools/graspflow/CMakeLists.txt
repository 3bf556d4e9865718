add_executable(graspflow main.cc cmd_bench.cc cmd_perf.cc cmd_perf_render.cc cmd_compare.cc
                         cmd_config.cc cmd_export.cc cmd_label.cc cmd_objects.cc cmd_observe.cc
                         cmd_refine.cc cmd_render.cc cmd_sample.cc cmd_slurm.cc cmd_train.cc
                         cmd_schema.cc cmd_verify.cc object_source.cc)
target_link_libraries(graspflow PRIVATE graspflow_sim graspflow_render graspflow_bench
                                        graspflow_refine graspflow_learn CLI11::CLI11 spdlog::spdlog fmt::fmt
                                        nlohmann_json::nlohmann_json)
graspflow_target_settings(graspflow)
# evaluate stability --out runs the source tree's reliability-diagram script.
target_compile_definitions(graspflow
  PRIVATE GRASPFLOW_CALIBRATION_SCRIPT="${PROJECT_SOURCE_DIR}/tools/calibration_plot.py")
