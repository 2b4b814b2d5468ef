# The only module that includes <torch/torch.h> (each such file costs ~25 s and ~1.1 GB to compile).
find_package(Torch REQUIRED)
texsal_add_module(nn DEPS texsal::mesh texsal::texture texsal::saliency ${TORCH_LIBRARIES})
