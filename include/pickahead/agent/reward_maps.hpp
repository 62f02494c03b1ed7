#pragma once
// Reward maps psi[rotation, primitive, v, u]: the manipulation model M run fully convolutionally over a
// whole bin image at R rotations in one batched forward pass (docs/architecture.md). LibTorch-free header.
//
// Geometry. For rotation r the image is resampled (crop_window, area-correct) into a square canvas of
// N x N px at the model's pixel density rho (320 px/m), centred at the map centre (the image centre) and
// rotated by angle[r] (the WindowPose convention of orthographic_image.hpp: the canvas x axis is the
// gripper x axis, counter-clockwise by angle[r] from the image x axis). M on the canvas gives
// rows x cols outputs with N = 2 (cols - 1) + 32. Map cell (r, v, u) is the 32 px window whose top-left
// canvas pixel is (2u, 2v); its centre, the gripper position, has the window-frame offset
//   dx = (u - (cols - 1) / 2) * spacing,   dy = (v - (rows - 1) / 2) * spacing,   spacing = 2 / rho
// from the map centre, i.e. image-plane point center + (dx cos a + dy sin a, -dx sin a + dy cos a) with
// a = angle[r]. The window of side 0.10 m and 32 px cropped at WindowPose{that point, angle[r]} is exactly
// what M saw for that cell (same sample points; the test checks equality to 1e-4). In the world the
// gripper is at image.image_to_world(point) with yaw camera.a + angle[r]; z comes from action_height.

#include <cstdint>
#include <vector>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/robot/action_height.hpp"

namespace pickahead {

struct RewardMapConfig {
  int rotations = 16;           // R
  double max_angle_rad = 1.484; // angles linspace(-max, max, R) as the original (avoids a = 0); R = 1: {0}
  // Gripper centres covered, as the side of a square in the rotated frame, centred at the image centre.
  // 0 = every centre inside the image at every rotation (the largest rotated bounding box of the image).
  // Smaller regions cost proportionally less (the original covered 0.244 m).
  double region_side_m = 0.0;
  // Depth used for canvas pixels outside the image (crop_window's outside_depth_m); 0 = no measurement.
  double outside_depth_m = 0.0;

  static const ConfigSchema<RewardMapConfig>& schema();  // every field with its JSON name and range
  void read(ConfigReader& reader);
  nlohmann::json to_json() const;
};

std::vector<double> reward_map_angles(const RewardMapConfig& config);

struct MapIndex {
  int rotation = 0;
  Primitive primitive = Primitive::grasp_025;
  int v = 0;  // row
  int u = 0;  // column
};

struct RewardMapGeometry {
  std::vector<double> angles;  // per rotation, rad, relative to the image x axis
  int rows = 0;
  int cols = 0;
  int canvas_px = 0;           // N: side of the square canvas each rotation is resampled into
  double pixel_density = 0.0;  // rho of the canvas (the model's), px per m
  double spacing_m = 0.0;      // distance between neighbouring cells: stride / rho (6.25 mm)
  ImagePoint center;           // image-plane point of the map centre (and canvas centre)
  double window_side_m = 0.0;  // side of the window each cell sees

  int rotations() const { return static_cast<int>(angles.size()); }
  // Crop pose of cell (r, v, u): image-plane centre and angle, as in the header comment.
  WindowPose window_pose(int rotation, int v, int u) const;
  // The gripper pose of cell (r, v, u) in the world: x, y, yaw; z = 0 (see action).
  Pose pose(const OrthographicImage& image, int rotation, int v, int u) const;
  // The crop pose of each canvas.
  WindowPose canvas_pose(int rotation) const;
  double canvas_side_m() const { return canvas_px / pixel_density; }
};

// The geometry compute_reward_maps uses for this image, model config and map config.
RewardMapGeometry reward_map_geometry(const OrthographicImage& image, const ManipulationModelConfig& model,
                                      const RewardMapConfig& config);

struct RewardMapTiming {
  double resample_ms = 0.0;  // crop_window of the R canvases (parallel over rotations) + normalisation
  double forward_ms = 0.0;   // M on the batch [R, 1, N, N]
  double output_ms = 0.0;    // sigmoid / softmax and the copy out
  double total_ms = 0.0;
};

struct RewardMaps {
  RewardMapGeometry geometry;
  std::vector<float> rewards;  // [R, 6, rows, cols], sigmoid rewards, channel = index_of(Primitive)
  std::vector<float> types;    // [R, 3, rows, cols], type probabilities (GraspType order)
  RewardMapTiming timing;

  float reward(int rotation, Primitive primitive, int v, int u) const {
    return rewards[offset(rotation, index_of(primitive), primitive_count, v, u)];
  }
  float reward(const MapIndex& i) const { return reward(i.rotation, i.primitive, i.v, i.u); }
  float type_probability(int rotation, GraspType type, int v, int u) const {
    return types[offset(rotation, static_cast<int>(type), manipulation_type_count, v, u)];
  }
  std::size_t offset(int rotation, int channel, int channels, int v, int u) const {
    return ((static_cast<std::size_t>(rotation) * channels + static_cast<std::size_t>(channel)) * geometry.rows +
            static_cast<std::size_t>(v)) *
               geometry.cols +
           static_cast<std::size_t>(u);
  }
  // Maps of a geometry with every reward and type probability 0, e.g. to fill by hand.
  static RewardMaps zeros(const RewardMapGeometry& geometry);
};

// M over the image at every rotation of `config` in one batched forward pass (eval-mode semantics:
// running BatchNorm statistics, no dropout, whatever the module's mode).
RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config = {});

// The model's input for each rotation: [R, N, N] normalised canvases, row-major (for gradient and
// uncertainty computations that need the same input).
std::vector<float> reward_map_input(const OrthographicImage& image, const RewardMapGeometry& geometry,
                                    const ManipulationModelConfig& model, const RewardMapConfig& config);

// The action of a map cell in the world, z from action_height for its primitive.
Action map_action(const RewardMapGeometry& geometry, const OrthographicImage& image, const MapIndex& index,
                  int bin_index, const ActionHeightRule& rule = {});

}  // namespace pickahead
