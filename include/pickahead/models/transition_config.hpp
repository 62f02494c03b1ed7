#pragma once
// Configuration, metadata and input conventions of the transition model T (paper III-C; docs/transition.md):
// from the depth window around an action, the primitive and the reward, predict the window after the
// action. Three architectures share the data, the generator and the code paths:
//   bicycle  the original's variant of BicycleGAN: U-Net generator G(window, primitive, reward, z),
//            encoder E(after) -> (mu, logvar), two conditional PatchGAN discriminators (cVAE-GAN and
//            cLR-GAN branch), LSGAN losses;
//   pix2pix  G without a latent, one discriminator; samples come from dropout kept on at test time;
//   vae      a conditional VAE: the same G and E, trained with L1 + KL only (no discriminator).
// This header is LibTorch-free; the networks are in transition_model.hpp.
//
// Window: 64 x 64 px over 0.128 m (500 px/m), centred at the action and aligned with the gripper
// (crop_window at action_window_pose). Values in [-1, 1]: v = 2 (d_max - d) / (d_max - d_min) - 1, nearer
// is larger; no measurement is -1, like the 16-bit encoding's 0.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/models/model_metadata.hpp"

namespace pickahead {

inline constexpr int transition_window_px = 64;
inline constexpr double transition_window_side_m = 0.128;
// Conditioning channels besides z: the primitive one-hot and the reward.
inline constexpr int transition_condition_size = primitive_count + 1;

enum class TransitionArchitecture { bicycle, pix2pix, vae };
const NamedValues<TransitionArchitecture>& transition_architecture_names();
std::string to_string(TransitionArchitecture architecture);
// Throws ConfigError naming the value and the accepted names.
TransitionArchitecture transition_architecture_from_string(const std::string& name);

struct TransitionModelConfig {
  TransitionArchitecture architecture = TransitionArchitecture::bicycle;
  int latent_size = 8;          // nz (unused by pix2pix)
  // U-Net: `generator_levels` stride-2 convolutions take 64 px down to 64 / 2^levels; level i has
  // generator_width * min(2^i, 8) channels (pix2pix's rule). 16 and 6 levels (64 -> 1) train on 2 cores
  // (1.8 M parameters; the paper's width 64 is 16 times the cost).
  int generator_width = 16;
  int generator_levels = 6;
  // Inject the condition (primitive, reward, z) into every encoder level of the U-Net, as the reference
  // BicycleGAN's G_Unet_add_all does: with the input only, G learns to ignore z.
  bool condition_every_level = true;
  // Dropout after every decoder block but the output. Pix2Pix needs it (its only source of samples).
  double dropout = 0.0;
  int encoder_width = 16;       // E: 4 stride-2 convolutions (64 -> 4), then mean pooling and 2 linear heads
  int discriminator_width = 16; // PatchGAN (70 x 70 style, 3 layers): 64 px -> 14 x 14 patch scores
  double depth_min_m = 0.22;    // the value range of the window encoding (the camera's range)
  double depth_max_m = 0.41;

  bool uses_latent() const { return architecture != TransitionArchitecture::pix2pix; }
  bool uses_discriminator() const { return architecture != TransitionArchitecture::vae; }
  // Input channels of G: before window, primitive one-hot, reward, and z when used.
  int generator_condition_size() const { return transition_condition_size + (uses_latent() ? latent_size : 0); }

  // Every field with its JSON name and range.
  static const ConfigSchema<TransitionModelConfig>& schema();
  // Absent fields keep their values, then validates.
  void read(ConfigReader& reader);
  static TransitionModelConfig from_json(const nlohmann::json& json);
  nlohmann::json to_json() const;
  // Throws ConfigError naming the field when a value is out of its range or the fields disagree.
  void validate() const;
  // The defaults of an architecture (pix2pix: dropout 0.5).
  static TransitionModelConfig defaults(TransitionArchitecture architecture);
  // Tiny widths for tests (seconds to train), same geometry.
  static TransitionModelConfig tiny(TransitionArchitecture architecture);

  bool operator==(const TransitionModelConfig&) const = default;
};

// Stored with every saved transition model.
using TransitionMetadata = SavedModelMetadata<TransitionModelConfig>;

// Depth (m, 0 = no measurement) <-> window value in [-1, 1].
float transition_value(float depth_m, double depth_min_m, double depth_max_m);
// Values at or below no_measurement_value decode to 0 (no measurement): the model's "-1" is never
// exact, and nothing real is that far (the bin floor is at 0.35 m, value -0.37).
inline constexpr float transition_no_measurement_value = -0.95f;
float depth_of_transition_value(float value, double depth_min_m, double depth_max_m);
void to_transition_values(std::vector<float>& depths, const TransitionModelConfig& config);
void to_depths(std::vector<float>& values, const TransitionModelConfig& config);

}  // namespace pickahead
