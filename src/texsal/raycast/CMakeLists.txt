find_package(embree 3 REQUIRED)
texsal_add_module(raycast DEPS texsal::mesh texsal::texture embree PRIVATE_DEPS Threads::Threads)
