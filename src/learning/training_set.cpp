#include "pickahead/learning/training_set.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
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

void TrainingSet::append_set(const TrainingSet& other) {
  if (other.size() == 0) return;
  std::int64_t offset = 0;
  if (size() > 0) {
    offset = *std::max_element(episode.begin(), episode.end()) + 1 -
             *std::min_element(other.episode.begin(), other.episode.end());
  }
  windows.insert(windows.end(), other.windows.begin(), other.windows.end());
  primitive.insert(primitive.end(), other.primitive.begin(), other.primitive.end());
  reward.insert(reward.end(), other.reward.begin(), other.reward.end());
  type.insert(type.end(), other.type.begin(), other.type.end());
  for (const std::int64_t e : other.episode) episode.push_back(e + offset);
}

TrainingSet training_set_from_datasets(const std::vector<std::string>& paths, const ManipulationModelConfig& config,
                                       const TypeLabelRule& rule) {
  if (paths.empty()) throw std::invalid_argument("training_set_from_datasets: no datasets");
  TrainingSet set;
  for (const std::string& path : paths) {
    set.append_set(training_set_from_dataset(Dataset::open(path, OpenMode::read_only), config, rule));
  }
  return set;
}

TrainingSet training_set_from_dataset(const Dataset& dataset, const ManipulationModelConfig& config,
                                      const TypeLabelRule& rule) {
  TrainingSet set;
  append_actions(set, dataset, dataset.actions(), config, rule);
  return set;
}

void append_actions(TrainingSet& set, const Dataset& dataset, const std::vector<ActionRecord>& actions,
                    const ManipulationModelConfig& config, const TypeLabelRule& rule) {
  std::unordered_map<std::int64_t, OrthographicImage> cache;  // the last before image: actions share it
  for (const ActionRecord& record : actions) {
    if (record.outcome.refused_collision) continue;
    if (!cache.contains(record.image_before_id)) {
      cache.clear();
      cache.emplace(record.image_before_id, dataset.load_image(record.image_before_id));
    }
    const OrthographicImage& image = cache.at(record.image_before_id);
    set.append(action_window(image, record.action.pose, config), record.action.primitive, record.outcome.reward,
               grasp_type_label(record.action.primitive, record.outcome, rule), record.episode_id);
  }
}

EpisodeSplit split_by_episode(const std::vector<std::int64_t>& episode_of_sample, double fraction, std::uint64_t seed) {
  EpisodeSplit split;
  const std::size_t n = episode_of_sample.size();
  std::vector<std::int64_t> episodes(episode_of_sample.begin(), episode_of_sample.end());
  std::sort(episodes.begin(), episodes.end());
  episodes.erase(std::unique(episodes.begin(), episodes.end()), episodes.end());
  if (fraction <= 0.0) {
    for (std::size_t i = 0; i < n; ++i) split.train.push_back(static_cast<std::int64_t>(i));
    return split;
  }
  if (episodes.size() < 2) {
    const auto cut = static_cast<std::size_t>(static_cast<double>(n) * (1.0 - fraction));
    for (std::size_t i = 0; i < n; ++i) (i < cut ? split.train : split.validation).push_back(static_cast<std::int64_t>(i));
    return split;
  }
  std::mt19937_64 rng(seed);
  std::shuffle(episodes.begin(), episodes.end(), rng);
  const std::size_t held = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::lround(fraction * static_cast<double>(episodes.size()))), 1, episodes.size() - 1);
  const std::set<std::int64_t> validation(episodes.begin(), episodes.begin() + static_cast<std::ptrdiff_t>(held));
  for (std::size_t i = 0; i < n; ++i) {
    (validation.contains(episode_of_sample[i]) ? split.validation : split.train).push_back(static_cast<std::int64_t>(i));
  }
  return split;
}

}  // namespace pickahead
