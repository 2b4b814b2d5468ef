// pointnet2-ssg: PointNet++ with single-scale grouping for segmentation (Qi et al. 2017), as
// yanx27/Pointnet_Pointnet2_pytorch models/pointnet2_sem_seg.py `get_model(num_classes = 1)` on
// the face centres: its parameter names, shapes and layer order. Input points [xyz, normal] (C
// channels, xyz again inside them), xyz the first three. Four set-abstraction levels (1024, 256,
// 64, 16 centres; radii 0.1, 0.2, 0.4, 0.8; 32 samples), four feature-propagation levels, and
// the head conv1 -> bn1 -> ReLU -> Dropout(0.5) -> conv2 giving one raw value per face: the
// reference's log_softmax over its class axis is left out, since over one class it is always 0.
// The stage feature joins the 128-d per-face feature before conv1.
#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"
#include "texsal/nn/models/point_layers.h"

namespace texsal::nn {

namespace {

constexpr const char* kName = "pointnet2-ssg";

const std::vector<PointLevelSpec>& ssg_levels() {
  static const std::vector<PointLevelSpec> levels = {
      {1024, {0.1f}, {32}}, {256, {0.2f}, {32}}, {64, {0.4f}, {32}}, {16, {0.8f}, {32}}};
  return levels;
}

class PointNet2SsgImpl : public SaliencyModelImpl {
 public:
  explicit PointNet2SsgImpl(const NetworkConfig& config) : channels_(config.point_channels()) {
    auto c = [&](int64_t w) { return config.channels(w); };
    sa1_ = register_module(
        "sa1", SetAbstraction(PointCode::kYanx27, channels_, Mlps{{c(32), c(32), c(64)}}));
    sa2_ = register_module("sa2", SetAbstraction(PointCode::kYanx27, sa1_->out_channels(),
                                                 Mlps{{c(64), c(64), c(128)}}));
    sa3_ = register_module("sa3", SetAbstraction(PointCode::kYanx27, sa2_->out_channels(),
                                                 Mlps{{c(128), c(128), c(256)}}));
    sa4_ = register_module("sa4", SetAbstraction(PointCode::kYanx27, sa3_->out_channels(),
                                                 Mlps{{c(256), c(256), c(512)}}));
    fp4_ = register_module(
        "fp4", FeaturePropagation(PointCode::kYanx27, sa3_->out_channels() + sa4_->out_channels(),
                                  Widths{c(256), c(256)}));
    fp3_ =
        register_module("fp3", FeaturePropagation(PointCode::kYanx27, sa2_->out_channels() + c(256),
                                                  Widths{c(256), c(256)}));
    fp2_ =
        register_module("fp2", FeaturePropagation(PointCode::kYanx27, sa1_->out_channels() + c(256),
                                                  Widths{c(256), c(128)}));
    fp1_ = register_module(
        "fp1", FeaturePropagation(PointCode::kYanx27, c(128), Widths{c(128), c(128), c(128)}));
    stage_ = register_module("stage", StageFeature(config));
    head_.conv1d = register_module("conv1", torch::nn::Conv1d(torch::nn::Conv1dOptions(
                                                c(128) + stage_->channels(), c(128), 1)));
    head_.bn = register_module("bn1", torch::nn::BatchNorm1d(c(128)));
    conv2_ = register_module("conv2", torch::nn::Conv1d(torch::nn::Conv1dOptions(c(128), 1, 1)));
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const PackedHierarchy h(batch, kName, ssg_levels().size());
    const torch::Tensor l0 = point_input(batch.net, channels_);
    const torch::Tensor l1 = sa1_->forward(h, 1, l0);
    const torch::Tensor l2 = sa2_->forward(h, 2, l1);
    const torch::Tensor l3 = sa3_->forward(h, 3, l2);
    const torch::Tensor l4 = sa4_->forward(h, 4, l3);
    torch::Tensor x = fp4_->forward(h, 3, l3, l4);
    x = fp3_->forward(h, 2, l2, x);
    x = fp2_->forward(h, 1, l1, x);
    x = fp1_->forward(h, 0, {}, x);
    x = with_stage_feature(x.unsqueeze(0), stage_, batch.net).squeeze(0);
    x = torch::dropout(head_.forward(x), 0.5, is_training());
    return pointwise_conv(x, conv2_->weight, conv2_->bias);  // [1, N]
  }

 private:
  int64_t channels_;
  SetAbstraction sa1_{nullptr}, sa2_{nullptr}, sa3_{nullptr}, sa4_{nullptr};
  FeaturePropagation fp4_{nullptr}, fp3_{nullptr}, fp2_{nullptr}, fp1_{nullptr};
  StageFeature stage_{nullptr};
  PointConv head_;
  torch::nn::Conv1d conv2_{nullptr};
};

}  // namespace

SaliencyModel make_pointnet2_ssg(const NetworkConfig& config) {
  return std::make_shared<PointNet2SsgImpl>(config);
}

std::shared_ptr<const ModelPrep> prepare_pointnet2_ssg(const NetworkInputs& in,
                                                       const NetworkConfig&) {
  return prepare_point_hierarchy(in, ssg_levels(), /*squared_distance=*/true, kName);
}

}  // namespace texsal::nn
