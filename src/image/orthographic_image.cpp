#include "pickahead/image/orthographic_image.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pickahead {

namespace {

[[noreturn]] void throw_invalid(const std::string& what, double value) {
  throw std::invalid_argument(what + ", got " + std::to_string(value));
}

// Sample positions within this distance of a pixel centre count as on it, so that window pixels that
// coincide with image pixels copy them exactly instead of picking up 1e-12 of a neighbour.
constexpr double snap_tolerance_px = 1e-6;

// Splits a fractional pixel coordinate into its lower neighbour index and the weight of the upper one.
void split_coordinate(double coordinate, int& lower, double& upper_weight) {
  double floor_value = std::floor(coordinate);
  upper_weight = coordinate - floor_value;
  if (upper_weight < snap_tolerance_px) {
    upper_weight = 0.0;
  } else if (upper_weight > 1.0 - snap_tolerance_px) {
    upper_weight = 0.0;
    floor_value += 1.0;
  }
  lower = static_cast<int>(floor_value);
}

// Affine map from (fractional window pixel index, relative to the window centre) to fractional source
// pixel coordinates, shared by crop_window and patch_window so that they are exact inverses.
struct WindowTransform {
  double u0 = 0.0;  // source pixel coordinates of the window centre
  double v0 = 0.0;
  double du_di = 0.0;
  double du_dj = 0.0;
  double dv_di = 0.0;
  double dv_dj = 0.0;

  WindowTransform(const OrthographicImage& image, const WindowPose& pose, double side_m, int size_px) {
    image.pixel_of_point(pose.center, u0, v0);
    const double image_px_per_window_px = side_m / size_px * image.pixel_density();
    const double cos_a = std::cos(pose.a);
    const double sin_a = std::sin(pose.a);
    du_di = image_px_per_window_px * cos_a;
    du_dj = image_px_per_window_px * sin_a;
    dv_di = -image_px_per_window_px * sin_a;
    dv_dj = image_px_per_window_px * cos_a;
  }
};

void check_window_geometry(double side_m, int size_px) {
  if (!(side_m > 0.0) || !std::isfinite(side_m)) throw_invalid("window side_m must be > 0", side_m);
  if (size_px <= 0) throw_invalid("window size_px must be > 0", size_px);
}

// Bilinear interpolation over the valid (non-zero) neighbours; NaN when none has weight.
// Expects u in [0, width - 1] and v in [0, height - 1].
double sample_bilinear_valid(const float* depth, int width, int height, double u, double v) {
  int u_lower = 0;
  int v_lower = 0;
  double wu = 0.0;
  double wv = 0.0;
  split_coordinate(u, u_lower, wu);
  split_coordinate(v, v_lower, wv);
  double weighted_sum = 0.0;
  double weight_sum = 0.0;
  const auto add = [&](int uu, int vv, double weight) {
    if (weight <= 0.0 || uu >= width || vv >= height) return;
    const float d = depth[static_cast<std::size_t>(vv) * width + uu];
    if (d == 0.0f) return;
    weighted_sum += weight * d;
    weight_sum += weight;
  };
  add(u_lower, v_lower, (1.0 - wu) * (1.0 - wv));
  add(u_lower + 1, v_lower, wu * (1.0 - wv));
  add(u_lower, v_lower + 1, (1.0 - wu) * wv);
  add(u_lower + 1, v_lower + 1, wu * wv);
  if (weight_sum <= 0.0) return std::numeric_limits<double>::quiet_NaN();
  return weighted_sum / weight_sum;
}

}  // namespace

