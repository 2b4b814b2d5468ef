# Pictures of meshes and their per-face maps (texsal render, and the figures of other commands):
# Embree ray casting from a perspective camera, textured / heat / blended shading.
texsal_add_module(render DEPS texsal::mesh texsal::texture texsal::raycast texsal::util)
