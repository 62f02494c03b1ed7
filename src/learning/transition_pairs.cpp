#include "pickahead/learning/transition_pairs.hpp"

#include <algorithm>
#include <stdexcept>

#include "pickahead/models/model_input.hpp"

namespace pickahead {

void TransitionPairs::append(const std::vector<float>& before_window, const std::vector<float>& after_window,
                             Primitive p, double reward_value, std::int64_t episode_id, std::int64_t action) {
  before.insert(before.end(), before_window.begin(), before_window.end());
  after.insert(after.end(), after_window.begin(), after_window.end());
  primitive.push_back(index_of(p));
  reward.push_back(static_cast<float>(reward_value));
  episode.push_back(episode_id);
  action_id.push_back(action);
}

std::vector<float> TransitionPairs::window(const std::vector<float>& windows, std::size_t i) {
  constexpr std::size_t values = transition_window_px * transition_window_px;
  return {windows.begin() + static_cast<std::ptrdiff_t>(i * values),
          windows.begin() + static_cast<std::ptrdiff_t>((i + 1) * values)};
}

TransitionPairs TransitionPairs::subset(const std::vector<std::int64_t>& indices) const {
  TransitionPairs out;
  for (const std::int64_t i : indices) {
    const auto k = static_cast<std::size_t>(i);
    out.append(before_window(k), after_window(k), static_cast<Primitive>(primitive[k]), reward[k], episode[k],
               action_id[k]);
  }
  return out;
}

std::vector<std::size_t> representative_pairs(const TransitionPairs& pairs, int count) {
  std::vector<std::size_t> success, failure, shift;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const bool is_shift = pairs.primitive[i] >= grasp_primitive_count;
    (is_shift ? shift : pairs.reward[i] >= 0.5f ? success : failure).push_back(i);
  }
  const auto n = static_cast<std::size_t>(std::max(0, count));
  const std::size_t n_shift = std::min(shift.size(), n / 4);
  const std::size_t n_failure = std::min(failure.size(), n / 4);
  const std::size_t n_success = std::min(success.size(), n - n_shift - n_failure);
  std::vector<std::size_t> rows;
  const auto take = [&](const std::vector<std::size_t>& from, std::size_t k) {
    for (std::size_t j = 0; j < k; ++j) rows.push_back(from[j * from.size() / k]);
  };
  take(success, n_success);
  take(failure, n_failure);
  take(shift, n_shift);
  return rows;
}

std::vector<float> transition_window(const OrthographicImage& image, const Pose& action_pose,
                                     const TransitionModelConfig& config) {
  std::vector<float> window = crop_window(image, action_window_pose(image, action_pose), transition_window_side_m,
                                          transition_window_px);
  to_transition_values(window, config);
  return window;
}

TransitionPairs transition_pairs_from_dataset(const Dataset& dataset, const TransitionModelConfig& config,
                                              const std::function<void(std::size_t, std::size_t)>& on_progress) {
  TransitionPairs pairs;
  const std::vector<ActionRecord> records = dataset.actions();
  // Consecutive actions share images (the after image of one is the before image of the next): keep the
  // last two decoded.
  std::int64_t cached_id[2] = {0, 0};
  OrthographicImage cached[2];
  int next_slot = 0;
  const auto image = [&](std::int64_t id) -> const OrthographicImage& {
    for (int slot = 0; slot < 2; ++slot) {
      if (cached_id[slot] == id) return cached[slot];
    }
    const int slot = next_slot;
    next_slot = 1 - next_slot;
    cached[slot] = dataset.load_image(id);
    cached_id[slot] = id;
    return cached[slot];
  };
  for (std::size_t k = 0; k < records.size(); ++k) {
    const ActionRecord& record = records[k];
    if (on_progress && k % 200 == 0) on_progress(k, records.size());
    if (record.outcome.refused_collision) continue;
    std::vector<float> before = transition_window(image(record.image_before_id), record.action.pose, config);
    std::vector<float> after = transition_window(image(record.image_after_id), record.action.pose, config);
    pairs.append(before, after, record.action.primitive, record.outcome.reward, record.episode_id, record.id);
  }
  if (on_progress) on_progress(records.size(), records.size());
  return pairs;
}

void append_pairs(TransitionPairs& pairs, const TransitionPairs& more) {
  std::int64_t offset = 0;
  if (!pairs.episode.empty() && !more.episode.empty()) {
    offset = *std::max_element(pairs.episode.begin(), pairs.episode.end()) + 1 -
             *std::min_element(more.episode.begin(), more.episode.end());
  }
  pairs.before.insert(pairs.before.end(), more.before.begin(), more.before.end());
  pairs.after.insert(pairs.after.end(), more.after.begin(), more.after.end());
  pairs.primitive.insert(pairs.primitive.end(), more.primitive.begin(), more.primitive.end());
  pairs.reward.insert(pairs.reward.end(), more.reward.begin(), more.reward.end());
  for (const std::int64_t e : more.episode) pairs.episode.push_back(e + offset);
  pairs.action_id.insert(pairs.action_id.end(), more.action_id.begin(), more.action_id.end());
}

TransitionPairs transition_pairs_from_datasets(const std::vector<std::string>& paths, const TransitionModelConfig& config,
                                               const std::function<void(std::size_t, std::size_t)>& on_progress) {
  if (paths.empty()) throw std::invalid_argument("transition_pairs_from_datasets: no datasets");
  TransitionPairs pairs;
  for (const std::string& path : paths) {
    append_pairs(pairs, transition_pairs_from_dataset(Dataset::open(path, OpenMode::read_only), config, on_progress));
  }
  return pairs;
}

std::vector<WindowFlip> allowed_flips(Primitive primitive) {
  switch (primitive) {
    case Primitive::shift_x:
      return {{false, false}, {false, true}};
    case Primitive::shift_y:
      return {{false, false}, {true, false}};
    default:
      return {{false, false}, {true, false}, {false, true}, {true, true}};
  }
}

void flip_window(float* window, int size_px, WindowFlip flip) {
  if (flip.columns) {
    for (int row = 0; row < size_px; ++row) std::reverse(window + row * size_px, window + (row + 1) * size_px);
  }
  if (flip.rows) {
    for (int row = 0; row < size_px / 2; ++row) {
      std::swap_ranges(window + row * size_px, window + (row + 1) * size_px, window + (size_px - 1 - row) * size_px);
    }
  }
}

WindowFlip random_flip(Primitive primitive, std::mt19937_64& rng) {
  const auto flips = allowed_flips(primitive);
  return flips[std::uniform_int_distribution<std::size_t>(0, flips.size() - 1)(rng)];
}

}  // namespace pickahead
