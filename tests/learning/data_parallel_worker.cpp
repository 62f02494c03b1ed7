// One rank of the data-parallel tests (test_data_parallel.cpp): trains a tiny M or T on synthetic data
// a few steps and saves every parameter and buffer. A process of its own per rank, because the ranks'
// random streams live in LibTorch's process-wide default generator.
//
//   data_parallel_worker manipulation|bicycle|pix2pix WORLD_SIZE RANK STORE MICRO_BATCHES WEIGHTS_FILE WORK_DIR
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "data_parallel_tensors.hpp"
#include "learning_test_util.hpp"
#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/torch_runtime.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {
namespace {

// test_learning.cpp's set, with a shift every third sample (the shift heads train too).
TrainingSet manipulation_set(int n) { return synthetic_set(n, 1, 3, 6); }

// Random before windows; successful grasps clear the centre.
TransitionPairs transition_pairs(int n) {
  TransitionPairs pairs;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<float> value(-0.5f, 0.5f);
  constexpr int px = transition_window_px;
  for (int i = 0; i < n; ++i) {
    std::vector<float> before(px * px), after(px * px);
    for (std::size_t k = 0; k < before.size(); ++k) before[k] = value(rng);
    after = before;
    const bool success = i % 2 == 0;
    if (success) {
      for (int v = px / 4; v < 3 * px / 4; ++v) {
        for (int u = px / 4; u < 3 * px / 4; ++u) after[static_cast<std::size_t>(v * px + u)] = -0.5f;
      }
    }
    pairs.append(before, after, i % 5 == 0 ? Primitive::shift_y : Primitive::grasp_050, success ? 1.0 : 0.0, i % 5, i);
  }
  return pairs;
}

// Every parameter and buffer, then (when given) an output of the network on fixed inputs.
void save_weights(const torch::nn::Module& module, const std::string& path, const torch::Tensor& output = {}) {
  std::vector<torch::Tensor> tensors;
  for (const auto& p : module.named_parameters()) tensors.push_back(p.value().detach().clone());
  for (const auto& b : module.named_buffers()) tensors.push_back(b.value().detach().clone().to(torch::kFloat64));
  if (output.defined()) tensors.push_back(output);
  torch::save(tensors, path);
}

int run(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "compare") {  // compare A B: the largest difference per tensor
    std::vector<torch::Tensor> a, b;
    torch::load(a, argv[2]);
    torch::load(b, argv[3]);
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      std::printf("%zu %s %g\n", i, c10::str(a[i].sizes()).c_str(), (a[i].to(torch::kFloat64) - b[i].to(torch::kFloat64)).abs().max().item<double>());
    }
    return 0;
  }
  if (argc == 6 && std::string(argv[1]) == "benchmark-allreduce") {
    // benchmark-allreduce WORLD RANK STORE manipulation|bicycle: the default model's whole gradient
    // (all parameters, as allreduce_gradients sends them), 50 allreduces after 5 warm-ups; median ms.
    DataParallelConfig parallel{std::stoi(argv[2]), std::stoi(argv[3]), argv[4]};
    ProcessGroup group(parallel);
    std::vector<torch::Tensor> parameters;
    std::shared_ptr<torch::nn::Module> keep;
    if (std::string(argv[5]) == "manipulation") {
      keep = ManipulationModel(ManipulationModelConfig{}).ptr();
    } else {
      keep = TransitionModel(TransitionModelConfig::defaults(TransitionArchitecture::bicycle)).ptr();
    }
    std::int64_t floats = 0;
    for (auto& p : keep->parameters()) {
      p.mutable_grad() = torch::ones_like(p);
      parameters.push_back(p);
      floats += p.numel();
    }
    std::vector<double> ms;
    for (int i = 0; i < 55; ++i) {
      group.barrier();
      const auto start = std::chrono::steady_clock::now();
      data_parallel::allreduce_gradients(group, parameters);
      if (i >= 5) ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(ms.begin(), ms.end());
    if (group.rank() == 0) std::printf("%s: %lld floats, allreduce median %.3f ms (min %.3f, max %.3f) over %d ranks\n", argv[5], static_cast<long long>(floats), ms[ms.size() / 2], ms.front(), ms.back(), group.world_size());
    return 0;
  }
  if (argc != 8) {
    std::fprintf(stderr, "usage: %s manipulation|bicycle|pix2pix WORLD RANK STORE MICRO WEIGHTS WORK_DIR\n", argv[0]);
    return 2;
  }
  const std::string kind = argv[1];
  DataParallelConfig parallel;
  parallel.world_size = std::stoi(argv[2]);
  parallel.rank = std::stoi(argv[3]);
  parallel.store = argv[4];
  parallel.timeout_s = 60;
  const int micro_batches = std::stoi(argv[5]);
  const std::string weights = argv[6], work = argv[7];
  configure_torch_threads(1);  // the same reductions in every process
  ProcessGroup group(parallel);
  if (kind == "manipulation") {
    ManipulationModelConfig tiny = ManipulationModelConfig::tiny();
    tiny.dropout = 0.2;  // dropout on: its draws must follow the shards
    tiny.batch_norm_momentum = 0.1;
    ManipulationModelHandle model = ManipulationModelHandle::create(tiny, 3 + static_cast<std::uint64_t>(parallel.rank));
    ManipulationTrainingConfig config;
    config.batch_size = 10;  // shards of 3 and 2 samples, with 4 shards: 3, 3, 2, 2
    config.max_epochs = 2;
    config.patience = 5;
    config.learning_rate = 3e-3;
    config.max_steps_per_epoch = 3;
    config.micro_batches = micro_batches;
    config.seed = 5;
    ManipulationTrainingRun training_run;
    training_run.parallel = &group;
    train_manipulation(model, manipulation_set(48), config, {}, {}, training_run);
    save_weights(*torch_module(model), weights);
  } else {
    const TransitionModelConfig model_config = TransitionModelConfig::tiny(transition_architecture_from_string(kind));
    TransitionTrainingConfig config;
    config.batch_size = 6;
    config.epochs = 2;
    config.max_steps_per_epoch = 2;
    config.grid_examples = 0;
    config.validation_pairs = 8;
    config.micro_batches = micro_batches;
    config.seed = 7;
    TransitionTrainingOutput output;
    output.model_path = work + "/t-" + kind + ".pt";
    const TransitionPairs pairs = transition_pairs(24);
    const TransitionModelHandle model = train_transition(pairs, model_config, config, output, nullptr, {}, {}, &group);
    // G's most probable prediction of the first pairs: the conv biases before an instance norm do not
    // change it (their gradients are rounding noise, which Adam scales up to full steps).
    TransitionBatch batch;
    const std::size_t n = 4, values = transition_window_px * transition_window_px;
    batch.before.assign(pairs.before.begin(), pairs.before.begin() + static_cast<std::ptrdiff_t>(n * values));
    batch.primitive.assign(pairs.primitive.begin(), pairs.primitive.begin() + n);
    batch.reward.assign(pairs.reward.begin(), pairs.reward.begin() + n);
    if (model_config.uses_latent()) batch.z.assign(n * static_cast<std::size_t>(model_config.latent_size), 0.0f);
    const std::vector<float> predicted = model.generate(batch);
    save_weights(*torch_module(model), weights, torch::tensor(predicted));
  }
  return 0;
}

}  // namespace
}  // namespace pickahead

int main(int argc, char** argv) {
  try {
    return pickahead::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "data_parallel_worker: %s\n", e.what());
    return 1;
  }
}
