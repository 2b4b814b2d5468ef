texsal_add_module(simplify DEPS texsal::mesh texsal::texture texsal::util)
