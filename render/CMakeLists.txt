# Off-screen rendering (OSMesa), observations (depth point clouds), trial-trace and object contact
# sheets: a library of its own so the labeler does not depend on GL.
graspflow_library(graspflow_render
  SOURCES src/render.cc src/observation.cc src/trace_sheet.cc src/object_sheet.cc
  PUBLIC_DEPS graspflow_dataset
  PRIVATE_DEPS ${CMAKE_DL_LIBS})
# render.cc opens libOSMesa (by its soname) at the first renderer instead of linking it: OSMesa
# and LLVM cost ~0.1 s of relocation at every start of a program linking them.
target_include_directories(graspflow_render PRIVATE ${OSMESA_INCLUDE_DIRS})
execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${pkgcfg_lib_OSMESA_OSMesa}
                OUTPUT_VARIABLE osmesa_headers RESULT_VARIABLE osmesa_status)
string(REGEX MATCH "SONAME +([^\n ]+)" osmesa_soname "${osmesa_headers}")
if(NOT osmesa_status EQUAL 0 OR NOT CMAKE_MATCH_1)
  message(FATAL_ERROR "cannot read the soname of ${pkgcfg_lib_OSMESA_OSMesa} with ${CMAKE_OBJDUMP}")
endif()
target_compile_definitions(graspflow_render PRIVATE GRASPFLOW_OSMESA_LIBRARY="${CMAKE_MATCH_1}")
