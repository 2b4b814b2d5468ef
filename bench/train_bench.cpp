// One training step (forward + backward + AdamW) of the published network at batch 1 on a closed
// 32,868-face mesh with a 1024x1024 texture (the published dataset's size), as `texsal train`
// runs it (train-mode BatchNorm, rotation augmentation, L1 + 0.2 KLD), with peak RSS. The
// published Python code was measured on these machines at 11 s per step with tcmalloc (about 150 s
// with glibc malloc), 2 threads.
//
//   build/bench/train_bench [steps=3] [threads=0 (all cores)] [faces-scale: segments=166]
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include "published_size.h"
#include "texsal/nn/trainer.h"

using namespace texsal;

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 3;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const int segments = argc > 3 ? std::atoi(argv[3]) : 166;
  const bench::PublishedSizeSample sample = bench::published_size_sample(segments);
  const NetworkInputs& in = sample.inputs;
  std::printf(
      "train_bench: %lld faces, texture %lldx%lld, %u hardware threads, threads=%d, %d "
      "steps after 1 warm-up (median)\n",
      static_cast<long long>(in.num_faces), static_cast<long long>(in.texture_height),
      static_cast<long long>(in.texture_width), std::thread::hardware_concurrency(), threads,
      steps);
  const nn::StepTimings t =
      nn::time_training_step(in, sample.target, nn::NetworkConfig{}, steps, threads);
  std::vector<double> s = t.steps;
  std::sort(s.begin(), s.end());
  std::printf("  step (forward + backward + AdamW)  median %.3f s  min %.3f s  max %.3f s\n",
              s[s.size() / 2], s.front(), s.back());
  std::printf("  last step: forward %.3f s, backward %.3f s, AdamW %.3f s\n", t.forward, t.backward,
              t.optimizer);
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("  peak RSS %.2f GiB\n", ru.ru_maxrss / 1048576.0);
  std::printf(
      "  published Python (torch 1.13, tcmalloc, 2 threads): 11 s per step; goal <= 3.7 s\n");
  return 0;
}
