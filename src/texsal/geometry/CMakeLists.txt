# Point-cloud and mesh operators for the comparison models, without torch (point_ops.h).
find_package(nanoflann REQUIRED)
texsal_add_module(geometry DEPS texsal::mesh PRIVATE_DEPS nanoflann::nanoflann texsal::util)
# Distances are compared for ties and radius boundaries: no fused multiply-add contraction (GCC
# contracts by default on aarch64), so every platform makes the same decisions as the reference.
target_compile_options(texsal_geometry PRIVATE -ffp-contract=off)
