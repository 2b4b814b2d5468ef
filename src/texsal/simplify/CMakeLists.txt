# The simplifier's internals (its BVH, quadrics, face lists, the collapse state) stay private.
texsal_add_module(simplify DEPS texsal::mesh texsal::texture texsal::util
                  PRIVATE_HEADERS bvh.h face_lists.h quadric.h simplifier.h)
