// M on the reward maps' canvases: blocks of cells of several rotations batched into one forward pass.
#include "pickahead/rewards/reward_maps.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <stdexcept>

#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Blocks of several rotations run as one batch when padding them to the largest of them costs at most
// this fraction more canvas area than computing each alone (one forward per rotation pays a fixed cost
// per layer; padding pays FLOPs). Measured with BM_RewardMaps (bench/).
constexpr double max_batch_padding = 0.15;

std::string block_name(const CellBlock& b) {
  return "rows [" + std::to_string(b.v_begin) + ", " + std::to_string(b.v_end) + ") x columns [" +
         std::to_string(b.u_begin) + ", " + std::to_string(b.u_end) + ")";
}

// Sub-canvas pixels of n cells: 2 (n - 1) + 32.
int block_px(int cells) { return manipulation_map_stride_px * (cells - 1) + manipulation_window_px; }
double block_area(int rows, int cols) { return static_cast<double>(block_px(rows)) * block_px(cols); }

// Rotations whose blocks run as one batch, padded to `rows` x `cols` cells.
struct BlockBatch {
  std::vector<int> rotations;
  int rows = 0;
  int cols = 0;
};

// Greedy grouping, largest blocks first: a block joins the current batch while the padded area stays
// within max_batch_padding of the blocks' own.
std::vector<BlockBatch> batches_of(const CellBlocks& blocks) {
  std::vector<int> order;
  for (int r = 0; r < static_cast<int>(blocks.size()); ++r) {
    if (!blocks[static_cast<std::size_t>(r)].empty()) order.push_back(r);
  }
  const auto area = [&](int r) {
    const CellBlock& b = blocks[static_cast<std::size_t>(r)];
    return block_area(b.rows(), b.cols());
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area(a) > area(b); });
  std::vector<BlockBatch> batches;
  double own_area = 0.0;
  for (const int r : order) {
    const CellBlock& b = blocks[static_cast<std::size_t>(r)];
    if (!batches.empty()) {
      BlockBatch& last = batches.back();
      const int rows = std::max(last.rows, b.rows());
      const int cols = std::max(last.cols, b.cols());
      const double padded = block_area(rows, cols) * static_cast<double>(last.rotations.size() + 1);
      if (padded <= (1.0 + max_batch_padding) * (own_area + area(r))) {
        last.rotations.push_back(r);
        last.rows = rows;
        last.cols = cols;
        own_area += area(r);
        continue;
      }
    }
    batches.push_back({{r}, b.rows(), b.cols()});
    own_area = area(r);
  }
  return batches;
}

// M on the cells of `blocks` (one per rotation), written into maps (whose geometry is the image's);
// cells outside the blocks are left alone. Adds to maps.timing.
void compute_blocks(ManipulationModel& module, const OrthographicImage& image, const RewardMapConfig& config,
                    const CellBlocks& blocks, RewardMaps& maps) {
  const auto& g = maps.geometry;
  if (blocks.size() != g.angles.size()) {
    throw std::invalid_argument("reward maps: " + std::to_string(blocks.size()) + " cell blocks for " +
                                std::to_string(g.rotations()) + " rotations");
  }
  for (const CellBlock& b : blocks) {
    if (!b.empty() && (b.v_begin < 0 || b.u_begin < 0 || b.v_end > g.rows || b.u_end > g.cols)) {
      throw std::invalid_argument("reward maps: cell block " + block_name(b) + " leaves the maps of " +
                                  std::to_string(g.rows) + " x " + std::to_string(g.cols) + " cells");
    }
  }
  torch::NoGradGuard no_grad;
  const std::size_t plane = static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols);
  for (const BlockBatch& batch : batches_of(blocks)) {
    const auto start = std::chrono::steady_clock::now();
    const int height = block_px(batch.rows);
    const int width = block_px(batch.cols);
    const std::size_t canvas_values = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
    const auto n = static_cast<int64_t>(batch.rotations.size());
    std::vector<float> input(canvas_values * batch.rotations.size());
    // One sub-canvas per task (a block padded beyond the map continues the canvas's pixel grid).
    at::parallel_for(0, n, 1, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) {
        const int r = batch.rotations[static_cast<std::size_t>(k)];
        const CellBlock& b = blocks[static_cast<std::size_t>(r)];
        const int col = manipulation_map_stride_px * b.u_begin;
        const int row = manipulation_map_stride_px * b.v_begin;
        std::vector<float> canvas =
            crop_window_part(image, g.canvas_pose(r), g.canvas_side_m(), g.canvas_px, col, col + width, row,
                             row + height, static_cast<float>(config.outside_depth_m));
        normalize_depths(canvas, module->config());
        std::copy(canvas.begin(), canvas.end(), input.begin() + static_cast<std::ptrdiff_t>(k * canvas_values));
      }
    });
    maps.timing.resample_ms += elapsed_ms(start);

    const auto forward_start = std::chrono::steady_clock::now();
    const torch::Tensor tensor = torch::from_blob(input.data(), {n, 1, height, width});
    const ManipulationOutput output = module->infer(tensor);
    maps.timing.forward_ms += elapsed_ms(forward_start);

    const auto output_start = std::chrono::steady_clock::now();
    const torch::Tensor rewards = output.rewards().contiguous();
    const torch::Tensor types = output.type_probabilities().contiguous();
    if (rewards.size(2) != batch.rows || rewards.size(3) != batch.cols) {
      throw std::logic_error("reward maps: the model gave " + std::to_string(rewards.size(2)) + " x " +
                             std::to_string(rewards.size(3)) + " cells for a sub-canvas of " +
                             std::to_string(batch.rows) + " x " + std::to_string(batch.cols));
    }
    const std::size_t block_plane = static_cast<std::size_t>(batch.rows) * static_cast<std::size_t>(batch.cols);
    const auto copy_out = [&](const torch::Tensor& values, int channels, std::vector<float>& target) {
      const float* data = values.data_ptr<float>();
      for (int64_t k = 0; k < n; ++k) {
        const int r = batch.rotations[static_cast<std::size_t>(k)];
        const CellBlock& b = blocks[static_cast<std::size_t>(r)];
        for (int c = 0; c < channels; ++c) {
          const float* from = data + (static_cast<std::size_t>(k) * channels + static_cast<std::size_t>(c)) * block_plane;
          float* to = target.data() + (static_cast<std::size_t>(r) * channels + static_cast<std::size_t>(c)) * plane;
          for (int v = b.v_begin; v < b.v_end; ++v) {
            const float* row = from + static_cast<std::size_t>(v - b.v_begin) * batch.cols;
            std::copy(row, row + b.cols(), to + static_cast<std::size_t>(v) * g.cols + b.u_begin);
          }
        }
      }
    };
    copy_out(rewards, primitive_count, maps.rewards);
    copy_out(types, manipulation_type_count, maps.types);
    maps.timing.output_ms += elapsed_ms(output_start);
  }
}

}  // namespace

