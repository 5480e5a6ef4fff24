# softdeca_train: training of the hypernetwork (libtorch, CPU) and the evaluation of models.
# Only networks.cpp includes <torch/torch.h>; everything else (data, PCA, splits, model file,
# metrics, PLY/CSV output) is torch-free.
find_package(Torch REQUIRED)
file(GLOB SOFTDECA_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(softdeca_train ${SOFTDECA_TRAIN_SOURCES})
target_link_libraries(softdeca_train PUBLIC softdeca_core softdeca::infer PRIVATE ${TORCH_LIBRARIES} PkgConfig::TOMLPP)
target_include_directories(softdeca_train PRIVATE ${TORCH_INCLUDE_DIRS})
target_compile_definitions(softdeca_train PRIVATE
  SOFTDECA_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/jobs/plot_eval.py")
