// PointNet++ for segmentation (Qi et al. 2017) as yanx27/Pointnet_Pointnet2_pytorch on the face
// centres, `get_model(num_classes = 1)` of its two variants, with their parameter names, shapes
// and layer order:
//  - pointnet2-ssg, models/pointnet2_sem_seg.py: single-scale grouping; four set-abstraction
//    levels (1024, 256, 64, 16 centres; radii 0.1, 0.2, 0.4, 0.8; 32 samples);
//  - pointnet2-msg, models/pointnet2_sem_seg_msg.py: multi-scale grouping; each level samples its
//    centres once and groups them at two radii (its branches see [features, xyz - centre], the
//    reference's order), the branches' max-pooled outputs concatenated.
// Input points [xyz, normal] (C channels, xyz again inside them), xyz the first three. Four
// feature-propagation levels, then the head conv1 -> bn1 -> ReLU -> Dropout(0.5) -> conv2 giving
// one raw value per face: the reference's log_softmax over its class axis is left out, since over
// one class it is always 0. The stage feature joins the 128-d per-face feature before conv1.
#include "texsal/mesh/error.h"
#include "texsal/nn/model.h"
#include "texsal/nn/models/point_layers.h"

namespace texsal::nn {

namespace {

struct Variant {
  const char* name;
  PointCode code;
  std::vector<PointLevelSpec> levels;
  std::vector<Mlps> mlps;  // per set-abstraction level, one MLP per radius, before scaling
};

const Variant& ssg() {
  static const Variant v = {
      "pointnet2-ssg",
      PointCode::kYanx27,
      {{1024, {0.1f}, {32}}, {256, {0.2f}, {32}}, {64, {0.4f}, {32}}, {16, {0.8f}, {32}}},
      {{{32, 32, 64}}, {{64, 64, 128}}, {{128, 128, 256}}, {{256, 256, 512}}}};
  return v;
}

const Variant& msg() {
  static const Variant v = {"pointnet2-msg",
                            PointCode::kYanx27Msg,
                            {{1024, {0.05f, 0.1f}, {16, 32}},
                             {256, {0.1f, 0.2f}, {16, 32}},
                             {64, {0.2f, 0.4f}, {16, 32}},
                             {16, {0.4f, 0.8f}, {16, 32}}},
                            {{{16, 16, 32}, {32, 32, 64}},
                             {{64, 64, 128}, {64, 96, 128}},
                             {{128, 196, 256}, {128, 196, 256}},
                             {{256, 256, 512}, {256, 384, 512}}}};
  return v;
}

class PointNet2Impl : public SaliencyModelImpl {
 public:
  PointNet2Impl(const NetworkConfig& config, const Variant& v)
      : variant_(v), channels_(config.point_channels()) {
    auto c = [&](int64_t w) { return config.channels(w); };
    int64_t in = channels_;
    for (size_t l = 0; l < 4; ++l) {
      Mlps mlps = v.mlps[l];
      for (Widths& w : mlps)
        for (int64_t& x : w) x = c(x);
      sa_[l] = register_module("sa" + std::to_string(l + 1), SetAbstraction(v.code, in, mlps));
      in = sa_[l]->out_channels();
    }
    const PointCode fp = PointCode::kYanx27;
    fp_[3] = register_module("fp4",
                             FeaturePropagation(fp, sa_[2]->out_channels() + sa_[3]->out_channels(),
                                                Widths{c(256), c(256)}));
    fp_[2] = register_module(
        "fp3", FeaturePropagation(fp, sa_[1]->out_channels() + c(256), Widths{c(256), c(256)}));
    fp_[1] = register_module(
        "fp2", FeaturePropagation(fp, sa_[0]->out_channels() + c(256), Widths{c(256), c(128)}));
    fp_[0] = register_module("fp1", FeaturePropagation(fp, c(128), Widths{c(128), c(128), c(128)}));
    stage_ = register_module("stage", StageFeature(config));
    head_.conv1d = register_module("conv1", torch::nn::Conv1d(torch::nn::Conv1dOptions(
                                                c(128) + stage_->channels(), c(128), 1)));
    head_.bn = register_module("bn1", torch::nn::BatchNorm1d(c(128)));
    conv2_ = register_module("conv2", torch::nn::Conv1d(torch::nn::Conv1dOptions(c(128), 1, 1)));
  }

  torch::Tensor forward_batch(const ModelBatch& batch) override {
    const PackedHierarchy h(batch, variant_.name, variant_.levels.size());
    torch::Tensor l[5];
    l[0] = point_input(batch.net, channels_);
    for (size_t i = 0; i < 4; ++i) l[i + 1] = sa_[i]->forward(h, i + 1, l[i]);
    torch::Tensor x = l[4];
    for (size_t i = 4; i-- > 0;) x = fp_[i]->forward(h, i, i > 0 ? l[i] : torch::Tensor(), x);
    x = with_stage_feature(x.unsqueeze(0), stage_, batch.net).squeeze(0);
    x = torch::dropout(head_.forward(x), 0.5, is_training());
    return pointwise_conv(x, conv2_->weight, conv2_->bias);  // [1, N]
  }

 private:
  const Variant& variant_;
  int64_t channels_;
  SetAbstraction sa_[4] = {nullptr, nullptr, nullptr, nullptr};
  FeaturePropagation fp_[4] = {nullptr, nullptr, nullptr, nullptr};
  StageFeature stage_{nullptr};
  PointConv head_;
  torch::nn::Conv1d conv2_{nullptr};
};

}  // namespace

SaliencyModel make_pointnet2_ssg(const NetworkConfig& config) {
  return std::make_shared<PointNet2Impl>(config, ssg());
}

SaliencyModel make_pointnet2_msg(const NetworkConfig& config) {
  return std::make_shared<PointNet2Impl>(config, msg());
}

std::shared_ptr<const ModelPrep> prepare_pointnet2_ssg(const NetworkInputs& in,
                                                       const NetworkConfig&) {
  return prepare_point_hierarchy(in, ssg().levels, /*squared_distance=*/true, ssg().name);
}

std::shared_ptr<const ModelPrep> prepare_pointnet2_msg(const NetworkInputs& in,
                                                       const NetworkConfig&) {
  return prepare_point_hierarchy(in, msg().levels, /*squared_distance=*/true, msg().name);
}

}  // namespace texsal::nn
