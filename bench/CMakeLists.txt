# graspflow_bench: grasp samplers and benchmarks of refinement.
graspflow_library(graspflow_bench
  SOURCES src/antipodal_sampler.cc src/coverage.cc src/grasp_file.cc src/stats.cc src/report.cc
          src/benchmark.cc
  PUBLIC_DEPS graspflow_sim graspflow_learn graspflow_render TBB::tbb
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
# write_plots() runs the source tree's plot script unless GRASPFLOW_PLOT_SCRIPT overrides it.
target_compile_definitions(graspflow_bench
  PRIVATE GRASPFLOW_PLOT_SCRIPT_DEFAULT="${PROJECT_SOURCE_DIR}/tools/bench_plots.py")
