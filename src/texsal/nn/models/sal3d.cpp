// sal3d: SAL3D's PointNet++ saliency regressor (Martin et al. 2024). SAL3D's own code is not
// public; this is its precursor, FandosA/3D_Mesh_Saliency_Prediction_PyTorch model/pointnet_pp.py
// `PointNet_pp(input_size = 6, output_size = 1, binarization = False)`, with its parameter names,
// on the face centres. Points xyz, features the unit normals. Two set-abstraction levels (512 and
// 128 centres, radii 0.2 and 0.4, 64 samples) and one group-all level ([xyz, features] of the
// 128 centres, max-pooled per mesh), every 1x1 convolution without bias before its BatchNorm;
// three feature-propagation levels ([interpolated, skip], the last skip [normal, xyz]), Euclidean
// inverse-distance weights; the head conv1 -> bn1 -> ReLU -> Dropout(0.5) -> conv2 -> ReLU. The
// stage feature joins the 128-d per-face feature before conv1.
#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"
#include "texsal/nn/models/point_layers.h"

namespace texsal::nn {

namespace {

constexpr const char* kName = "sal3d";

const std::vector<PointLevelSpec>& sal3d_levels() {
  static const std::vector<PointLevelSpec> levels = {
      {512, {0.2f}, {64}}, {128, {0.4f}, {64}}, {0, {}, {}}};
  return levels;
}

class Sal3dImpl : public SaliencyModelImpl {
 public:
  explicit Sal3dImpl(const NetworkConfig& config) : channels_(config.point_channels()) {
    auto c = [&](int64_t w) { return config.channels(w); };
    const PointCode code = PointCode::kFandos;
    sa1_ = register_module("pt_sa1",
                           SetAbstraction(code, channels_ - 3, Mlps{{c(64), c(64), c(128)}}));
    sa2_ = register_module(
        "pt_sa2", SetAbstraction(code, sa1_->out_channels(), Mlps{{c(128), c(128), c(256)}}));
    sa3_ = register_module(
        "pt_sa3", SetAbstraction(code, sa2_->out_channels(), Mlps{{c(256), c(512), c(1024)}}));
    fp1_ = register_module("pt_fp1",
                           FeaturePropagation(code, sa3_->out_channels() + sa2_->out_channels(),
                                              Widths{c(256), c(256)}));
    fp2_ = register_module(
        "pt_fp2", FeaturePropagation(code, c(256) + sa1_->out_channels(), Widths{c(256), c(128)}));
    fp3_ = register_module(
        "pt_fp3", FeaturePropagation(code, c(128) + channels_, Widths{c(128), c(128), c(128)}));
    stage_ = register_module("stage", StageFeature(config));
    head_.conv1d = register_module(
        "conv1", torch::nn::Conv1d(
                     torch::nn::Conv1dOptions(c(128) + stage_->channels(), c(128), 1).bias(false)));
    head_.bn = register_module("bn1", torch::nn::BatchNorm1d(c(128)));
    conv2_ = register_module("conv2", torch::nn::Conv1d(torch::nn::Conv1dOptions(c(128), 1, 1)));
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const PackedHierarchy h(batch, kName, sal3d_levels().size());
    const torch::Tensor input = point_input(batch.net, channels_);  // [xyz, normal]
    const torch::Tensor xyz = input.narrow(0, 0, 3);
    const torch::Tensor features = input.narrow(0, 3, channels_ - 3);
    const torch::Tensor l1 = sa1_->forward(h, 1, features);
    const torch::Tensor l2 = sa2_->forward(h, 2, l1);
    const torch::Tensor l3 = sa3_->forward(h, 3, l2);
    torch::Tensor x = fp1_->forward(h, 2, l2, l3);
    x = fp2_->forward(h, 1, l1, x);
    x = fp3_->forward(h, 0, torch::cat({features, xyz}, 0), x);
    x = with_stage_feature(x.unsqueeze(0), stage_, batch.net).squeeze(0);
    x = torch::dropout(head_.forward(x), 0.5, is_training());
    return torch::relu(pointwise_conv(x, conv2_->weight, conv2_->bias));  // [1, N]
  }

 private:
  int64_t channels_;
  SetAbstraction sa1_{nullptr}, sa2_{nullptr}, sa3_{nullptr};
  FeaturePropagation fp1_{nullptr}, fp2_{nullptr}, fp3_{nullptr};
  StageFeature stage_{nullptr};
  PointConv head_;
  torch::nn::Conv1d conv2_{nullptr};
};

}  // namespace

SaliencyModel make_sal3d(const NetworkConfig& config) {
  return std::make_shared<Sal3dImpl>(config);
}

std::shared_ptr<const ModelPrep> prepare_sal3d(const NetworkInputs& in, const NetworkConfig&) {
  return prepare_point_hierarchy(in, sal3d_levels(), /*squared_distance=*/false, kName);
}

}  // namespace texsal::nn
