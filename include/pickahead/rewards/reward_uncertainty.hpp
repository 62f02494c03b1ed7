#pragma once
// Uncertainty of every action of the reward maps (paper eq. 6 and 8; docs/transition.md, "sigma_a"):
//   sigma_a^2 = sum_ij (d psi_a / d s_ij)^2 Sigma^2_ij,
// with psi_a the sigmoid reward of map cell a (rotation, primitive, v, u) and the gradient of THAT cell's
// output with respect to its own input window (not the gradient of a sum over cells). LibTorch-free header.
//
// Conventions.
//  - Input: a pixel-wise depth variance image Sigma^2 of the depth image's geometry (m^2, row-major,
//    width x height; 0 where the depth is measured, non-zero where predicted windows were patched in).
//  - M sees canvases resampled at 320 px/m by crop_window (area mean) and normalised as
//    x = (d_max - d) / (d_max - d_min) (the model config's range). The variance of a canvas pixel is the
//    area mean of Sigma^2 over its footprint times 1 / (d_max - d_min)^2. Taking the mean of the variances
//    (not the variance of the mean, which is smaller by the number of independent pixels) treats the
//    image pixels inside one canvas pixel as fully correlated: conservative, and right for predictions,
//    which come from a window coarser (500 px/m) than the image. Missing depth and the clamp to [0, 1]
//    are ignored (conservative too). Sigma^2 is resampled with the same crop_window and sample points
//    as the depth; variance outside the image is 0.
//  - Output variances are in reward^2 (of the sigmoid reward), in the reward-map layout
//    [R, 6, rows, cols] of RewardMaps::offset(rotation, channel, primitive_count, v, u).
//  - Every computation has eval-mode semantics (running BatchNorm statistics, no dropout) whatever the
//    module's mode. A cell whose window sees no variance has sigma_a^2 = 0 exactly and costs nothing.
//
// Methods (each measured against the brute force in tests/agent/test_reward_uncertainty.cpp):
//  - reward_variance_exact: exact per-window gradients for a list of cells, as one batch.
//  - lower_confidence_bound_choice: the eq. 8 choice, provably the exact one, from exact sigma_a of the
//    few cells with the largest psi only.
//  - reward_variance_estimate: all cells at once, fully convolutionally, unbiased, from S random probes
//    (relative standard deviation of one cell's estimate at most sqrt(2 / S)).
//  - reward_variance_shortcut: the original implementation's shortcut, a baseline only.
//  - reward_variance_literal: eq. 8's |dM/ds| Sigma as written (absolute gradients times standard
//    deviations, summed, then squared), to compare with eq. 6.
//  - reward_variance_brute_force: one crop, forward and backward per cell, the reference.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

struct RewardUncertaintyConfig {
  int probes = 8;               // S: Rademacher probes of reward_variance_estimate (one batched pass)
  std::uint64_t seed = 1;       // of the probe signs (deterministic, independent of LibTorch's generator)
  int initial_candidates = 16;  // K at the start of lower_confidence_bound_choice (doubled until proven)
};

struct RewardVarianceTiming {
  double resample_ms = 0.0;  // crop_window of depth and variance (and normalisation)
  double network_ms = 0.0;   // the passes through M
  double total_ms = 0.0;
};

// sigma_a^2 of every cell, in the layout of the reward maps of the same image and RewardMapConfig.
struct RewardVarianceMaps {
  RewardMapGeometry geometry;
  std::vector<float> variance;  // [R, 6, rows, cols], reward^2
  // Cells whose window sees non-zero variance (the only ones computed; all others are exactly 0), in
  // cells per rotation summed over the rotations.
  std::size_t active_cells = 0;
  RewardVarianceTiming timing;

  std::size_t offset(int rotation, int channel, int v, int u) const {
    return ((static_cast<std::size_t>(rotation) * primitive_count + static_cast<std::size_t>(channel)) *
                static_cast<std::size_t>(geometry.rows) +
            static_cast<std::size_t>(v)) *
               static_cast<std::size_t>(geometry.cols) +
           static_cast<std::size_t>(u);
  }
  float at(const MapIndex& i) const { return variance[offset(i.rotation, index_of(i.primitive), i.v, i.u)]; }
};

// The canvas-pixel variance of one crop (normalised input units^2, row-major size_px x size_px): the
// convention of the header comment. Throws std::invalid_argument when `variance` does not have the
// image's size or holds a negative or non-finite value.
std::vector<float> input_variance_window(const OrthographicImage& image, const std::vector<float>& variance,
                                         const WindowPose& pose, double side_m, int size_px,
                                         const ManipulationModelConfig& model);

// (a) Exact sigma_a^2 of `cells` (one value per cell, in order): each cell's 32 x 32 window cropped at its
// window pose, all of them as one batch, one backward pass of the sum over the batch of each window's own
// primitive reward; batch elements are independent in eval mode, so this is each window's exact gradient.
// Cells whose window sees no variance are 0 without a pass. Throws std::invalid_argument naming a cell
// outside the maps of this image and config.
std::vector<float> reward_variance_exact(const ManipulationModelHandle& model, const RewardMapGeometry& geometry,
                                         const OrthographicImage& image, const std::vector<float>& variance,
                                         const RewardMapConfig& config, const std::vector<MapIndex>& cells);
