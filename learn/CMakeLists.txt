# graspflow_learn: the LibTorch models (stability classifier, grasp VAE) and their training.
# The only target that includes LibTorch; its public headers are torch-free.
find_package(Torch REQUIRED)
graspflow_library(graspflow_learn
  SOURCES src/metrics.cc src/sample_store.cc src/training_data.cc src/torch_models.cc src/train.cc
  PUBLIC_DEPS graspflow_refine graspflow_render
  PRIVATE_DEPS ${TORCH_LIBRARIES} fmt::fmt)

# learn's public headers without its code or LibTorch: for code that reads or prints learn's
# configs (train.h) without running a model, such as graspflow's config command. A call into
# learn from there fails to link, as it should.
add_library(graspflow_learn_headers INTERFACE)
target_include_directories(graspflow_learn_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_learn_headers INTERFACE graspflow_refine graspflow_render)
