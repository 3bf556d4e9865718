add_executable(core_tests core_config_test.cc)
target_link_libraries(core_tests PRIVATE graspflow_core GTest::gtest_main)
graspflow_target_settings(core_tests)
gtest_discover_tests(core_tests)

add_executable(sim_hand_tests sim_hand_test.cc)
target_link_libraries(sim_hand_tests PRIVATE graspflow_sim GTest::gtest_main)
graspflow_target_settings(sim_hand_tests)
gtest_discover_tests(sim_hand_tests)

add_executable(sim_shake_tests sim_shake_test.cc)
target_link_libraries(sim_shake_tests PRIVATE graspflow_sim GTest::gtest_main)
graspflow_target_settings(sim_shake_tests)
gtest_discover_tests(sim_shake_tests)

add_executable(sim_objects_tests sim_objects_test.cc)
target_link_libraries(sim_objects_tests PRIVATE graspflow_sim assimp::assimp GTest::gtest_main)
target_compile_definitions(sim_objects_tests PRIVATE
  GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GRASPFLOW_BIN="$<TARGET_FILE:graspflow>")
add_dependencies(sim_objects_tests graspflow)
graspflow_target_settings(sim_objects_tests)
gtest_discover_tests(sim_objects_tests)

add_executable(sim_label_tests sim_label_test.cc)
target_link_libraries(sim_label_tests PRIVATE graspflow_sim nlohmann_json::nlohmann_json
                                              GTest::gtest_main)
target_compile_definitions(sim_label_tests PRIVATE GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
graspflow_target_settings(sim_label_tests)
gtest_discover_tests(sim_label_tests)

add_executable(cli_label_tests cli_label_test.cc)
target_link_libraries(cli_label_tests PRIVATE graspflow_sim GTest::gtest_main)
target_compile_definitions(cli_label_tests PRIVATE GRASPFLOW_BIN="$<TARGET_FILE:graspflow>")
add_dependencies(cli_label_tests graspflow)
graspflow_target_settings(cli_label_tests)
gtest_discover_tests(cli_label_tests)

add_executable(refine_tests refine_panda_test.cc refine_test.cc refine_cli_test.cc)
target_link_libraries(refine_tests PRIVATE graspflow_refine GTest::gtest_main)
target_compile_definitions(refine_tests PRIVATE
  GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GRASPFLOW_BIN="$<TARGET_FILE:graspflow>")
add_dependencies(refine_tests graspflow)
graspflow_target_settings(refine_tests)
gtest_discover_tests(refine_tests)

add_executable(sim_shard_tools_tests sim_shard_tools_test.cc)
target_link_libraries(sim_shard_tools_tests PRIVATE graspflow_sim nlohmann_json::nlohmann_json
                                                    GTest::gtest_main)
target_compile_definitions(sim_shard_tools_tests PRIVATE GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
graspflow_target_settings(sim_shard_tools_tests)
gtest_discover_tests(sim_shard_tools_tests)

# Crash safety and scale-out (issue 8): shell tests driving the graspflow tool.
add_test(NAME fault_inject_kill_resume
         COMMAND ${PROJECT_SOURCE_DIR}/tools/fault-inject --points 5 --graspflow $<TARGET_FILE:graspflow>)
add_test(NAME disk_full_resume
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/disk_full_test.sh $<TARGET_FILE:graspflow>)
add_test(NAME slurm_end_to_end
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_e2e_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:graspflow>)
set_tests_properties(fault_inject_kill_resume disk_full_resume slurm_end_to_end
                     PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)

add_executable(sim_render_tests sim_render_test.cc)
target_link_libraries(sim_render_tests PRIVATE graspflow_render GTest::gtest_main)
target_compile_definitions(sim_render_tests PRIVATE GRASPFLOW_BIN="$<TARGET_FILE:graspflow>")
add_dependencies(sim_render_tests graspflow)
graspflow_target_settings(sim_render_tests)
gtest_discover_tests(sim_render_tests)

add_executable(bench_sampler_tests bench_sampler_test.cc)
target_link_libraries(bench_sampler_tests PRIVATE graspflow_bench GTest::gtest_main)
target_compile_definitions(bench_sampler_tests PRIVATE GRASPFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
graspflow_target_settings(bench_sampler_tests)
gtest_discover_tests(bench_sampler_tests)
