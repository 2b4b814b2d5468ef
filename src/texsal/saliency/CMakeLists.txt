texsal_add_module(saliency DEPS texsal::mesh texsal::texture)
