#include "pickahead/learning/training_set.hpp"

#include <unordered_map>

namespace pickahead {

void TrainingSet::append(const std::vector<float>& window, Primitive p, double reward_value, int type_label,
                         std::int64_t episode_id) {
  windows.insert(windows.end(), window.begin(), window.end());
  primitive.push_back(index_of(p));
  reward.push_back(static_cast<float>(reward_value));
  type.push_back(type_label);
  episode.push_back(episode_id);
}

TrainingSet training_set_from_dataset(const Dataset& dataset, const ManipulationModelConfig& config,
                                      const TypeLabelRule& rule) {
  TrainingSet set;
  std::unordered_map<std::int64_t, OrthographicImage> cache;  // the last before image: actions share it
  for (const ActionRecord& record : dataset.actions()) {
    if (record.outcome.refused_collision) continue;
    if (!cache.contains(record.image_before_id)) {
      cache.clear();
      cache.emplace(record.image_before_id, dataset.load_image(record.image_before_id));
    }
    const OrthographicImage& image = cache.at(record.image_before_id);
    set.append(action_window(image, record.action.pose, config), record.action.primitive, record.outcome.reward,
               grasp_type_label(record.action.primitive, record.outcome, rule), record.episode_id);
  }
  return set;
}

}  // namespace pickahead
