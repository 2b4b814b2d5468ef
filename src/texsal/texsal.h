// texsal's umbrella header: every public header of the torch-free modules, and texsal::nn's
// torch-free ones (predictor, trainer) when it was built; network.h and model.h, which include
// LibTorch, are left to include on their own. Finer-grained headers, <texsal/<module>/<name>.h>,
// build faster. The public API (docs/library.md) is what `cmake --install` puts under
// include/texsal/; texsal/version.h gives TEXSAL_VERSION_STRING and friends.
#pragma once

#include "texsal/version.h"

#include "texsal/gaze/gaze_log.h"
#include "texsal/gaze/gaze_maps.h"
#include "texsal/gaze/simulator.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/geometry/point_ops.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/curvature.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/npy.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/topology.h"
#include "texsal/mesh/weld.h"
#include "texsal/raycast/scene.h"
#include "texsal/render/camera.h"
#include "texsal/render/renderer.h"
#include "texsal/render/viewer.h"
#include "texsal/saliency/classical.h"
#include "texsal/saliency/dataset.h"
#include "texsal/saliency/evaluation.h"
#include "texsal/saliency/face_values.h"
#include "texsal/saliency/metrics.h"
#include "texsal/saliency/statistics.h"
#include "texsal/simplify/quality.h"
#include "texsal/simplify/simplify.h"
#include "texsal/texture/colormap.h"
#include "texsal/texture/heatmap.h"
#include "texsal/texture/network_inputs.h"
#include "texsal/texture/sampling.h"

#if defined(__has_include)
#if __has_include("texsal/nn/predictor.h")
#include "texsal/nn/predictor.h"
#include "texsal/nn/trainer.h"
#endif
#endif
