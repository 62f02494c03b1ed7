#include "pickahead/models/transition_config.hpp"

#include <algorithm>
#include <stdexcept>

namespace pickahead {

namespace {

// Sanity bounds when reading a config (not tuning advice).
constexpr int max_width = 512;
constexpr int max_latent_size = 256;
constexpr double max_depth_m = 5.0;

}  // namespace

const NamedValues<TransitionArchitecture>& transition_architecture_names() {
  static const NamedValues<TransitionArchitecture> names("transition architecture",
                                                         {{TransitionArchitecture::bicycle, "bicycle"},
                                                          {TransitionArchitecture::pix2pix, "pix2pix"},
                                                          {TransitionArchitecture::vae, "vae"}});
  return names;
}

std::string to_string(TransitionArchitecture architecture) { return transition_architecture_names().name(architecture); }

TransitionArchitecture transition_architecture_from_string(const std::string& name) {
  try {
    return transition_architecture_names().parse(name);
  } catch (const std::invalid_argument& error) {
    throw ConfigError(std::string("transition_model.architecture: ") + error.what());
  }
}

const ConfigSchema<TransitionModelConfig>& TransitionModelConfig::schema() {
  using C = TransitionModelConfig;
  static const auto schema =
      ConfigSchema<C>()
          .choice("architecture", &C::architecture, transition_architecture_names(), "bicycle, pix2pix or vae")
          .field("latent_size", &C::latent_size, 1, max_latent_size, "nz (unused by pix2pix)")
          .field("generator_width", &C::generator_width, 1, max_width, "channels of the U-Net's first level")
          // 64 px halves `levels` times; 6 levels reach 1 x 1.
          .field("generator_levels", &C::generator_levels, 2, 6, "stride-2 convolutions of the U-Net")
          .field("condition_every_level", &C::condition_every_level, "condition every encoder level of G")
          .field("dropout", &C::dropout, 0.0, 0.95, "after every decoder block but the output")
          .field("encoder_width", &C::encoder_width, 1, max_width, "channels of E's first convolution")
          .field("discriminator_width", &C::discriminator_width, 1, max_width, "channels of D's first convolution")
          .field("depth_min_m", &C::depth_min_m, 1e-3, max_depth_m, "depth of window value 1")
          .field("depth_max_m", &C::depth_max_m, 1e-3, max_depth_m, "depth of window value -1");
  return schema;
}

void TransitionModelConfig::read(ConfigReader& reader) {
  schema().read(reader, *this);
  validate();
}

TransitionModelConfig TransitionModelConfig::from_json(const nlohmann::json& json) {
  TransitionModelConfig config;
  if (json.is_object() && json.contains("architecture") && json.at("architecture").is_string()) {
    config = defaults(transition_architecture_from_string(json.at("architecture").get<std::string>()));
  }
  return read_config(json, "transition_model", config);
}

nlohmann::json TransitionModelConfig::to_json() const { return schema().to_json(*this); }

void TransitionModelConfig::validate() const {
  schema().check_ranges(*this, "transition_model");
  if (depth_min_m >= depth_max_m) {
    throw ConfigError("transition_model.depth_min_m = " + std::to_string(depth_min_m) +
                      " must be below transition_model.depth_max_m = " + std::to_string(depth_max_m));
  }
  if (architecture == TransitionArchitecture::pix2pix && dropout <= 0.0) {
    throw ConfigError("transition_model.dropout = 0 with architecture pix2pix: its samples come from dropout");
  }
}

TransitionModelConfig TransitionModelConfig::defaults(TransitionArchitecture architecture) {
  TransitionModelConfig config;
  config.architecture = architecture;
  if (architecture == TransitionArchitecture::pix2pix) config.dropout = 0.5;  // pix2pix's rate
  return config;
}

TransitionModelConfig TransitionModelConfig::tiny(TransitionArchitecture architecture) {
  TransitionModelConfig config = defaults(architecture);
  config.latent_size = 4;
  config.generator_width = 4;
  config.generator_levels = 4;
  config.encoder_width = 4;
  config.discriminator_width = 4;
  return config;
}

float transition_value(float depth_m, double depth_min_m, double depth_max_m) {
  if (!(depth_m > 0.0f)) return -1.0f;
  const double unit = std::clamp((depth_max_m - depth_m) / (depth_max_m - depth_min_m), 0.0, 1.0);
  return static_cast<float>(2.0 * unit - 1.0);
}

float depth_of_transition_value(float value, double depth_min_m, double depth_max_m) {
  if (!(value > transition_no_measurement_value)) return 0.0f;
  const double unit = (std::min(value, 1.0f) + 1.0) / 2.0;
  return static_cast<float>(depth_max_m - unit * (depth_max_m - depth_min_m));
}

void to_transition_values(std::vector<float>& depths, const TransitionModelConfig& config) {
  for (float& d : depths) d = transition_value(d, config.depth_min_m, config.depth_max_m);
}

void to_depths(std::vector<float>& values, const TransitionModelConfig& config) {
  for (float& v : values) v = depth_of_transition_value(v, config.depth_min_m, config.depth_max_m);
}

}  // namespace pickahead
