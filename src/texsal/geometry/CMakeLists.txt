# Point-cloud and mesh operators for the comparison models, without torch (point_ops.h).
find_package(nanoflann REQUIRED)
texsal_add_module(geometry DEPS texsal::mesh PRIVATE_DEPS nanoflann::nanoflann texsal::util)
