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
//
// Fewer cells. M is a valid convolution network: cell (v, u) depends only on canvas pixels 2u .. 2u + 30
// and 2v .. 2v + 30, so a block of cells is computed exactly from the sub-canvas that covers their windows
// (same sample points; equal up to float rounding). The policy needs only the cells whose centre is in
// the bin (cells_in_bin), and after a change of the image only the cells whose window sees a changed
// pixel (changed_pixels, cells_seeing): RewardMapCache keeps the maps of the last image and recomputes
// just those.

#include <cstdint>
#include <vector>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/robot.hpp"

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

// A block of one rotation's cells: rows [v_begin, v_end) x columns [u_begin, u_end).
struct CellBlock {
  int v_begin = 0;
  int v_end = 0;
  int u_begin = 0;
  int u_end = 0;

  bool empty() const { return v_end <= v_begin || u_end <= u_begin; }
  int rows() const { return empty() ? 0 : v_end - v_begin; }
  int cols() const { return empty() ? 0 : u_end - u_begin; }
  std::size_t cells() const { return static_cast<std::size_t>(rows()) * static_cast<std::size_t>(cols()); }
  bool contains(int v, int u) const { return v >= v_begin && v < v_end && u >= u_begin && u < u_end; }
  bool operator==(const CellBlock&) const = default;
};
// One block per rotation.
using CellBlocks = std::vector<CellBlock>;

// Every cell of the maps, per rotation.
CellBlocks all_cell_blocks(const RewardMapGeometry& geometry);
// Per rotation the smallest block holding every cell whose centre lies in the bin
// (BinGeometry::contains_xy of RewardMapGeometry::pose, the policy's valid cells), grown by
// margin_cells on each side and clipped to the maps; empty where no centre is in the bin.
CellBlocks cells_in_bin(const RewardMapGeometry& geometry, const OrthographicImage& image, const BinGeometry& bin,
                        int margin_cells = 0);
// Cells in both blocks, per rotation.
CellBlocks intersect(const CellBlocks& a, const CellBlocks& b);
std::size_t cell_count(const CellBlocks& blocks);

// Image pixels [u_begin, u_end) x [v_begin, v_end).
struct PixelBox {
  int u_begin = 0;
  int u_end = 0;
  int v_begin = 0;
  int v_end = 0;
  bool empty() const { return u_end <= u_begin || v_end <= v_begin; }
};
// The pixels whose depth differs (exactly) between two images of the same size: per image row with a
// change, the box from its first to its last changed pixel; none when the images are equal. Throws
// std::invalid_argument for images of different sizes.
std::vector<PixelBox> changed_pixels(const OrthographicImage& before, const OrthographicImage& after);
// Per rotation the block of cells whose window may see a pixel of `boxes` (conservative: a canvas pixel
// counts when its footprint comes within one pixel of a box's bounding box in the canvas frame); empty
// blocks where none does.
CellBlocks cells_seeing(const RewardMapGeometry& geometry, const OrthographicImage& image,
                        const std::vector<PixelBox>& boxes);
// At one rotation, the block of cells whose window may see the bounding box of `points` (image-plane
// points; canvas pixels whose footprint comes within one pixel of it count); empty when none does.
CellBlock cells_seeing_points(const RewardMapGeometry& geometry, int rotation, const std::vector<ImagePoint>& points);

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
  // Per rotation the cells that hold M's output; every other cell is 0 (reward and type probabilities).
  CellBlocks computed;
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

// Only the cells of `cells` (one block per rotation; the others are 0): the same values as
// compute_reward_maps there, up to float rounding, for the cost of the sub-canvases that cover them.
RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config, const CellBlocks& cells);
// Recomputes the cells of `cells` in `maps` on `image` (whose geometry must be maps.geometry's); each block
// must lie within maps.computed. Timing: of this recomputation.
void recompute_cells(RewardMaps& maps, const ManipulationModelHandle& model, const OrthographicImage& image,
                     const RewardMapConfig& config, const CellBlocks& cells);

// The maps of the last image, updated where the next image differs from it: the maps of a sequence of
// images that change in small regions (a patched prediction, a grasp in a still scene) cost only the
// cells whose window sees a changed pixel. The result equals compute_reward_maps(model, image, config,
// region) up to float rounding. Everything else that the maps depend on (the model's weights, the config,
// the region, the image's size, pixel density, depth range and camera pose) invalidates the cache.
class RewardMapCache {
 public:
  struct Update {
    bool full = false;             // computed from scratch (nothing cached, or the cache did not fit)
    std::size_t recomputed = 0;    // cells computed by this call, over the rotations
    std::size_t region_cells = 0;  // cells of the region
  };

  const RewardMaps& compute(const ManipulationModelHandle& model, const OrthographicImage& image,
                            const RewardMapConfig& config, const CellBlocks& region);
  const RewardMaps& maps() const { return maps_; }
  const Update& last_update() const { return update_; }
  void clear();

 private:
  bool fits(const ManipulationModelHandle& model, const OrthographicImage& image, const RewardMapConfig& config,
            const CellBlocks& region) const;

  RewardMaps maps_;
  OrthographicImage image_;  // the image maps_ belong to
  RewardMapConfig config_;
  CellBlocks region_;
  ManipulationModelHandle model_;      // the module the maps came from (kept, so that its identity holds)
  std::int64_t weights_version_ = -1;  // sum of the version counters of its parameters and buffers
  Update update_;
};

// The model's input for each rotation: [R, N, N] normalised canvases, row-major (for gradient and
// uncertainty computations that need the same input).
std::vector<float> reward_map_input(const OrthographicImage& image, const RewardMapGeometry& geometry,
                                    const ManipulationModelConfig& model, const RewardMapConfig& config);

// The action of a map cell in the world, z from action_height for its primitive.
Action map_action(const RewardMapGeometry& geometry, const OrthographicImage& image, const MapIndex& index,
                  int bin_index, const ActionHeightRule& rule = {});

}  // namespace pickahead