std::vector<float> reward_map_input(const OrthographicImage& image, const RewardMapGeometry& geometry,
                                    const ManipulationModelConfig& model, const RewardMapConfig& config) {
  const std::size_t canvas_values =
      static_cast<std::size_t>(geometry.canvas_px) * static_cast<std::size_t>(geometry.canvas_px);
  std::vector<float> input(canvas_values * geometry.angles.size());
  // One canvas per task; crop_window is a pure function of its arguments.
  at::parallel_for(0, geometry.rotations(), 1, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      std::vector<float> canvas =
          crop_window(image, geometry.canvas_pose(static_cast<int>(r)), geometry.canvas_side_m(), geometry.canvas_px,
                      static_cast<float>(config.outside_depth_m));
      normalize_depths(canvas, model);
      std::copy(canvas.begin(), canvas.end(), input.begin() + static_cast<std::ptrdiff_t>(r * canvas_values));
    }
  });
  return input;
}

RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config) {
  return compute_reward_maps(model, image, config, all_cell_blocks(reward_map_geometry(image, model.config(), config)));
}

RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config, const CellBlocks& cells) {
  const auto start = std::chrono::steady_clock::now();
  RewardMaps maps = RewardMaps::zeros(reward_map_geometry(image, model.config(), config));
  maps.computed = cells;
  compute_blocks(torch_module(model), image, config, cells, maps);
  maps.timing.total_ms = elapsed_ms(start);
  return maps;
}

void recompute_cells(RewardMaps& maps, const ManipulationModelHandle& model, const OrthographicImage& image,
                     const RewardMapConfig& config, const CellBlocks& cells) {
  const auto start = std::chrono::steady_clock::now();
  const RewardMapGeometry g = reward_map_geometry(image, model.config(), config);
  if (g.rows != maps.geometry.rows || g.cols != maps.geometry.cols || g.angles != maps.geometry.angles ||
      g.canvas_px != maps.geometry.canvas_px) {
    throw std::invalid_argument("recompute_cells: the image and config give maps of " +
                                std::to_string(g.rotations()) + " x " + std::to_string(g.rows) + " x " +
                                std::to_string(g.cols) + " cells, the maps have " +
                                std::to_string(maps.geometry.rotations()) + " x " + std::to_string(maps.geometry.rows) +
                                " x " + std::to_string(maps.geometry.cols));
  }
  const auto within = [&](std::size_t r) {
    const CellBlock& b = cells[r];
    const CellBlock& c = maps.computed[r];
    return b.empty() || (b.v_begin >= c.v_begin && b.v_end <= c.v_end && b.u_begin >= c.u_begin && b.u_end <= c.u_end);
  };
  for (std::size_t r = 0; r < cells.size() && r < maps.computed.size(); ++r) {
    if (!within(r)) {
      throw std::invalid_argument("recompute_cells: cells " + block_name(cells[r]) + " of rotation " +
                                  std::to_string(r) + " leave the computed cells " + block_name(maps.computed[r]));
    }
  }
  maps.timing = {};
  compute_blocks(torch_module(model), image, config, cells, maps);
  maps.timing.total_ms = elapsed_ms(start);
}

}  // namespace pickahead
