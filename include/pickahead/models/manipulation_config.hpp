#pragma once
// Configuration, metadata and input conventions of the manipulation model M (docs/architecture.md; the original
// implementation's "types" model). This header is LibTorch-free; the network itself is in
// manipulation_model.hpp (LibTorch) and behind ManipulationModelHandle (manipulation_model_handle.hpp).
//
// Architecture (every convolution "valid", i.e. without padding):
//   input 1 x 32 x 32 depth window covering window_side_m = 0.10 m (320 px/m), values in [0, 1]
//   conv 32 k5, 32 k3, 48 k3, 48 k3, 48 k3 stride 2, 64 k3, 64 k3, 64 k3, 96 k3, 96 k2
//   (each followed by LeakyReLU, BatchNorm, Dropout)   -> 1 x 1
//   optional 1x1 conv block of hidden_channels (96; the original has it, set 0 to drop it)
//   1x1 heads: 6 reward logits (sigmoid: one reward per primitive) and 3 type logits
//   (fail / one object / two or more).
// Sizes: 32 -k5-> 28 -k3-> 26 -> 24 -> 22 -k3 s2-> 10 -k3-> 8 -> 6 -> 4 -> 2 -k2-> 1, so the kernel sizes
// of the design need no change. The stride-2 layer sees 22 columns but uses only 21 of them
// ((22 - 3) / 2 is 9.5, rounded down), so the receptive field of an output is 31 x 31 px: the last row
// and column of a 32 x 32 window do not influence it. Applied to a larger image the network yields a
// map with stride 2 px (6.25 mm at 320 px/m); output (v, u) is the window whose top-left pixel is
// (2u, 2v). An input of N px gives floor((N - 31) / 2) + 1 outputs per axis.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/models/model_metadata.hpp"

namespace pickahead {

// Fixed by the architecture (changing them would break the 32 -> 1 reduction).
inline constexpr int manipulation_window_px = 32;
inline constexpr int manipulation_conv_layers = 10;
inline constexpr std::array<int, manipulation_conv_layers> manipulation_kernel_sizes = {5, 3, 3, 3, 3, 3, 3, 3, 3, 2};
inline constexpr int manipulation_strided_layer = 4;  // 0-based index of the only stride-2 convolution
inline constexpr int manipulation_map_stride_px = 2;  // spacing of the fully convolutional output, input px
inline constexpr int manipulation_receptive_field_px = 31;
inline constexpr int manipulation_type_count = 3;

// Classes of the type head.
enum class GraspType : std::uint8_t {
  fail = 0,         // nothing held (reward 0)
  one_object = 1,   // one object held
  two_or_more = 2,  // final opening above the two-object threshold
};

struct ManipulationModelConfig {
  // Output channels of the ten valid convolutions (kernel sizes in manipulation_kernel_sizes).
  std::array<int, manipulation_conv_layers> conv_channels = {32, 32, 48, 48, 48, 64, 64, 64, 96, 96};
  // The original's extra 1x1 conv block (with LeakyReLU, BatchNorm, Dropout) before the heads; 0 = none.
  int hidden_channels = 96;
  double dropout = 0.4;             // dropout rate after every block (the original's 0.4)
  double leaky_relu_slope = 0.3;    // negative slope (Keras' LeakyReLU default, used by the original)
  // Weight of the new batch in the running statistics (PyTorch convention). The original (Keras 0.99)
  // is 0.01 here, which needs thousands of steps before eval mode is usable; PyTorch's default:
  double batch_norm_momentum = 0.1;
  double batch_norm_eps = 1e-3;     // Keras' BatchNormalization default
  double window_side_m = 0.10;      // metric side of the 32 px input window: 320 px/m
  // Input normalisation: value = (depth_max_m - d) / (depth_max_m - depth_min_m), clamped to [0, 1],
  // 0 for no measurement. With the camera's default range (0.22-0.41 m) this is exactly the 16-bit
  // image encoding divided by 65535, as the original fed its network.
  double depth_min_m = 0.22;
  double depth_max_m = 0.41;

  double pixel_density() const { return manipulation_window_px / window_side_m; }  // px per m

  // Every field with its JSON name and range; the channels are a nested object
  // {"conv_channels": {"conv1": 32, ..., "conv10": 96}}.
  static const ConfigSchema<ManipulationModelConfig>& schema();
  // Reads the fields of a JSON object (absent fields keep their values), then validates.
  void read(ConfigReader& reader);
  static ManipulationModelConfig from_json(const nlohmann::json& json);
  nlohmann::json to_json() const;
  // Throws ConfigError naming the field when a value is out of its range, or the depth range is empty
  // (done by read() as well).
  void validate() const;
  // A small network for tests (4-8 channels), same geometry.
  static ManipulationModelConfig tiny();

  bool operator==(const ManipulationModelConfig&) const = default;
};

// Stored with every saved manipulation model.
using ModelMetadata = SavedModelMetadata<ManipulationModelConfig>;

// The model's input value of one depth (m from the camera), see ManipulationModelConfig.
float normalized_depth(float depth_m, double depth_min_m, double depth_max_m);
// In place over a window (or any image) of depths.
void normalize_depths(std::vector<float>& depths, const ManipulationModelConfig& config);

// Type label of an executed action for the type head: -1 for shifts (no label: they grasp nothing),
// 0 when the grasp failed (reward < 0.5), 2 when it took two or more objects, else 1. "Two or more" is
// by default the count that the simulation knows (objects that came to rest in the other bin); a robot
// without that count uses the paper's rule, a final opening above 4 cm. (The old rule, above 3.5 cm,
// also labelled one 2.5 cm cube held across its diagonal, 3.54 cm, as two.)
enum class TypeLabelSource { object_count, opening };
struct TypeLabelRule {
  TypeLabelSource source = TypeLabelSource::object_count;
  double two_or_more_opening_m = 0.04;  // with TypeLabelSource::opening
};
int grasp_type_label(Primitive primitive, const Outcome& outcome, const TypeLabelRule& rule = {});

}  // namespace pickahead
