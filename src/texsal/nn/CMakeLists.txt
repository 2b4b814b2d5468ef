# The only module that includes <torch/torch.h> (each such file costs ~25 s and ~1.1 GB to compile).
# Debian's libtorch-dev, or upstream LibTorch (with CUDA) through -DCMAKE_PREFIX_PATH=<libtorch>.
texsal_add_module(nn DEPS texsal::mesh texsal::texture texsal::saliency ${TORCH_LIBRARIES}
                  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_options(texsal_nn PRIVATE ${TORCH_CXX_FLAGS})
