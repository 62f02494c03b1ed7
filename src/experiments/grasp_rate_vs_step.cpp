#include "pickahead/experiments/grasp_rate_vs_step.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>
#include <string>

#include "pickahead/rewards/reward_uncertainty.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/models/model_input.hpp"

namespace pickahead {

namespace {

constexpr std::uint64_t loop_rng_salt = 0x2545f4914f6cdd1dULL;     // the policy's rng, as run_grasp_rate
constexpr std::uint64_t horizon_rng_salt = 0x9e3779b97f4a7c15ULL;  // the horizons' draws
constexpr std::size_t transition_window_values = static_cast<std::size_t>(transition_window_px) * transition_window_px;

// Records every executed grasp; on predicted states also the other forms of sigma_a and the Monte-Carlo
// reference, from particle images it keeps beside the loop's most probable state.
class StepRecorder final : public LoopObserver {
 public:
  StepRecorder(Robot& robot, const LearnedPolicy& policy, const ManipulationModelHandle& model,
               const TransitionStatePredictor& predictor, const GraspRateVsStepConfig& config, std::uint64_t seed,
               std::vector<StepRecord>& records)
      : robot_(robot), policy_(policy), model_(model), predictor_(predictor), config_(config), seed_(seed),
        records_(records) {}

  void on_step(const Step& step) override {
    const Observation& before = *step.before;
    if (is_grasp(step.choice.action.primitive)) {
      StepRecord r;
      r.episode_seed = seed_;
      r.step = before.steps_since_image;
      r.estimated_reward = step.choice.estimated_reward.value_or(0.0);
      r.sigma_a = step.choice.estimated_sigma.value_or(0.0);
      r.success = step.outcome.reward > 0.5;
      r.objects_left = config_.object_count - moved_;
      if (config_.sigma_forms && before.is_predicted()) measure_sigma_forms(before, r);
      if (config_.record_truth) {
        // The truth of the state the grasp was chosen on: of its image, or kept when it was predicted.
        const OrthographicImage* truth = predicted_truth_ ? &*predicted_truth_ : nullptr;
        if (before.is_measured()) {
          truth = nullptr;
          for (const auto& [number, image] : image_truths_) {
            if (number == before.image_number && image) truth = &*image;
          }
        }
        if (truth) r.psi_truth = psi_on(*truth);
      }
      records_.push_back(r);
    }
    moved_ += step.outcome.objects_moved_to_other_bin;
    if (config_.sigma_forms) advance_particles(step);
    // A predicted next state: the truth it stands for (the loop tells of an image before the step).
    predicted_truth_.reset();
    if (config_.record_truth && step.after && step.after->is_predicted()) {
      predicted_truth_ = robot_.ground_truth_image(step.after->bin);
    }
  }

  // An image (also the one after a step, which the loop reports before the step): its truth without
  // the sensor model, for a grasp chosen on it.
  void on_image(const Observation& measured) override {
    if (!config_.record_truth) return;
    image_truths_[0] = std::move(image_truths_[1]);
    image_truths_[1] = {measured.image_number, robot_.ground_truth_image(measured.bin)};
  }

 private:
  // M's reward of the chosen cell's primitive on the true state, from the window M saw for that cell.
  double psi_on(const OrthographicImage& truth) const {
    const auto& decision = policy_.last_decision();
    if (!decision) throw std::logic_error("grasp-rate-vs-step: a grasp without the policy's decision");
    const MapIndex cell = decision->index;
    const RewardMapGeometry& g = policy_.last_maps().geometry;
    std::vector<float> window = crop_window(truth, g.window_pose(cell.rotation, cell.v, cell.u), g.window_side_m,
                                            manipulation_window_px, static_cast<float>(config_.policy.maps.outside_depth_m));
    normalize_depths(window, model_.config());
    return model_.predict_windows(window).reward(0, cell.primitive);
  }

  void measure_sigma_forms(const Observation& before, StepRecord& r) const {
    const auto& decision = policy_.last_decision();
    if (!decision) throw std::logic_error("grasp-rate-vs-step: a grasp without the policy's decision");
    const MapIndex cell = decision->index;
    const RewardMapGeometry& g = policy_.last_maps().geometry;
    const RewardMapConfig& maps = config_.policy.maps;
    r.sigma2_literal = reward_variance_literal(model_, g, before.image, before.variance_m2, maps, {cell}).front();
    r.sigma2_shortcut = reward_variance_shortcut_at(model_, before.image, before.variance_m2, maps, {cell}).front();
    if (particles_.empty()) throw std::logic_error("grasp-rate-vs-step: a predicted state without particles");
    // psi_0 on the state itself, psi_i on particle i, cropped alike (the crop is what M saw for the cell).
    const WindowPose pose = g.window_pose(cell.rotation, cell.v, cell.u);
    std::vector<float> windows;
    const auto add_window = [&](const OrthographicImage& image) {
      std::vector<float> w = crop_window(image, pose, g.window_side_m, manipulation_window_px,
                                         static_cast<float>(maps.outside_depth_m));
      normalize_depths(w, model_.config());
      windows.insert(windows.end(), w.begin(), w.end());
    };
    add_window(before.image);
    for (const OrthographicImage& particle : particles_) add_window(particle);
    const WindowPrediction psi = model_.predict_windows(windows);
    double sum = 0.0;
    for (std::size_t i = 1; i <= particles_.size(); ++i) {
      const double d = psi.reward(static_cast<int>(i), cell.primitive) - psi.reward(0, cell.primitive);
      sum += d * d;
    }
    r.sigma2_mc = sum / static_cast<double>(particles_.size());
  }