// The same with the geometry compute_reward_maps uses for this image and config.
std::vector<float> reward_variance_exact(const ManipulationModelHandle& model, const OrthographicImage& image,
                                         const std::vector<float>& variance, const RewardMapConfig& config,
                                         const std::vector<MapIndex>& cells);

// (f) Eq. 8 read literally, sigma_a = |d psi_a / d s| Sigma = sum_ij |g_ij| Sigma_ij with g the cell's own
// window gradient (as in reward_variance_exact) and Sigma the canvas standard deviation: the sigma_a of
// pixel errors fully correlated in the gradient's signs, never below eq. 6's (sum |g| Sigma)^2 >=
// sum g^2 Sigma^2. Returned squared (reward^2), to compare with the other forms. Throws as
// reward_variance_exact.
std::vector<float> reward_variance_literal(const ManipulationModelHandle& model, const RewardMapGeometry& geometry,
                                           const OrthographicImage& image, const std::vector<float>& variance,
                                           const RewardMapConfig& config, const std::vector<MapIndex>& cells);

// (e) The reference: like reward_variance_exact, but one crop, one forward and one backward per cell.
std::vector<float> reward_variance_brute_force(const ManipulationModelHandle& model, const OrthographicImage& image,
                                               const std::vector<float>& variance, const RewardMapConfig& config,
                                               const std::vector<MapIndex>& cells);

// (b) The policy of eq. 8: argmax over the cells of psi_a - alpha sigma_a, psi and the geometry from
// `maps` (computed by compute_reward_maps on the same image and config). Since psi - alpha sigma <= psi, only cells with
// psi above the best lower bound can win: sigma_a is computed exactly for the K cells of largest psi,
// K doubled from config.initial_candidates until the largest psi left out is not above the best lower
// bound among the K. The result is then the exact argmax (ties: the larger psi, then the map order).
// `allowed` (optional, the maps' layout [R, 6, rows, cols], non-zero = candidate) restricts the cells,
// e.g. to the policy's valid actions. Throws std::invalid_argument for alpha < 0, maps whose rewards do
// not fit their geometry, a wrong variance or mask size, or no allowed cell.
struct LowerBoundChoice {
  MapIndex index;
  float reward = 0.0f;      // psi of the chosen cell
  float sigma = 0.0f;       // its sigma_a (reward units, not squared)
  double lower_bound = 0.0; // psi - alpha sigma
  int evaluated = 0;        // cells whose sigma_a was settled (the final K, at most the allowed cells)
  int gradients = 0;        // of those, the cells that needed a backward pass (window sees variance)
  int rounds = 0;           // times K was grown, plus one
};
LowerBoundChoice lower_confidence_bound_choice(const RewardMaps& maps, const ManipulationModelHandle& model,
                                               const OrthographicImage& image, const std::vector<float>& variance,
                                               const RewardMapConfig& map_config, double alpha,
                                               const RewardUncertaintyConfig& config = {},
                                               const std::vector<std::uint8_t>* allowed = nullptr);

// (c) The fully convolutional estimator of sigma_a^2 for all cells. With s = Sigma ⊙ eps (Sigma the
// canvas standard deviation, eps random signs), E[(J s)^2] = sum J^2 Sigma^2 for every row of the
// Jacobian J of the map. M is piecewise linear up to the final sigmoid (valid convolutions, LeakyReLU,
// eval BatchNorm = affine, no dropout), so J s of all cells is one pass of the network linearised at the
// canvas (ManipulationModelImpl::reward_logit_jvp), times sigmoid'(logit). All probes and rotations run
// in one batched pass over a sub-canvas: the bounding box of the cells whose window sees variance.
// Unbiased; relative standard deviation of a cell at most sqrt(2 / S). Throws std::invalid_argument
// for probes < 1 or a wrong variance size.
RewardVarianceMaps reward_variance_estimate(const ManipulationModelHandle& model, const OrthographicImage& image,
                                            const std::vector<float>& variance, const RewardMapConfig& map_config,
                                            const RewardUncertaintyConfig& config = {});

// (d) Baseline, the original implementation's shortcut: G = gradient of the sum over all cells of one
// primitive's reward with respect to the canvas; sigma^2 = box filter of G^2 Sigma^2 over each cell's
// 31 x 31 receptive field (stride 2). G of a pixel sums the gradients of every window that sees it, so
// overlapping windows leak into each other's variance (cross terms of the square): not eq. 6.
RewardVarianceMaps reward_variance_shortcut(const ManipulationModelHandle& model, const OrthographicImage& image,
                                            const std::vector<float>& variance, const RewardMapConfig& map_config);
// The shortcut's values of `cells` only (one value per cell, in order), from one pass per rotation and
// one backward per primitive the cells ask for: equal to reward_variance_shortcut(...).at(cell), at a
// fraction of its cost. Throws std::invalid_argument naming a cell outside the maps.
std::vector<float> reward_variance_shortcut_at(const ManipulationModelHandle& model, const OrthographicImage& image,
                                               const std::vector<float>& variance, const RewardMapConfig& map_config,
                                               const std::vector<MapIndex>& cells);

}  // namespace pickahead
