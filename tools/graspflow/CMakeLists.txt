add_executable(graspflow main.cc cmd_objects.cc cmd_refine.cc)
target_link_libraries(graspflow PRIVATE graspflow_sim graspflow_refine CLI11::CLI11 spdlog::spdlog)
graspflow_target_settings(graspflow)
# sim::load_object (object_io.cc) comes with the object module; until it is in graspflow_sim,
# `refine --object` reports that it is unavailable (use --handover-point).
get_target_property(graspflow_sim_sources graspflow_sim SOURCES)
list(FIND graspflow_sim_sources src/object_io.cc graspflow_object_io_index)
if(NOT graspflow_object_io_index EQUAL -1)
  target_compile_definitions(graspflow PRIVATE GRASPFLOW_HAVE_OBJECT_IO=1)
endif()
