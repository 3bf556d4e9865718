# The graspflow command line, built twice (learn_commands.h): graspflow, without LibTorch, and
# graspflow-learn, with it, for the commands that run learned models. Loading LibTorch costs
# most of a second at every start; graspflow starts without it and hands those commands over.

# Every command's options and the bodies that need no LibTorch, compiled once for both.
add_library(graspflow_commands OBJECT
  main.cc option_checks.cc cmd_bench.cc cmd_perf.cc cmd_perf_render.cc cmd_compare.cc
  cmd_config.cc cmd_export.cc cmd_label.cc cmd_objects.cc cmd_observe.cc cmd_refine.cc
  cmd_render.cc cmd_sample.cc cmd_slurm.cc cmd_train.cc cmd_schema.cc cmd_verify.cc
  object_source.cc)
# graspflow_learn_headers: learn's configs for `graspflow config` and the learning commands'
# options, without learn's code.
target_link_libraries(graspflow_commands PUBLIC graspflow_dataset graspflow_render graspflow_bench_base
                                                graspflow_refine graspflow_learn_headers CLI11::CLI11
                                                spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
graspflow_target_settings(graspflow_commands)

# graspflow-learn: the same commands, running learned models in-process.
add_executable(graspflow-learn learn_process.cc learn_train.cc learn_bench.cc learn_models.cc)
target_link_libraries(graspflow-learn PRIVATE graspflow_commands graspflow_bench graspflow_learn)
graspflow_target_settings(graspflow-learn)
# evaluate stability --out runs the source tree's reliability-diagram script.
target_compile_definitions(graspflow-learn
  PRIVATE GRASPFLOW_CALIBRATION_SCRIPT="${PROJECT_SOURCE_DIR}/tools/calibration_plot.py")

# graspflow: every command; the learning ones hand over to graspflow-learn in the same folder,
# so building graspflow builds both.
add_executable(graspflow handover.cc)
target_link_libraries(graspflow PRIVATE graspflow_commands)
graspflow_target_settings(graspflow)
target_compile_definitions(graspflow
  PRIVATE GRASPFLOW_LEARN_EXECUTABLE="$<TARGET_FILE_NAME:graspflow-learn>")
add_dependencies(graspflow graspflow-learn)
# The point of the split: fail the configure if graspflow comes to link learn or LibTorch
# (tests/cli_startup_test.cc checks the built binary and what it loads).
graspflow_forbid_links(graspflow TARGETS graspflow_learn torch torch_library torch_cpu c10
                                 FILES "^lib(torch|c10)")
