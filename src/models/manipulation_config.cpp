#include "pickahead/models/manipulation_config.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pickahead {

namespace {

// Sanity bounds when reading a config (not tuning advice).
constexpr int max_channels = 1024;
constexpr double max_window_side_m = 1.0;
constexpr double max_depth_m = 5.0;

using ConvChannels = std::array<int, manipulation_conv_layers>;

// {"conv1": 32, ..., "conv10": 96}: named like the layers rather than a JSON array, so that a file can
// change one width.
const ConfigSchema<ConvChannels>& conv_channels_schema() {
  static const ConfigSchema<ConvChannels> schema = [] {
    ConfigSchema<ConvChannels> channels;
    for (std::size_t layer = 0; layer < manipulation_conv_layers; ++layer) {
      channels.field("conv" + std::to_string(layer + 1), [layer](auto& c) -> auto& { return c[layer]; }, 1,
                     max_channels, "output channels of convolution " + std::to_string(layer + 1));
    }
    return channels;
  }();
  return schema;
}

template <typename T>
std::string to_text(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

const ConfigSchema<ManipulationModelConfig>& ManipulationModelConfig::schema() {
  using C = ManipulationModelConfig;
  static const auto schema =
      ConfigSchema<C>()
          .object("conv_channels", &C::conv_channels, conv_channels_schema(), "output channels of the convolutions")
          .field("hidden_channels", &C::hidden_channels, 0, max_channels, "the extra 1x1 block, 0 = none")
          .field("dropout", &C::dropout, 0.0, 0.99, "dropout rate after every block")
          .field("leaky_relu_slope", &C::leaky_relu_slope, 0.0, 1.0, "negative slope of LeakyReLU")
          .field("batch_norm_momentum", &C::batch_norm_momentum, 0.0, 1.0, "weight of a new batch (PyTorch)")
          .field("batch_norm_eps", &C::batch_norm_eps, 1e-12, 1.0, "BatchNorm's epsilon")
          .field("window_side_m", &C::window_side_m, 1e-3, max_window_side_m, "side of the 32 px input window")
          .field("depth_min_m", &C::depth_min_m, 1e-3, max_depth_m, "depth of input value 1")
          .field("depth_max_m", &C::depth_max_m, 1e-3, max_depth_m, "depth of input value 0");
  return schema;
}

void ManipulationModelConfig::read(ConfigReader& reader) {
  schema().read(reader, *this);
  validate();
}

ManipulationModelConfig ManipulationModelConfig::from_json(const nlohmann::json& json) {
  return read_config<ManipulationModelConfig>(json, "model");
}

nlohmann::json ManipulationModelConfig::to_json() const { return schema().to_json(*this); }

void ManipulationModelConfig::validate() const {
  schema().check_ranges(*this, "model");
  if (!(depth_max_m > depth_min_m)) {
    throw ConfigError("model.depth_max_m (" + to_text(depth_max_m) + ") must be > model.depth_min_m (" +
                      to_text(depth_min_m) + ") > 0");
  }
}

ManipulationModelConfig ManipulationModelConfig::tiny() {
  ManipulationModelConfig config;
  config.conv_channels = {4, 4, 6, 6, 6, 8, 8, 8, 8, 8};
  config.hidden_channels = 8;
  return config;
}

float normalized_depth(float depth_m, double depth_min_m, double depth_max_m) {
  if (!(depth_m > 0.0f) || !std::isfinite(depth_m)) return 0.0f;  // no measurement
  const double value = (depth_max_m - depth_m) / (depth_max_m - depth_min_m);
  return static_cast<float>(std::clamp(value, 0.0, 1.0));
}

void normalize_depths(std::vector<float>& depths, const ManipulationModelConfig& config) {
  for (float& d : depths) d = normalized_depth(d, config.depth_min_m, config.depth_max_m);
}

int grasp_type_label(Primitive primitive, const Outcome& outcome, const TypeLabelRule& rule) {
  constexpr double success_reward = 0.5;  // grasp rewards are 0 or 1; anything from 0.5 counts as held
  if (is_shift(primitive)) return -1;
  if (outcome.reward < success_reward) return static_cast<int>(GraspType::fail);
  const bool several = rule.source == TypeLabelSource::object_count ? outcome.objects_moved_to_other_bin >= 2
                                                                     : outcome.final_opening_m > rule.two_or_more_opening_m;
  return static_cast<int>(several ? GraspType::two_or_more : GraspType::one_object);
}

}  // namespace pickahead
