# Off-screen rendering (OSMesa), observations (depth point clouds) and trial-trace contact
# sheets: a library of its own so the labeler does not depend on GL.
graspflow_library(graspflow_render
  SOURCES src/render.cc src/observation.cc src/trace_sheet.cc
  PUBLIC_DEPS graspflow_sim
  PRIVATE_DEPS PkgConfig::OSMESA)