OrthographicImage::OrthographicImage(int width, int height, double pixel_density_px_per_m, double depth_min_m,
                                     double depth_max_m, CameraPose camera)
    : width_(width),
      height_(height),
      pixel_density_(pixel_density_px_per_m),
      depth_min_m_(depth_min_m),
      depth_max_m_(depth_max_m),
      camera_(camera) {
  if (width <= 0) throw_invalid("OrthographicImage: width must be > 0", width);
  if (height <= 0) throw_invalid("OrthographicImage: height must be > 0", height);
  if (!(pixel_density_px_per_m > 0.0) || !std::isfinite(pixel_density_px_per_m)) {
    throw_invalid("OrthographicImage: pixel_density_px_per_m must be > 0", pixel_density_px_per_m);
  }
  if (!(depth_min_m > 0.0) || !std::isfinite(depth_min_m)) {
    throw_invalid("OrthographicImage: depth_min_m must be > 0", depth_min_m);
  }
  if (!(depth_max_m > depth_min_m) || !std::isfinite(depth_max_m)) {
    throw std::invalid_argument("OrthographicImage: depth_max_m must be > depth_min_m (" + std::to_string(depth_min_m) +
                                "), got " + std::to_string(depth_max_m));
  }
  depth_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
}

ImagePoint OrthographicImage::point_of_pixel(double u, double v) const {
  return {(u + 0.5 - 0.5 * width_) / pixel_density_, (v + 0.5 - 0.5 * height_) / pixel_density_};
}

void OrthographicImage::pixel_of_point(const ImagePoint& p, double& u, double& v) const {
  u = p.x * pixel_density_ + 0.5 * width_ - 0.5;
  v = p.y * pixel_density_ + 0.5 * height_ - 0.5;
}

// The image x axis points along world (cos a, sin a); the image y axis (down) along (sin a, -cos a),
// which is world -y at yaw 0.
ImagePoint OrthographicImage::world_to_image(double world_x, double world_y) const {
  const double dx = world_x - camera_.x;
  const double dy = world_y - camera_.y;
  const double cos_a = std::cos(camera_.a);
  const double sin_a = std::sin(camera_.a);
  return {dx * cos_a + dy * sin_a, dx * sin_a - dy * cos_a};
}

void OrthographicImage::image_to_world(const ImagePoint& p, double& world_x, double& world_y) const {
  const double cos_a = std::cos(camera_.a);
  const double sin_a = std::sin(camera_.a);
  world_x = camera_.x + p.x * cos_a + p.y * sin_a;
  world_y = camera_.y + p.x * sin_a - p.y * cos_a;
}

std::uint16_t OrthographicImage::encode(float depth_m) const {
  if (!(depth_m > 0.0f) || !std::isfinite(depth_m)) return 0;
  const double scaled = (depth_m - depth_max_m_) / (depth_min_m_ - depth_max_m_) * 65535.0;
  return static_cast<std::uint16_t>(std::clamp(std::round(scaled), 1.0, 65535.0));
}

float OrthographicImage::decode(std::uint16_t value) const {
  if (value == 0) return 0.0f;
  return static_cast<float>(depth_max_m_ + value / 65535.0 * (depth_min_m_ - depth_max_m_));
}

std::vector<std::uint16_t> OrthographicImage::to_u16() const {
  std::vector<std::uint16_t> values(depth_.size());
  std::transform(depth_.begin(), depth_.end(), values.begin(), [this](float d) { return encode(d); });
  return values;
}

void OrthographicImage::from_u16(const std::vector<std::uint16_t>& values) {
  if (values.size() != depth_.size()) {
    throw std::invalid_argument("OrthographicImage::from_u16: expected " + std::to_string(depth_.size()) + " values (" +
                                std::to_string(width_) + " x " + std::to_string(height_) + "), got " +
                                std::to_string(values.size()));
  }
  std::transform(values.begin(), values.end(), depth_.begin(), [this](std::uint16_t v) { return decode(v); });
}

std::vector<float> crop_window(const OrthographicImage& image, const WindowPose& pose, double side_m, int size_px,
                               float outside_depth_m) {
  return crop_window_part(image, pose, side_m, size_px, 0, size_px, 0, size_px, outside_depth_m);
}

