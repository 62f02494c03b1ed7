// The model files in models/ (written before M and T shared their file code) still load, with their
// metadata, and give the outputs recorded from them (identical with 1 and 2 threads on the machine
// that recorded them; the tolerance leaves room for other BLAS kernels).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead {
namespace {

const std::string models_dir = PICKAHEAD_MODELS_DIR;
constexpr float tolerance = 1e-5f;

// Deterministic windows with structure: a ramp and a bright square, shifted per window.
std::vector<float> test_windows(int count, int side, float lo, float hi) {
  std::vector<float> values(static_cast<std::size_t>(count * side * side));
  for (int n = 0; n < count; ++n) {
    for (int v = 0; v < side; ++v) {
      for (int u = 0; u < side; ++u) {
        const bool square = std::abs(u - side / 2 - n) < side / 6 && std::abs(v - side / 2) < side / 5;
        const float t = square ? 0.9f : 0.3f * static_cast<float>(u + v) / static_cast<float>(2 * side);
        values[static_cast<std::size_t>((n * side + v) * side + u)] = lo + (hi - lo) * t;
      }
    }
  }
  return values;
}

void expect_near_all(const std::vector<float>& actual, const std::vector<float>& expected, const std::string& what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  for (std::size_t k = 0; k < actual.size(); ++k) EXPECT_NEAR(actual[k], expected[k], tolerance) << what << " " << k;
}

TEST(ShippedModels, ManipulationModelLoadsWithItsMetadataAndOutputs) {
  const std::string path = models_dir + "/manipulation.pt";
  const ManipulationModelHandle model = ManipulationModelHandle::load(path);
  ManipulationModelConfig expected;  // models/manipulation-small.json
  expected.conv_channels = {16, 16, 24, 24, 24, 32, 32, 32, 48, 48};
  expected.hidden_channels = 48;
  EXPECT_EQ(model.config(), expected);
  const ModelMetadata& metadata = model.metadata();
  EXPECT_EQ(metadata.config, expected);
  EXPECT_EQ(metadata.dataset_id, "data/mixed-3.db");
  EXPECT_EQ(metadata.created_at, "2026-12-15T02:46:00Z");
  EXPECT_EQ(metadata.training_command, "pickahead collect (periodic retraining)");
  EXPECT_EQ(metadata.extra.at("retrainings"), 7);
  EXPECT_EQ(read_model_metadata(path).created_at, metadata.created_at);

  const WindowPrediction p = model.predict_windows(test_windows(3, manipulation_window_px, 0.0f, 1.0f));
  expect_near_all(p.rewards,
                  {0.163629204f, 0.869027972f, 0.984656513f, 0.968804598f, 0.000520751462f, 0.00137634762f,
                   0.161532953f, 0.821683168f, 0.975925326f, 0.94901967f,  0.000734677131f, 0.00202487549f,
                   0.129013583f, 0.678445041f, 0.939034462f, 0.864638269f, 0.00106039189f,  0.0028918942f},
                  "rewards");
  expect_near_all(p.types,
                  {0.0119593795f, 0.987325191f, 0.000715512724f, 0.0197233651f, 0.979009867f, 0.0012666845f,
                   0.0512523055f, 0.946926594f, 0.00182098115f},
                  "types");
}

struct ShippedTransition {
  TransitionArchitecture architecture;
  const char* created_at;
  const char* dataset_id;
  std::vector<float> outputs;  // every 613th value of the two generated windows
};

TEST(ShippedModels, TransitionModelsLoadWithTheirMetadataAndOutputs) {
  const std::vector<ShippedTransition> shipped = {
      // Fine-tuned on the greedy collections (models/transition.md).
      {TransitionArchitecture::bicycle, "2026-12-16T20:08:33Z", "/work/data/t-mixed.db + /work/data/t-blocks.db",
       {-0.928875089f, -0.731052399f, -0.914078593f, -0.621201277f, -0.707355142f, -0.508891582f, -0.532364428f,
        -0.999084651f, -0.717302799f, -0.865986466f, -0.610501051f, -0.750366628f, -0.489934087f, -0.515797794f}},
      {TransitionArchitecture::pix2pix, "2026-12-14T21:39:05Z", "data/mixed-1.db",
       {-0.990173399f, -0.999613523f, -0.99989295f, -0.996766925f, -0.888746619f, -0.632946253f, -0.782741785f, -1.0f,
        -0.975571752f, -0.996843815f, -0.758972228f, -0.199854955f, -0.608766615f, -0.757096887f}},
      {TransitionArchitecture::vae, "2026-12-14T21:35:23Z", "data/mixed-1.db",
       {-0.898943424f, -0.694450617f, -0.848772705f, -0.607723355f, -0.768309593f, -0.503462076f, -0.559354126f,
        -0.997560561f, -0.674825549f, -0.83248657f, -0.608983457f, -0.389096916f, -0.486590236f, -0.537211597f}},
  };
  for (const ShippedTransition& s : shipped) {
    const std::string name = to_string(s.architecture);
    const std::string path = models_dir + "/transition-" + name + ".pt";
    const TransitionModelHandle model = TransitionModelHandle::load(path, s.architecture);
    TransitionModelConfig expected = TransitionModelConfig::defaults(s.architecture);
    EXPECT_EQ(model.config(), expected) << name;
    EXPECT_EQ(model.metadata().config, expected) << name;
    EXPECT_EQ(model.metadata().dataset_id, s.dataset_id) << name;
    EXPECT_EQ(model.metadata().created_at, s.created_at) << name;
    EXPECT_TRUE(model.metadata().extra.contains("training")) << name;
    EXPECT_EQ(read_transition_metadata(path).created_at, s.created_at) << name;

    TransitionBatch batch;
    batch.before = test_windows(2, transition_window_px, -1.0f, 1.0f);
    batch.primitive = {0, 4};
    batch.reward = {1.0f, 0.0f};
    if (model.config().uses_latent()) {
      for (int k = 0; k < 2 * model.config().latent_size; ++k) batch.z.push_back(0.25f * static_cast<float>(k % 5) - 0.5f);
    }
    const std::vector<float> out = model.generate(batch);
    std::vector<float> some;
    for (std::size_t k = 0; k < out.size(); k += 613) some.push_back(out[k]);
    expect_near_all(some, s.outputs, name);
  }
}

}  // namespace
}  // namespace pickahead
