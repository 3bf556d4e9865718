# graspflow_bench_base: grasp samplers, grasp files, coverage, statistics and reports; no
# learned model, so `graspflow sample` and the other commands link it without LibTorch.
graspflow_library(graspflow_bench_base
  SOURCES src/antipodal_sampler.cc src/coverage.cc src/grasp_file.cc src/stats.cc src/report.cc
  PUBLIC_DEPS graspflow_sim graspflow_grasp_io TBB::tbb
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
# write_plots() runs the source tree's plot script unless GRASPFLOW_PLOT_SCRIPT overrides it.
target_compile_definitions(graspflow_bench_base
  PRIVATE GRASPFLOW_PLOT_SCRIPT_DEFAULT="${PROJECT_SOURCE_DIR}/tools/bench_plots.py")

# graspflow_bench: the refinement benchmark (benchmark.h), which runs the learned models.
graspflow_library(graspflow_bench
  SOURCES src/benchmark.cc
  PUBLIC_DEPS graspflow_bench_base graspflow_learn
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
