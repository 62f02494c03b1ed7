#pragma once
// A top-down orthographic depth image: depth in meters from the camera plane per pixel, 0 = no
// measurement. The camera looks down world -z; image x is right (world +x at camera yaw 0), image y is
// down (world -y at camera yaw 0), pixel (0, 0) is top-left, and the image centre is the optical axis.

#include <cstdint>
#include <string>
#include <vector>

namespace pickahead {

// Where the camera is in the world: optical axis through (x, y), image plane at height z, yaw a (rad,
// about +z) of the image x axis.
struct CameraPose {
  double x = 0.0;
  double y = 0.0;
  double z = 0.35;
  double a = 0.0;
};

// A point in image-plane metric coordinates, relative to the image centre: x right, y down, meters.
struct ImagePoint {
  double x = 0.0;
  double y = 0.0;
};

class OrthographicImage {
 public:
  OrthographicImage() = default;
  // depth_min_m / depth_max_m: the range the 16-bit encoding covers (nearest / farthest).
  OrthographicImage(int width, int height, double pixel_density_px_per_m, double depth_min_m,
                    double depth_max_m, CameraPose camera = {});

  int width() const { return width_; }
  int height() const { return height_; }
  double pixel_density() const { return pixel_density_; }  // pixels per meter
  double depth_min_m() const { return depth_min_m_; }
  double depth_max_m() const { return depth_max_m_; }
  const CameraPose& camera() const { return camera_; }
  void set_camera(const CameraPose& camera) { camera_ = camera; }

  float& at(int u, int v) { return depth_[static_cast<std::size_t>(v) * width_ + u]; }
  float at(int u, int v) const { return depth_[static_cast<std::size_t>(v) * width_ + u]; }
  std::vector<float>& data() { return depth_; }
  const std::vector<float>& data() const { return depth_; }
  bool empty() const { return depth_.empty(); }

  // Centre of pixel (u, v) in image-plane meters, and back (fractional pixels).
  ImagePoint point_of_pixel(double u, double v) const;
  void pixel_of_point(const ImagePoint& p, double& u, double& v) const;
  // Image plane <-> world (x, y) through the camera pose.
  ImagePoint world_to_image(double world_x, double world_y) const;
  void image_to_world(const ImagePoint& p, double& world_x, double& world_y) const;
  // A world height (m above the table) <-> a depth in this image (m from the camera plane).
  double depth_of_height(double height_m) const { return camera_.z - height_m; }
  double height_of_depth(double depth_m) const { return camera_.z - depth_m; }

  // 16-bit encoding of the original implementation: value = (d - d_max) / (d_min - d_max) * 65535,
  // nearer is brighter, 0 = no measurement; depths outside the range are clamped to 1..65535.
  std::uint16_t encode(float depth_m) const;
  float decode(std::uint16_t value) const;
  std::vector<std::uint16_t> to_u16() const;
  // Replaces the depth with decoded values (same width and height required).
  void from_u16(const std::vector<std::uint16_t>& values);

 private:
  int width_ = 0;
  int height_ = 0;
  double pixel_density_ = 1000.0;
  double depth_min_m_ = 0.22;
  double depth_max_m_ = 0.41;
  CameraPose camera_;
  std::vector<float> depth_;
};

// A square window cut out of an image, aligned with a gripper at yaw a.
// A window of side `side_m` and `size_px` pixels is centred at `center` (image-plane meters); its x axis
// is the gripper's x axis, rotated by `a` (rad, counter-clockwise seen from above, i.e. about world +z)
// from the image x axis. Window pixel (i, j) (column, row) has offset
//   dx = (i + 0.5 - size/2) * side/size,   dy = (j + 0.5 - size/2) * side/size   (x right, y down)
// in the window frame, and lies at image-plane point
//   center + (dx cos a + dy sin a, -dx sin a + dy cos a).
struct WindowPose {
  ImagePoint center;
  double a = 0.0;
};

// Area-correct resampling: each output pixel averages the valid (non-zero) input depth over its
// footprint (supersampled), 0 when none is valid; outside the image counts as no measurement unless
// `outside_depth_m` > 0, which is then used instead.
std::vector<float> crop_window(const OrthographicImage& image, const WindowPose& pose, double side_m, int size_px,
                               float outside_depth_m = 0.0f);
// The pixels [row_begin, row_end) x [col_begin, col_end) of crop_window(image, pose, side_m, size_px,
// outside_depth_m), row-major, computed only there (the same sample points, hence the same values).
// The indices may reach beyond [0, size_px): the window's pixel grid continues.
std::vector<float> crop_window_part(const OrthographicImage& image, const WindowPose& pose, double side_m, int size_px,
                                    int col_begin, int col_end, int row_begin, int row_end,
                                    float outside_depth_m = 0.0f);

enum class PatchMode { replace, add };
// Writes a window back into a float image of the same geometry as `image` (values, row-major,
// width x height): every image pixel whose centre falls inside the window footprint takes the window's
// value sampled (bilinear) at that point, where mask (optional, same size as the window, non-zero = valid)
// allows. replace: value = window value; add: value += window value.
void patch_window(const OrthographicImage& image, std::vector<float>& values, const WindowPose& pose, double side_m,
                  int size_px, const std::vector<float>& window, PatchMode mode,
                  const std::vector<std::uint8_t>* mask = nullptr);

}  // namespace pickahead