  // Particle i (1 .. N - 1) after the step: patched with T's sample i where the state was patched with
  // sample 0; cleared when the next state is an image (or there is none).
  void advance_particles(const Step& step) {
    const Observation& before = *step.before;
    const Observation* after = step.after;
    if (after == nullptr || !after->is_predicted() || after->steps_since_image != before.steps_since_image + 1) {
      particles_.clear();
      return;
    }
    const TransitionPrediction& prediction = predictor_.last_prediction();
    const auto samples = static_cast<std::size_t>(prediction.samples);
    if (prediction.sample_depths.size() != samples * transition_window_values || samples < 2) {
      throw std::logic_error("grasp-rate-vs-step: the transition prediction has " +
                             std::to_string(prediction.sample_depths.size()) + " sample values for " +
                             std::to_string(samples) + " samples");
    }
    if (before.is_measured()) particles_.assign(samples - 1, before.image);
    if (particles_.size() != samples - 1) throw std::logic_error("grasp-rate-vs-step: particles out of step");
    const WindowPose pose = action_window_pose(before.image, step.choice.action.pose);
    std::vector<float> window(transition_window_values);
    std::vector<std::uint8_t> measured(transition_window_values);
    for (std::size_t i = 1; i < samples; ++i) {
      const auto first = prediction.sample_depths.begin() + static_cast<std::ptrdiff_t>(i * transition_window_values);
      std::copy(first, first + static_cast<std::ptrdiff_t>(transition_window_values), window.begin());
      // As TransitionPredictor::apply: a predicted "no measurement" keeps the old depth.
      for (std::size_t p = 0; p < window.size(); ++p) measured[p] = window[p] > 0.0f;
      OrthographicImage& particle = particles_[i - 1];
      patch_window(particle, particle.data(), pose, transition_window_side_m, transition_window_px, window,
                   PatchMode::replace, &measured);
    }
  }

  Robot& robot_;
  const LearnedPolicy& policy_;
  const ManipulationModelHandle& model_;
  const TransitionStatePredictor& predictor_;
  const GraspRateVsStepConfig& config_;
  std::uint64_t seed_;
  std::vector<StepRecord>& records_;
  int moved_ = 0;  // objects taken to the other bin so far
  std::vector<OrthographicImage> particles_;
  // The last two images' truths by image_number (the one a grasp was chosen on, and the image after it).
  std::array<std::pair<int, std::optional<OrthographicImage>>, 2> image_truths_{{{-1, std::nullopt}, {-1, std::nullopt}}};
  std::optional<OrthographicImage> predicted_truth_;  // of the predicted state after the last step
};

}  // namespace

nlohmann::json GraspRateVsStepResult::to_json() const {
  nlohmann::json out = analysis.to_json();
  out["episodes"] = episodes;
  out["actions"] = actions;
  out["images"] = images;
  out["shifts"] = shifts;
  out["physics_resets"] = physics_resets;
  return out;
}

GraspRateVsStepResult run_grasp_rate_vs_step(const RobotFactory& robots, const ManipulationModelHandle& manipulation,
                                             const TransitionModelHandle& transition,
                                             const GraspRateVsStepConfig& config,
                                             const std::function<void(const GraspRateVsStepProgress&)>& on_episode) {
  const auto start = std::chrono::steady_clock::now();
  GraspRateVsStepResult result;
  LearnedPolicy policy(manipulation, config.policy);
  const LoopSettings settings = grasp_rate_loop_settings(config.grasps, config.max_actions);
  for (int e = std::max(0, config.first_episode); e < config.episodes; ++e) {
    const std::uint64_t seed = config.seed + static_cast<std::uint64_t>(e);
    const std::unique_ptr<Robot> robot = robots.make(seed);
    TransitionPredictor transition_predictor(transition, config.samples, seed);
    // T is conditioned on the grasp outcome the gripper measured; the horizon decides when to look.
    TransitionStatePredictor state_predictor(transition_predictor, {PredictionRule{}.max_predicted_steps, true});
    RandomHorizonPredictor horizon(state_predictor, config.min_horizon, config.max_horizon, seed ^ horizon_rng_salt);
    StepRecorder recorder(*robot, policy, manipulation, state_predictor, config, seed, result.records);
    std::mt19937_64 rng(seed ^ loop_rng_salt);
    const LoopResult loop = run_acting_loop(*robot, policy, settings, rng, &recorder, &horizon);
    ++result.episodes;
    result.actions += loop.actions;
    result.images += loop.images;
    result.shifts += loop.shifts;
    result.physics_resets += loop.physics_resets;
    if (on_episode) {
      on_episode({e + 1, config.episodes, static_cast<int>(result.records.size()),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), &result});
    }
  }
  StepAnalysisConfig analysis = config.analysis;
  analysis.alpha = config.policy.lcb_alpha;
  result.analysis = analyse_prediction_steps(result.records, analysis);
  return result;
}

}  // namespace pickahead
