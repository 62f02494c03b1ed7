// The reward maps of the last image per policy, updated incrementally after a patch of the image.
#include "pickahead/rewards/reward_maps.hpp"

#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {

namespace {

std::int64_t weights_version(const ManipulationModelHandle& model) { return torch_module(model)->weights_version(); }

bool same_image_geometry(const OrthographicImage& a, const OrthographicImage& b) {
  const CameraPose& ca = a.camera();
  const CameraPose& cb = b.camera();
  return a.width() == b.width() && a.height() == b.height() && a.pixel_density() == b.pixel_density() &&
         a.depth_min_m() == b.depth_min_m() && a.depth_max_m() == b.depth_max_m() && ca.x == cb.x && ca.y == cb.y &&
         ca.z == cb.z && ca.a == cb.a;
}

}  // namespace

const RewardMaps& RewardMapCache::compute(const ManipulationModelHandle& model, const OrthographicImage& image,
                                          const RewardMapConfig& config, const CellBlocks& region) {
  update_ = {};
  update_.region_cells = cell_count(region);
  if (!fits(model, image, config, region)) {
    maps_ = compute_reward_maps(model, image, config, region);
    image_ = image;
    config_ = config;
    region_ = region;
    model_ = model;
    weights_version_ = weights_version(model);
    update_.full = true;
    update_.recomputed = update_.region_cells;
    return maps_;
  }
  const CellBlocks changed = intersect(cells_seeing(maps_.geometry, image, changed_pixels(image_, image)), region_);
  update_.recomputed = cell_count(changed);
  if (update_.recomputed == 0) {
    maps_.timing = {};
  } else {
    recompute_cells(maps_, model, image, config, changed);
  }
  image_ = image;
  return maps_;
}

void RewardMapCache::clear() { *this = RewardMapCache(); }

bool RewardMapCache::fits(const ManipulationModelHandle& model, const OrthographicImage& image,
                          const RewardMapConfig& config, const CellBlocks& region) const {
  return !model_.empty() && model_.impl() == model.impl() && weights_version_ == weights_version(model) &&
         config_.to_json() == config.to_json() && region_ == region && same_image_geometry(image_, image);
}

}  // namespace pickahead
