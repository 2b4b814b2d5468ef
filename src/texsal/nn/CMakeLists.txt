# The only module that includes <torch/torch.h> (each such file costs ~25 s and ~1.1 GB to compile).
# Debian's libtorch-dev, or upstream LibTorch (with CUDA) through -DCMAKE_PREFIX_PATH=<libtorch>.
# The comparison models are one file each under models/ (model.h holds the registry).
texsal_add_module(nn DEPS texsal::mesh texsal::texture texsal::saliency texsal::geometry
                  ${TORCH_LIBRARIES} PRIVATE_DEPS nlohmann_json::nlohmann_json
                  PRIVATE_HEADERS fast_inference.h)
file(GLOB model_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/models/*.cpp")
target_sources(texsal_nn PRIVATE ${model_sources})
target_compile_options(texsal_nn PRIVATE ${TORCH_CXX_FLAGS})
