texsal_add_module(texture DEPS texsal::mesh)
