# graspflow_test(NAME SOURCES ... LIBS ... [USES_TOOL]): a gtest executable registered with
# ctest. Every test knows the source tree (GRASPFLOW_SOURCE_DIR); USES_TOOL also gives it the
# graspflow binary (GRASPFLOW_BIN) and builds that first.
function(graspflow_test name)
  cmake_parse_arguments(ARG "USES_TOOL" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(ARG_USES_TOOL)
    target_compile_definitions(${name} PRIVATE GRASPFLOW_BIN="$<TARGET_FILE:graspflow>")
    add_dependencies(${name} graspflow)
  endif()
  graspflow_target_settings(${name})
  gtest_discover_tests(${name})
endfunction()

graspflow_test(core_tests SOURCES core_config_test.cc core_child_process_test.cc core_resumable_job_test.cc
               test_support_test.cc
               LIBS graspflow_h5)
graspflow_test(sim_hand_tests SOURCES sim_hand_test.cc LIBS graspflow_sim)
graspflow_test(sim_shake_tests SOURCES sim_shake_test.cc LIBS graspflow_sim)
graspflow_test(sim_physics_tests SOURCES sim_physics_test.cc LIBS graspflow_sim)
# The objects tests link graspflow_objects alone: objects need no physics.
graspflow_test(objects_tests SOURCES objects_test.cc LIBS graspflow_objects assimp::assimp
               USES_TOOL)
graspflow_test(objects_mesh_collection_tests SOURCES objects_mesh_collection_test.cc
               LIBS graspflow_objects nlohmann_json::nlohmann_json USES_TOOL)
# The alpha wrap (repair: wrap) on raw meshes and assimp-testmodels' failing files.
graspflow_test(objects_wrap_tests SOURCES objects_wrap_test.cc LIBS graspflow_objects USES_TOOL)
# The decomposition checked for grasping: mesh to parts, thin parts (cup, rod, plate).
graspflow_test(objects_grasp_check_tests SOURCES objects_grasp_check_test.cc LIBS graspflow_objects)
# Labeling: the labeler (sim/) and the shards and folders it fills (dataset/).
graspflow_test(sim_label_tests SOURCES sim_label_test.cc
               LIBS graspflow_dataset nlohmann_json::nlohmann_json)
graspflow_test(cli_label_tests SOURCES cli_label_test.cc
               LIBS graspflow_dataset nlohmann_json::nlohmann_json USES_TOOL)
graspflow_test(dataset_compare_tests SOURCES dataset_compare_test.cc
               LIBS graspflow_dataset nlohmann_json::nlohmann_json USES_TOOL)
graspflow_test(dataset_acronym_relabel_tests SOURCES dataset_acronym_relabel_test.cc
               LIBS graspflow_dataset nlohmann_json::nlohmann_json USES_TOOL)
graspflow_test(dataset_shard_tools_tests SOURCES dataset_shard_tools_test.cc
               LIBS graspflow_dataset nlohmann_json::nlohmann_json)
# The per-grasp field table against every writer's files, and the enum name tables.
graspflow_test(dataset_grasp_fields_tests SOURCES dataset_grasp_fields_test.cc
               LIBS graspflow_dataset graspflow_refine USES_TOOL)
graspflow_test(render_tests SOURCES render_test.cc LIBS graspflow_render USES_TOOL)
graspflow_test(dataset_trace_tests SOURCES dataset_trace_test.cc LIBS graspflow_render USES_TOOL)
graspflow_test(render_object_sheet_tests SOURCES render_object_sheet_test.cc LIBS graspflow_render
               USES_TOOL)
graspflow_test(bench_sampler_tests SOURCES bench_sampler_test.cc LIBS graspflow_bench)
graspflow_test(bench_report_tests SOURCES bench_report_test.cc bench_coverage_test.cc
               LIBS graspflow_bench nlohmann_json::nlohmann_json)
graspflow_test(refine_tests SOURCES refine_panda_test.cc refine_test.cc refine_cli_test.cc
               LIBS graspflow_refine USES_TOOL)

# Crash safety and scale-out: shell tests driving the graspflow tool.
add_test(NAME fault_inject_kill_resume
         COMMAND ${PROJECT_SOURCE_DIR}/tools/fault-inject --points 5 --graspflow $<TARGET_FILE:graspflow>)
add_test(NAME disk_full_resume
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/disk_full_test.sh $<TARGET_FILE:graspflow>)
add_test(NAME library_output
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/library_output_test.sh ${PROJECT_SOURCE_DIR})
add_test(NAME objects_atomic_set
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/objects_atomic_test.sh $<TARGET_FILE:graspflow>)
add_test(NAME slurm_end_to_end
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_e2e_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:graspflow>)
# The real-mesh workflow (assimp-testmodels): import, label, export, compare, train, bench.
add_test(NAME real_mesh_workflow
         COMMAND ${PROJECT_SOURCE_DIR}/tools/real-mesh-workflow --quick
                 --out ${CMAKE_CURRENT_BINARY_DIR}/real-mesh-workflow
                 --graspflow $<TARGET_FILE:graspflow>)
set_tests_properties(fault_inject_kill_resume disk_full_resume objects_atomic_set slurm_end_to_end
                     real_mesh_workflow PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)

graspflow_test(learn_tests SOURCES learn_test.cc learn_sample_store_test.cc LIBS graspflow_learn nlohmann_json::nlohmann_json
               USES_TOOL)
graspflow_test(bench_smoke_tests SOURCES bench_smoke_test.cc
               LIBS graspflow_bench nlohmann_json::nlohmann_json fmt::fmt
               USES_TOOL)
# PyTorch both ways (tests/torch_roundtrip.py and tools/torch_models.py with Debian's
# /usr/bin/python3 and python3-torch).
graspflow_test(torch_interop_tests SOURCES torch_interop_test.cc LIBS graspflow_learn USES_TOOL)
# graspflow neither links nor loads LibTorch; the learning commands hand over to graspflow-learn.
graspflow_test(cli_startup_tests SOURCES cli_startup_test.cc LIBS graspflow_grasp_io USES_TOOL)

# Same seed, same data: a seeded recipe of every command that writes data against
# tests/golden/output_digests.json, byte digests for the deterministic outputs and behaviour
# within a measured tolerance for the learned ones, whose last bits follow the CPU's BLAS kernels
# (tools/output-identity --update records a deliberate change); and the comparison's own checks.
add_test(NAME output_identity
         COMMAND ${PROJECT_SOURCE_DIR}/tools/output-identity --graspflow $<TARGET_FILE:graspflow>)
set_tests_properties(output_identity PROPERTIES TIMEOUT 300)
add_test(NAME output_identity_comparison
         COMMAND ${PROJECT_SOURCE_DIR}/tools/output-identity --self-test)

# Every `graspflow ...` command line shown in README.md and docs/*.md parses: its subcommands and
# options exist (read from each subcommand's --help); and the check's own test, which feeds it a
# fake page of good and bad lines and expects exactly the bad ones, named by file and line.
add_test(NAME docs_command_lines
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_command_lines.py
                 --graspflow $<TARGET_FILE:graspflow> --root ${PROJECT_SOURCE_DIR})
add_test(NAME docs_command_lines_self_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_command_lines.py
                 --graspflow $<TARGET_FILE:graspflow> --self-test)