std::vector<float> crop_window_part(const OrthographicImage& image, const WindowPose& pose, double side_m, int size_px,
                                    int col_begin, int col_end, int row_begin, int row_end, float outside_depth_m) {
  check_window_geometry(side_m, size_px);
  if (col_end < col_begin || row_end < row_begin) {
    throw std::invalid_argument("crop_window_part: columns [" + std::to_string(col_begin) + ", " +
                                std::to_string(col_end) + ") or rows [" + std::to_string(row_begin) + ", " +
                                std::to_string(row_end) + ") run backwards");
  }
  const int part_cols = col_end - col_begin;
  std::vector<float> window(static_cast<std::size_t>(part_cols) * static_cast<std::size_t>(row_end - row_begin), 0.0f);
  const WindowTransform transform(image, pose, side_m, size_px);

  // Enough samples per axis that each source pixel under the footprint is hit at least about once.
  constexpr int max_samples_per_axis = 8;
  const double source_px_per_window_px = side_m / size_px * image.pixel_density();
  const int samples_per_axis =
      std::clamp(static_cast<int>(std::ceil(source_px_per_window_px - 1e-9)), 1, max_samples_per_axis);
  const bool use_bilinear = samples_per_axis == 1;

  const int width = image.width();
  const int height = image.height();
  const float* depth = image.data().data();
  const bool fill_outside = outside_depth_m > 0.0f;
  // The image covers pixel coordinates [-0.5, size - 0.5) in each axis.
  const double u_end = width - 0.5;
  const double v_end = height - 0.5;
  const double half_size = 0.5 * size_px;
  const double sample_step = 1.0 / samples_per_axis;

  for (int j = row_begin; j < row_end; ++j) {
    for (int i = col_begin; i < col_end; ++i) {
      double sum = 0.0;
      int valid_count = 0;
      for (int sj = 0; sj < samples_per_axis; ++sj) {
        const double dj = j + (sj + 0.5) * sample_step - half_size;
        const double u_row = transform.u0 + dj * transform.du_dj;
        const double v_row = transform.v0 + dj * transform.dv_dj;
        for (int si = 0; si < samples_per_axis; ++si) {
          const double di = i + (si + 0.5) * sample_step - half_size;
          const double u = u_row + di * transform.du_di;
          const double v = v_row + di * transform.dv_di;
          if (!(u >= -0.5 && u < u_end && v >= -0.5 && v < v_end)) {
            if (fill_outside) {
              sum += outside_depth_m;
              ++valid_count;
            }
            continue;
          }
          if (use_bilinear) {
            const double d = sample_bilinear_valid(depth, width, height, std::clamp(u, 0.0, width - 1.0),
                                                   std::clamp(v, 0.0, height - 1.0));
            if (std::isnan(d)) continue;
            sum += d;
          } else {
            const int nearest_u = std::min(static_cast<int>(u + 0.5), width - 1);
            const int nearest_v = std::min(static_cast<int>(v + 0.5), height - 1);
            const float d = depth[static_cast<std::size_t>(nearest_v) * width + nearest_u];
            if (d == 0.0f) continue;
            sum += d;
          }
          ++valid_count;
        }
      }
      if (valid_count > 0) {
        window[static_cast<std::size_t>(j - row_begin) * part_cols + (i - col_begin)] =
            static_cast<float>(sum / valid_count);
      }
    }
  }
  return window;
}

