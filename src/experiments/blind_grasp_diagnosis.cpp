#include "pickahead/experiments/blind_grasp_diagnosis.hpp"

#include <algorithm>
#include <cmath>

#include "pickahead/prediction/object_removed.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/image/colormap.hpp"

#include "depth_difference.hpp"

namespace pickahead {

namespace {

const std::array<std::uint8_t, 3> mark_colour = {255, 255, 255};

// psi of the best grasp primitive per cell at one rotation, drawn at the cells' image positions.
RgbImage psi_picture(const RewardMaps& maps, const OrthographicImage& image, int rotation) {
  const RewardMapGeometry& g = maps.geometry;
  std::vector<float> values(image.data().size(), -1.0f);  // -1: no cell here
  const int half = std::max(1, static_cast<int>(std::lround(0.5 * g.spacing_m * image.pixel_density())));
  for (int v = 0; v < g.rows; ++v) {
    for (int u = 0; u < g.cols; ++u) {
      float best = 0.0f;
      for (int p = 0; p < grasp_primitive_count; ++p) {
        best = std::max(best, maps.reward(rotation, primitive_from_index(p), v, u));
      }
      double pu = 0.0, pv = 0.0;
      image.pixel_of_point(g.window_pose(rotation, v, u).center, pu, pv);
      const int cu = static_cast<int>(std::lround(pu)), cv = static_cast<int>(std::lround(pv));
      for (int y = std::max(0, cv - half); y < std::min(image.height(), cv + half); ++y) {
        for (int x = std::max(0, cu - half); x < std::min(image.width(), cu + half); ++x) {
          values[static_cast<std::size_t>(y) * image.width() + x] = best;
        }
      }
    }
  }
  RgbImage picture = colorize(values, image.width(), image.height(), 0.0, 1.0);
  for (std::size_t p = 0; p < values.size(); ++p) {
    if (values[p] < 0.0f) std::fill_n(picture.rgb.begin() + static_cast<std::ptrdiff_t>(3 * p), 3, std::uint8_t{0});
  }
  return picture;
}

// A cross at the action's position.
void mark(RgbImage& picture, const OrthographicImage& image, const Action& action) {
  double pu = 0.0, pv = 0.0;
  image.pixel_of_point(image.world_to_image(action.pose.x, action.pose.y), pu, pv);
  const int cu = static_cast<int>(std::lround(pu)), cv = static_cast<int>(std::lround(pv));
  constexpr int arm_px = 6;
  for (int d = -arm_px; d <= arm_px; ++d) {
    for (const auto& [x, y] : {std::pair{cu + d, cv}, std::pair{cu, cv + d}}) {
      if (x < 0 || y < 0 || x >= picture.width || y >= picture.height) continue;
      std::copy(mark_colour.begin(), mark_colour.end(),
                picture.rgb.begin() + 3 * (static_cast<std::ptrdiff_t>(y) * picture.width + x));
    }
  }
}

}  // namespace

nlohmann::json BlindGrasp::to_json() const {
  return {{"step", step},
          {"t", steps_since_image},
          {"primitive", std::string(to_string(action.primitive))},
          {"pose", {action.pose.x, action.pose.y, action.pose.z, action.pose.a}},
          {"success", success},
          {"psi_predicted", psi_predicted},
          {"sigma_a", sigma_a},
          {"psi_truth", psi_truth},
          {"l1_mm", l1_mm}};
}

BlindGraspDiagnosis::BlindGraspDiagnosis(Robot& robot, const LearnedPolicy& policy, int max_pictures)
    : robot_(robot), policy_(policy), max_pictures_(max_pictures) {}

void BlindGraspDiagnosis::on_image(const Observation& measured) {
  if (!truth_) truth_ = robot_.ground_truth_image(measured.bin);
}

void BlindGraspDiagnosis::on_step(const Step& step) {
  const auto& decision = policy_.last_decision();
  if (step.before->is_predicted() && is_grasp(step.choice.action.primitive) && truth_ && decision) {
    BlindGrasp grasp;
    grasp.step = step.index;
    grasp.steps_since_image = step.before->steps_since_image;
    grasp.action = step.choice.action;
    grasp.success = step.outcome.reward >= success_reward_threshold;
    grasp.psi_predicted = decision->estimated_reward;
    grasp.sigma_a = decision->sigma.value_or(0.0);
    const RewardMaps truth_maps = compute_reward_maps(policy_.model(), *truth_, policy_.config().maps);
    grasp.psi_truth = truth_maps.reward(decision->index);
    grasp.l1_mm = mean_abs_difference_mm(step.before->image, *truth_);
    grasps_.push_back(grasp);
    if (!grasp.success && static_cast<int>(rows_.size()) < max_pictures_) {
      const OrthographicImage& predicted = step.before->image;
      std::vector<RgbImage> columns = {
          depth_to_grey(predicted), depth_to_grey(*truth_),
          colorize(abs_depth_difference_m(predicted, *truth_), predicted.width(), predicted.height(), 0.0,
                   difference_picture_max_m),
          psi_picture(policy_.last_maps(), predicted, decision->index.rotation),
          psi_picture(truth_maps, *truth_, decision->index.rotation)};
      for (RgbImage& column : columns) mark(column, predicted, grasp.action);
      rows_.push_back(hconcat(columns));
    }
  }
  // The state after this action, on which the next one is chosen.
  truth_ = robot_.ground_truth_image(step.choice.action.bin);
}

RgbImage BlindGraspDiagnosis::picture() const { return rows_.empty() ? RgbImage{} : vconcat(rows_); }

nlohmann::json BlindGraspDiagnosis::to_json() const {
  int failures = 0, good_on_truth = 0;
  nlohmann::json all = nlohmann::json::array();
  for (const BlindGrasp& g : grasps_) {
    if (!g.success) {
      ++failures;
      good_on_truth += g.psi_truth >= good_grasp_psi ? 1 : 0;
    }
    all.push_back(g.to_json());
  }
  return {{"blind_grasps", grasps_.size()},
          {"failures", failures},
          {"failures_good_on_truth", good_on_truth},
          {"grasps", all}};
}

}  // namespace pickahead
