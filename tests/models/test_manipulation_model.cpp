#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("pickahead_test_models_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// Running statistics away from their initial values, so that BatchNorm matters in eval mode.
void randomize_batch_norm(ManipulationModel& model) {
  torch::NoGradGuard no_grad;
  for (auto& module : model->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm2dImpl>()) {
      bn->running_mean.uniform_(-0.2, 0.2);
      bn->running_var.uniform_(0.5, 2.0);
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.uniform_(-0.2, 0.2);
    }
  }
}

TEST(ManipulationConfig, DefaultsAreTheDesignNumbers) {
  const ManipulationModelConfig config;
  const std::array<int, 10> expected = {32, 32, 48, 48, 48, 64, 64, 64, 96, 96};
  EXPECT_EQ(config.conv_channels, expected);
  EXPECT_DOUBLE_EQ(config.pixel_density(), 320.0);
  EXPECT_EQ(ManipulationModelConfig::from_json(config.to_json()), config);
  EXPECT_EQ(ManipulationModelConfig::from_json(ManipulationModelConfig::tiny().to_json()), ManipulationModelConfig::tiny());

  const auto read = ManipulationModelConfig::from_json(
      nlohmann::json::parse(R"({"conv_channels": {"conv3": 40}, "dropout": 0.2})"));
  EXPECT_EQ(read.conv_channels[2], 40);
  EXPECT_DOUBLE_EQ(read.dropout, 0.2);
  EXPECT_EQ(read.conv_channels[0], 32);
  try {
    ManipulationModelConfig::from_json(nlohmann::json::parse(R"({"conv_channels": {"conv11": 4}})"));
    FAIL() << "unknown field accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("model.conv_channels.conv11"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ManipulationModelConfig::from_json(nlohmann::json::parse(R"({"dropout": 1.5})")), ConfigError);

  // Normalisation: the 16-bit encoding / 65535 with the camera's range, 0 = no measurement.
  EXPECT_NEAR(normalized_depth(0.41f, 0.22, 0.41), 0.0f, 1e-6);
  EXPECT_NEAR(normalized_depth(0.22f, 0.22, 0.41), 1.0f, 1e-6);
  EXPECT_NEAR(normalized_depth(0.35f, 0.22, 0.41), 0.06 / 0.19, 1e-6);
  EXPECT_FLOAT_EQ(normalized_depth(0.0f, 0.22, 0.41), 0.0f);
  EXPECT_FLOAT_EQ(normalized_depth(0.1f, 0.22, 0.41), 1.0f);

  Outcome outcome;
  EXPECT_EQ(grasp_type_label(Primitive::shift_x, outcome), -1);
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome), 0);
  outcome.reward = 1.0;
  outcome.final_opening_m = 0.024;
  outcome.objects_moved_to_other_bin = 1;
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome), 1);
  // One cube held across its diagonal (3.54 cm) is one object, by count and by the paper's 4 cm.
  const TypeLabelRule by_opening{TypeLabelSource::opening};
  outcome.final_opening_m = 0.0354;
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome), 1);
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome, by_opening), 1);
  outcome.final_opening_m = 0.05;
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome), 1) << "the count decides, not the opening";
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome, by_opening), 2);
  outcome.objects_moved_to_other_bin = 2;
  outcome.final_opening_m = 0.03;  // two thin objects
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome), 2);
  EXPECT_EQ(grasp_type_label(Primitive::grasp_050, outcome, by_opening), 1);
}