void patch_window(const OrthographicImage& image, std::vector<float>& values, const WindowPose& pose, double side_m,
                  int size_px, const std::vector<float>& window, PatchMode mode,
                  const std::vector<std::uint8_t>* mask) {
  check_window_geometry(side_m, size_px);
  const int width = image.width();
  const int height = image.height();
  const std::size_t window_pixels = static_cast<std::size_t>(size_px) * static_cast<std::size_t>(size_px);
  if (values.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::invalid_argument("patch_window: values has " + std::to_string(values.size()) +
                                " entries, the image is " + std::to_string(width) + " x " + std::to_string(height));
  }
  if (window.size() != window_pixels) {
    throw std::invalid_argument("patch_window: window has " + std::to_string(window.size()) + " entries, expected " +
                                std::to_string(size_px) + " x " + std::to_string(size_px));
  }
  if (mask != nullptr && mask->size() != window_pixels) {
    throw std::invalid_argument("patch_window: mask has " + std::to_string(mask->size()) + " entries, expected " +
                                std::to_string(size_px) + " x " + std::to_string(size_px));
  }

  // Inverse of crop_window's map: source pixel -> fractional window index (relative to the window
  // centre). The forward map is a rotation scaled by s, so its inverse is the transpose divided by s^2.
  const WindowTransform transform(image, pose, side_m, size_px);
  const double scale = side_m / size_px * image.pixel_density();
  const double inverse_scale_sq = 1.0 / (scale * scale);
  const double di_du = transform.du_di * inverse_scale_sq;
  const double di_dv = transform.dv_di * inverse_scale_sq;
  const double dj_du = transform.du_dj * inverse_scale_sq;
  const double dj_dv = transform.dv_dj * inverse_scale_sq;

  // Bounding box of the rotated footprint in source pixels.
  const double half_extent_px = 0.5 * size_px * (std::abs(transform.du_di) + std::abs(transform.du_dj));
  const int u_first = std::max(0, static_cast<int>(std::floor(transform.u0 - half_extent_px)));
  const int u_last = std::min(width - 1, static_cast<int>(std::ceil(transform.u0 + half_extent_px)));
  const int v_first = std::max(0, static_cast<int>(std::floor(transform.v0 - half_extent_px)));
  const int v_last = std::min(height - 1, static_cast<int>(std::ceil(transform.v0 + half_extent_px)));

  const double half_size = 0.5 * size_px;
  const double last_index = size_px - 1.0;
  const auto valid_in_mask = [&](int i, int j) {
    return mask == nullptr || (*mask)[static_cast<std::size_t>(j) * size_px + i] != 0;
  };

  for (int v = v_first; v <= v_last; ++v) {
    for (int u = u_first; u <= u_last; ++u) {
      const double du = u - transform.u0;
      const double dv = v - transform.v0;
      // Window coordinates with 0 at the footprint's edge, so that [0, size) is inside.
      const double x = du * di_du + dv * di_dv + half_size;
      const double y = du * dj_du + dv * dj_dv + half_size;
      if (!(x >= 0.0 && x < size_px && y >= 0.0 && y < size_px)) continue;
      const int nearest_i = std::min(static_cast<int>(x), size_px - 1);
      const int nearest_j = std::min(static_cast<int>(y), size_px - 1);
      if (!valid_in_mask(nearest_i, nearest_j)) continue;

      // Bilinear between window pixel centres (at index + 0.5), over unmasked neighbours only.
      int i_lower = 0;
      int j_lower = 0;
      double wi = 0.0;
      double wj = 0.0;
      split_coordinate(std::clamp(x - 0.5, 0.0, last_index), i_lower, wi);
      split_coordinate(std::clamp(y - 0.5, 0.0, last_index), j_lower, wj);
      double weighted_sum = 0.0;
      double weight_sum = 0.0;
      const auto add = [&](int i, int j, double weight) {
        if (weight <= 0.0 || i >= size_px || j >= size_px || !valid_in_mask(i, j)) return;
        weighted_sum += weight * window[static_cast<std::size_t>(j) * size_px + i];
        weight_sum += weight;
      };
      add(i_lower, j_lower, (1.0 - wi) * (1.0 - wj));
      add(i_lower + 1, j_lower, wi * (1.0 - wj));
      add(i_lower, j_lower + 1, (1.0 - wi) * wj);
      add(i_lower + 1, j_lower + 1, wi * wj);
      if (weight_sum <= 0.0) continue;
      const float sample = static_cast<float>(weighted_sum / weight_sum);

      float& target = values[static_cast<std::size_t>(v) * width + u];
      target = mode == PatchMode::replace ? sample : target + sample;
    }
  }
}

}  // namespace pickahead
