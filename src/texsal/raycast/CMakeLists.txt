find_package(embree 3 REQUIRED)
# texsal::util is public: the modules above raycast (gaze, the CLI, benches) use its threads too.
texsal_add_module(raycast DEPS texsal::mesh texsal::texture texsal::util embree)