TEST(ManipulationModel, ShapesAndFullyConvolutionalEquivalence) {
  torch::manual_seed(1);
  ManipulationModel model(ManipulationModelConfig{});
  randomize_batch_norm(model);
  model->eval();
  torch::NoGradGuard no_grad;

  // 32 x 32 -> 1 x 1.
  const auto window = model->forward(torch::rand({5, 1, 32, 32}));
  EXPECT_EQ(window.reward_logits.sizes(), (std::vector<int64_t>{5, 6, 1, 1}));
  EXPECT_EQ(window.type_logits.sizes(), (std::vector<int64_t>{5, 3, 1, 1}));
  const auto rewards = window.rewards();
  EXPECT_TRUE((rewards > 0).all().item<bool>() && (rewards < 1).all().item<bool>());
  EXPECT_NEAR(window.type_probabilities().sum(1).mean().item<double>(), 1.0, 1e-6);

  // Larger inputs: floor((N - 31) / 2) + 1 outputs per axis, output (v, u) = window at (2v, 2u).
  const torch::Tensor image = torch::rand({2, 1, 64, 81});
  const auto map = model->forward(image);
  ASSERT_EQ(map.reward_logits.sizes(), (std::vector<int64_t>{2, 6, 17, 26}));
  for (const auto& [v, u] : std::vector<std::pair<int, int>>{{0, 0}, {16, 25}, {7, 3}, {11, 19}}) {
    // The window at (2v, 2u) may reach one column past the image; its last row and column are unused.
    const int64_t w = std::min<int64_t>(32, 81 - 2 * u);
    const auto sub = model->forward(image.index({torch::indexing::Slice(), torch::indexing::Slice(),
                                                 torch::indexing::Slice(2 * v, 2 * v + 32),
                                                 torch::indexing::Slice(2 * u, 2 * u + w)}));
    const auto expected = map.reward_logits.index({torch::indexing::Slice(), torch::indexing::Slice(), v, u});
    EXPECT_LT((sub.reward_logits.flatten(1) - expected).abs().max().item<double>(), 1e-4) << v << " " << u;
  }
  // The receptive field is 31 px: the last row and column of a window do not matter.
  torch::Tensor changed = image.index({torch::indexing::Slice(0, 1), torch::indexing::Slice(),
                                       torch::indexing::Slice(0, 32), torch::indexing::Slice(0, 32)})
                              .clone();
  const auto before = model->forward(changed).reward_logits.clone();
  changed.index_put_({0, 0, 31, torch::indexing::Slice()}, 1.0);
  changed.index_put_({0, 0, torch::indexing::Slice(), 31}, 1.0);
  EXPECT_TRUE(torch::equal(before, model->forward(changed).reward_logits));

  // The folded inference path equals eval-mode forward, also while the module is in training mode.
  model->train();
  const auto fast = model->infer(image);
  model->eval();
  EXPECT_LT((fast.reward_logits - map.reward_logits).abs().max().item<double>(), 1e-4);
  EXPECT_LT((fast.type_logits - map.type_logits).abs().max().item<double>(), 1e-4);
}

TEST(ManipulationModel, SaveLoadRoundTripAndRefusals) {
  torch::manual_seed(2);
  ManipulationModel model(ManipulationModelConfig::tiny());
  randomize_batch_norm(model);
  model->eval();
  ModelMetadata metadata;
  metadata.config = model->config();
  metadata.dataset_id = "datasets/blocks-1.sqlite";
  metadata.training_command = "pickahead train --epochs 3";
  metadata.git_revision = "f318950";
  const std::string path = temp_path("tiny.pt");
  save_manipulation_model(model, metadata, path);

  ModelMetadata loaded_metadata;
  ManipulationModel loaded = load_manipulation_model(path, &loaded_metadata);
  EXPECT_EQ(loaded->config(), ManipulationModelConfig::tiny());
  EXPECT_EQ(loaded_metadata.dataset_id, metadata.dataset_id);
  EXPECT_EQ(loaded_metadata.training_command, metadata.training_command);
  EXPECT_EQ(loaded_metadata.git_revision, metadata.git_revision);
  EXPECT_FALSE(loaded_metadata.created_at.empty());
  EXPECT_FALSE(loaded->is_training());
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor input = torch::rand({3, 1, 40, 48});
    const auto a = model->forward(input);
    const auto b = loaded->forward(input);
    EXPECT_TRUE(torch::equal(a.reward_logits, b.reward_logits));
    EXPECT_TRUE(torch::equal(a.type_logits, b.type_logits));
  }
  EXPECT_EQ(read_model_metadata(path).git_revision, "f318950");

  // The handle loads the same network.
  const auto handle = ManipulationModelHandle::load(path);
  std::vector<float> windows(2 * 32 * 32, 0.3f);
  const auto prediction = handle.predict_windows(windows);
  ASSERT_EQ(prediction.count, 2);
  {
    torch::NoGradGuard no_grad;
    const auto expected = model->forward(windows_to_tensor(windows)).rewards();
    EXPECT_FLOAT_EQ(prediction.reward(1, Primitive::shift_y), expected[1][5][0][0].item<float>());
  }

  // A mismatching config is refused, naming the path and the field.
  ManipulationModel other(ManipulationModelConfig{});
  try {
    load_manipulation_model_into(other, path);
    FAIL() << "mismatching config accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("conv_channels.conv1: expected 32, found 4"), std::string::npos) << message;
    EXPECT_NE(message.find("hidden_channels"), std::string::npos) << message;
  }
  ManipulationModel same(ManipulationModelConfig::tiny());
  EXPECT_NO_THROW(load_manipulation_model_into(same, path));

  // Garbage, a LibTorch file that is not ours, and a missing file.
  const std::string garbage = temp_path("garbage.pt");
  {
    std::ofstream out(garbage, std::ios::binary);
    std::mt19937 rng(3);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(rng()));
  }
  const std::string foreign = temp_path("foreign.pt");
  torch::save(torch::ones({3}), foreign);
  for (const auto& [file, expected] : std::vector<std::pair<std::string, std::string>>{
           {garbage, "not a pickahead manipulation model (not a LibTorch archive"},
           {foreign, "not a pickahead manipulation model (a LibTorch archive without"},
           {temp_path("missing.pt"), "no such file"}}) {
    try {
      ManipulationModelHandle::load(file);
      FAIL() << file << " accepted";
    } catch (const std::runtime_error& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(file + ": ", 0), 0u) << message;
      EXPECT_NE(message.find(expected), std::string::npos) << message;
    }
  }
  std::filesystem::remove(path);
  std::filesystem::remove(garbage);
  std::filesystem::remove(foreign);
}

