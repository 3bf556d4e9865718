# graspflow_learn: the LibTorch models (stability classifier, grasp VAE) and their training.
# The only target that includes LibTorch; its public headers are torch-free.
find_package(Torch REQUIRED)
graspflow_library(graspflow_learn
  SOURCES src/metrics.cc src/training_data.cc src/torch_models.cc src/train.cc
  PUBLIC_DEPS graspflow_refine graspflow_render
  PRIVATE_DEPS ${TORCH_LIBRARIES} fmt::fmt)