// 64 synthetic windows: floor with a bright 10 x 10 square (an object, reward 1, one object) or
// nothing (reward 0); each labelled on a random grasp channel.
struct SyntheticData {
  torch::Tensor windows, primitive, reward, type;
};
SyntheticData synthetic_data(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> offset(8, 14);
  std::uniform_int_distribution<int> grasp(0, grasp_primitive_count - 1);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const float floor_value = normalized_depth(0.35f, 0.22, 0.41);
  const float object_value = normalized_depth(0.32f, 0.22, 0.41);
  SyntheticData data;
  data.windows = torch::empty({count, 1, 32, 32});
  data.primitive = torch::empty({count}, torch::kLong);
  data.reward = torch::empty({count});
  data.type = torch::empty({count}, torch::kLong);
  auto w = data.windows.accessor<float, 4>();
  for (int n = 0; n < count; ++n) {
    const bool object = n % 2 == 0;
    const int u0 = offset(rng), v0 = offset(rng);
    for (int v = 0; v < 32; ++v) {
      for (int u = 0; u < 32; ++u) {
        const bool inside = object && u >= u0 && u < u0 + 10 && v >= v0 && v < v0 + 10;
        w[n][0][v][u] = (inside ? object_value : floor_value) + noise(rng);
      }
    }
    data.primitive[n] = grasp(rng);
    data.reward[n] = object ? 1.0f : 0.0f;
    data.type[n] = object ? 1 : 0;
  }
  return data;
}

// Sets the LibTorch thread count for a scope.
class ThreadScope {
 public:
  explicit ThreadScope(int threads) : previous_(torch_threads()) { configure_torch_threads(threads); }
  ~ThreadScope() { configure_torch_threads(previous_); }
  ThreadScope(const ThreadScope&) = delete;
  ThreadScope& operator=(const ThreadScope&) = delete;

 private:
  int previous_;
};

TEST(ManipulationModel, LossFallsOnSyntheticData) {
  // The tiny widths keep the test at a few seconds; less dropout suits their 4-8 channels. One thread:
  // the tiny layers gain nothing from two, and two collapse when other processes load the cores.
  const ThreadScope one_thread(1);
  constexpr double dropout = 0.1;
  constexpr double learning_rate = 3e-3;
  constexpr int steps = 100;
  torch::manual_seed(4);
  ManipulationModelConfig config = ManipulationModelConfig::tiny();
  config.dropout = dropout;
  ManipulationModel model(config);
  const SyntheticData data = synthetic_data(64, 5);
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(learning_rate));

  const auto eval_loss = [&] {
    torch::NoGradGuard no_grad;
    model->eval();
    const double loss =
        manipulation_loss(model->forward(data.windows), data.primitive, data.reward, data.type).total.item<double>();
    model->train();
    return loss;
  };
  const double initial = eval_loss();
  model->train();
  double step_ms = 0.0;
  for (int step = 0; step < steps; ++step) {
    const auto start = std::chrono::steady_clock::now();
    optimizer.zero_grad();
    const auto loss = manipulation_loss(model->forward(data.windows), data.primitive, data.reward, data.type);
    loss.total.backward();
    optimizer.step();
    step_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  const double final_loss = eval_loss();
  std::printf("[ timing ] loss %.4f -> %.4f after %d Adam steps; train step (batch 64, tiny widths, 1 thread): %.2f ms\n",
              initial, final_loss, steps, step_ms / steps);
  EXPECT_LT(final_loss, 0.25 * initial);

  torch::NoGradGuard no_grad;
  model->eval();
  const auto rewards = model->forward(data.windows).rewards().flatten(1);
  const auto chosen = rewards.gather(1, data.primitive.view({-1, 1})).squeeze(1);
  const double accuracy = ((chosen > 0.5).to(torch::kFloat) == data.reward).to(torch::kFloat).mean().item<double>();
  EXPECT_GT(accuracy, 0.95);
}

TEST(ManipulationModelHandle, CloneIsIndependentAndCopyWeightsMakesTheSameNetwork) {
  ManipulationModelHandle original = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 2);
  randomize_batch_norm(torch_module(original));
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> depth(0.0f, 1.0f);
  std::vector<float> windows(4 * 32 * 32);
  for (float& w : windows) w = depth(rng);
  const auto before = original.predict_windows(windows).rewards;

  ManipulationModelHandle copy = original.clone();
  EXPECT_EQ(copy.predict_windows(windows).rewards, before);
  EXPECT_FALSE(torch_module(copy)->is_training());
  {
    torch::NoGradGuard no_grad;
    for (auto& p : torch_module(copy)->parameters()) p.add_(0.05);
  }
  const auto changed = copy.predict_windows(windows).rewards;
  EXPECT_NE(changed, before);
  EXPECT_EQ(original.predict_windows(windows).rewards, before) << "the clone shares nothing with the original";

  const ManipulationModelHandle shared = original;  // copies of a handle see the copied weights
  original.copy_weights_from(copy);
  EXPECT_EQ(shared.predict_windows(windows).rewards, changed);

  ManipulationModelConfig other = ManipulationModelConfig::tiny();
  other.conv_channels[0] += 1;
  try {
    original.copy_weights_from(ManipulationModelHandle::create(other, 2));
    ADD_FAILURE() << "copied weights between different configs";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("conv"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ManipulationModelHandle().clone(), std::logic_error);
}

TEST(ManipulationModel, LossUsesOnlyTheExecutedChannel) {
  torch::manual_seed(6);
  const auto logits = torch::zeros({4, 6, 1, 1}, torch::requires_grad());
  const auto type_logits = torch::zeros({4, 3, 1, 1}, torch::requires_grad());
  const auto primitive = torch::tensor({0, 3, 4, 5}, torch::kLong);
  const auto reward = torch::tensor({1.0f, 0.0f, 0.7f, 0.0f});
  const auto type = torch::tensor({1, 0, -1, -1}, torch::kLong);
  const auto loss = manipulation_loss({logits, type_logits}, primitive, reward, type);
  EXPECT_NEAR(loss.reward.item<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(loss.type.item<double>(), std::log(3.0), 1e-6);
  loss.total.backward();
  // Exactly one channel per sample gets a gradient: the executed primitive's.
  const auto grad = logits.grad().flatten(1);
  EXPECT_EQ((grad != 0).sum().item<int64_t>(), 4);
  for (int n = 0; n < 4; ++n) EXPECT_NE(grad[n][primitive[n].item<int64_t>()].item<float>(), 0.0f) << n;
  EXPECT_EQ(type_logits.grad()[2].abs().sum().item<float>(), 0.0f);  // shifts have no type label
  // No labelled sample: the type loss is 0, not NaN.
  const auto unlabelled = manipulation_loss({logits, type_logits}, primitive, reward, torch::full({4}, -1, torch::kLong));
  EXPECT_EQ(unlabelled.type.item<double>(), 0.0);
}

}  // namespace
}  // namespace pickahead
