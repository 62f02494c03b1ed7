#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {
namespace {

constexpr double pi = std::numbers::pi;

// An image whose depth at each pixel centre is depth(x, y) of the image-plane point.
OrthographicImage make_image(int width, int height, double density,
                             const std::function<double(double, double)>& depth) {
  OrthographicImage image(width, height, density, 0.2, 0.5);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const ImagePoint p = image.point_of_pixel(u, v);
      image.at(u, v) = static_cast<float>(depth(p.x, p.y));
    }
  }
  return image;
}

// Image-plane point of window offset (dx, dy), straight from the header's formula.
ImagePoint window_point(const WindowPose& pose, double dx, double dy) {
  return {pose.center.x + dx * std::cos(pose.a) + dy * std::sin(pose.a),
          pose.center.y - dx * std::sin(pose.a) + dy * std::cos(pose.a)};
}

// Window offset of image point p: the inverse (transpose) of the rotation in window_point.
void window_offset(const WindowPose& pose, const ImagePoint& p, double& dx, double& dy) {
  const double rx = p.x - pose.center.x;
  const double ry = p.y - pose.center.y;
  dx = rx * std::cos(pose.a) - ry * std::sin(pose.a);
  dy = rx * std::sin(pose.a) + ry * std::cos(pose.a);
}

double window_offset_of_index(int index, double side_m, int size_px) {
  return (index + 0.5 - 0.5 * size_px) * side_m / size_px;
}

std::string message_of_invalid_construction(int width, int height, double density, double d_min, double d_max) {
  try {
    OrthographicImage image(width, height, density, d_min, d_max);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(OrthographicImage, ConstructorRejectsBadGeometryNamingTheField) {
  EXPECT_NE(message_of_invalid_construction(0, 10, 1000, 0.2, 0.4).find("width"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, -3, 1000, 0.2, 0.4).find("height"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, -3, 1000, 0.2, 0.4).find("-3"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, 10, 0.0, 0.2, 0.4).find("pixel_density"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, 10, std::nan(""), 0.2, 0.4).find("pixel_density"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, 10, 1000, 0.0, 0.4).find("depth_min"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, 10, 1000, 0.4, 0.4).find("depth_max"), std::string::npos);
  EXPECT_NE(message_of_invalid_construction(10, 10, 1000, 0.4, 0.3).find("depth_max"), std::string::npos);
  EXPECT_EQ(message_of_invalid_construction(10, 10, 1000, 0.2, 0.4), "");
}

TEST(OrthographicImage, StartsWithoutMeasurements) {
  const OrthographicImage image(7, 5, 1000, 0.2, 0.4);
  EXPECT_EQ(image.width(), 7);
  EXPECT_EQ(image.height(), 5);
  ASSERT_EQ(image.data().size(), 35u);
  EXPECT_TRUE(std::all_of(image.data().begin(), image.data().end(), [](float d) { return d == 0.0f; }));
  EXPECT_TRUE(OrthographicImage().empty());
}

TEST(OrthographicImage, PixelCentresFollowTheHeader) {
  const OrthographicImage image(200, 300, 1000, 0.2, 0.4);
  const ImagePoint top_left = image.point_of_pixel(0, 0);
  EXPECT_DOUBLE_EQ(top_left.x, -0.0995);
  EXPECT_DOUBLE_EQ(top_left.y, -0.1495);
  const ImagePoint centre_corner = image.point_of_pixel(99.5, 149.5);
  EXPECT_NEAR(centre_corner.x, 0.0, 1e-15);
  EXPECT_NEAR(centre_corner.y, 0.0, 1e-15);
  double u = 0.0;
  double v = 0.0;
  image.pixel_of_point({0.0, 0.0}, u, v);
  EXPECT_DOUBLE_EQ(u, 99.5);
  EXPECT_DOUBLE_EQ(v, 149.5);
}

TEST(OrthographicImage, CameraYawZeroMapsWorldYToImageUp) {
  OrthographicImage image(100, 100, 1000, 0.2, 0.4, {0.1, -0.2, 0.35, 0.0});
  ImagePoint p = image.world_to_image(0.11, -0.2);
  EXPECT_NEAR(p.x, 0.01, 1e-15);
  EXPECT_NEAR(p.y, 0.0, 1e-15);
  p = image.world_to_image(0.1, -0.19);  // world +y is image up (-y)
  EXPECT_NEAR(p.x, 0.0, 1e-15);
  EXPECT_NEAR(p.y, -0.01, 1e-15);
  // At yaw pi/2 the image x axis is world +y, and image down is world +x.
  image.set_camera({0.1, -0.2, 0.35, pi / 2});
  p = image.world_to_image(0.1, -0.19);
  EXPECT_NEAR(p.x, 0.01, 1e-15);
  EXPECT_NEAR(p.y, 0.0, 1e-15);
  p = image.world_to_image(0.11, -0.2);
  EXPECT_NEAR(p.x, 0.0, 1e-15);
  EXPECT_NEAR(p.y, 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(image.depth_of_height(0.05), 0.3);
  EXPECT_DOUBLE_EQ(image.height_of_depth(0.3), 0.05);
}

TEST(OrthographicImage, RandomCoordinateRoundTrips) {
  std::mt19937 gen(42);
  std::uniform_real_distribution<double> coordinate(-0.5, 0.5);
  std::uniform_real_distribution<double> yaw(-2 * pi, 2 * pi);
  std::uniform_int_distribution<int> side(1, 500);
  for (int trial = 0; trial < 1000; ++trial) {
    OrthographicImage image(side(gen), side(gen), 500 + 3000 * (coordinate(gen) + 0.5), 0.2, 0.4,
                            {coordinate(gen), coordinate(gen), 0.35, yaw(gen)});
    const double world_x = coordinate(gen);
    const double world_y = coordinate(gen);
    double back_x = 0.0;
    double back_y = 0.0;
    const ImagePoint p = image.world_to_image(world_x, world_y);
    image.image_to_world(p, back_x, back_y);
    EXPECT_NEAR(back_x, world_x, 1e-12);
    EXPECT_NEAR(back_y, world_y, 1e-12);
    // Distances are preserved (the camera is orthographic and unscaled in world units).
    const double distance = std::hypot(world_x - image.camera().x, world_y - image.camera().y);
    EXPECT_NEAR(std::hypot(p.x, p.y), distance, 1e-12);

    double u = 0.0;
    double v = 0.0;
    image.pixel_of_point(p, u, v);
    const ImagePoint q = image.point_of_pixel(u, v);
    EXPECT_NEAR(q.x, p.x, 1e-12);
    EXPECT_NEAR(q.y, p.y, 1e-12);
  }
}

TEST(OrthographicImage, EncodingEndpointsAndClamping) {
  const OrthographicImage image(4, 4, 1000, 0.22, 0.41);
  EXPECT_EQ(image.encode(0.0f), 0);
  EXPECT_EQ(image.encode(-0.1f), 0);
  EXPECT_EQ(image.encode(std::nanf("")), 0);
  EXPECT_EQ(image.encode(0.22f), 65535);
  EXPECT_EQ(image.encode(0.1f), 65535);  // nearer than the range
  EXPECT_EQ(image.encode(0.41f), 1);     // the farthest valid depth still counts as a measurement
  EXPECT_EQ(image.encode(0.9f), 1);
  EXPECT_EQ(image.decode(0), 0.0f);
  EXPECT_NEAR(image.decode(65535), 0.22, 1e-7);
  EXPECT_NEAR(image.decode(1), 0.41, 1e-5);
  // Nearer is brighter.
  EXPECT_GT(image.encode(0.30f), image.encode(0.31f));
}

TEST(OrthographicImage, RandomEncodingRoundTripsWithinOneStep) {
  std::mt19937 gen(42);
  OrthographicImage image(50, 40, 1000, 0.22, 0.41);
  std::uniform_real_distribution<float> depth(0.22f, 0.41f);
  for (float& d : image.data()) d = depth(gen);
  image.at(3, 3) = 0.0f;
  const double step_m = (0.41 - 0.22) / 65535.0;
  const std::vector<float> original = image.data();
  const std::vector<std::uint16_t> encoded = image.to_u16();
  image.from_u16(encoded);
  for (std::size_t k = 0; k < original.size(); ++k) {
    EXPECT_NEAR(image.data()[k], original[k], 0.5 * step_m + 1e-7);
  }
  EXPECT_EQ(image.at(3, 3), 0.0f);
  EXPECT_EQ(image.to_u16(), encoded);  // decoded values encode to the same integers
  EXPECT_THROW(image.from_u16(std::vector<std::uint16_t>(3)), std::invalid_argument);
}

TEST(CropWindow, RejectsBadWindowGeometry) {
  const OrthographicImage image(20, 20, 1000, 0.2, 0.4);
  EXPECT_THROW(crop_window(image, {}, 0.0, 8), std::invalid_argument);
  EXPECT_THROW(crop_window(image, {}, 0.01, 0), std::invalid_argument);
  std::vector<float> values(400);
  EXPECT_THROW(patch_window(image, values, {}, 0.01, 8, std::vector<float>(63), PatchMode::replace),
               std::invalid_argument);
  std::vector<float> wrong_values(399);
  EXPECT_THROW(patch_window(image, wrong_values, {}, 0.01, 8, std::vector<float>(64), PatchMode::replace),
               std::invalid_argument);
  const std::vector<std::uint8_t> wrong_mask(10, 1);
  EXPECT_THROW(patch_window(image, values, {}, 0.01, 8, std::vector<float>(64), PatchMode::replace, &wrong_mask),
               std::invalid_argument);
}

TEST(CropWindow, AtNativeDensityCopiesAlignedPixels) {
  // 40 x 30 pixels of 1 mm: the image centre (0, 0) is a pixel corner, so an even window centred on
  // any pixel corner has its pixels exactly on image pixels.
  std::mt19937 gen(42);
  std::uniform_real_distribution<float> depth(0.25f, 0.35f);
  OrthographicImage image(40, 30, 1000, 0.2, 0.5);
  for (float& d : image.data()) d = depth(gen);
  const WindowPose pose{{0.003, -0.002}, 0.0};
  const std::vector<float> window = crop_window(image, pose, 0.016, 16);
  ASSERT_EQ(window.size(), 256u);
  // Window pixel (0, 0) is at offset (-7.5 mm, -7.5 mm), i.e. image point (-4.5 mm, -9.5 mm): pixel (15, 5).
  for (int j = 0; j < 16; ++j) {
    for (int i = 0; i < 16; ++i) EXPECT_EQ(window[j * 16 + i], image.at(15 + i, 5 + j)) << i << ", " << j;
  }
}

TEST(CropWindow, OutsideTheImageIsNoMeasurementUnlessFilled) {
  OrthographicImage image(20, 20, 1000, 0.2, 0.5);
  std::fill(image.data().begin(), image.data().end(), 0.3f);
  // Window centred on the right edge of the image: left half inside, right half outside.
  const WindowPose pose{{0.010, 0.0}, 0.0};
  const std::vector<float> empty_outside = crop_window(image, pose, 0.008, 8);
  const std::vector<float> filled_outside = crop_window(image, pose, 0.008, 8, 0.4f);
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) {
      const bool inside = i < 4;
      EXPECT_FLOAT_EQ(empty_outside[j * 8 + i], inside ? 0.3f : 0.0f) << i << ", " << j;
      EXPECT_FLOAT_EQ(filled_outside[j * 8 + i], inside ? 0.3f : 0.4f) << i << ", " << j;
    }
  }
}

TEST(CropWindow, AveragesValidDepthOverTheFootprint) {
  // Downsampling 4 x 4 image pixels into one window pixel: a checkerboard of 0.25 / 0.35 averages to 0.3,
  // and no-measurement pixels are left out of the average instead of pulling it towards 0.
  OrthographicImage image(32, 32, 1000, 0.2, 0.5);
  for (int v = 0; v < 32; ++v) {
    for (int u = 0; u < 32; ++u) image.at(u, v) = (u + v) % 2 == 0 ? 0.25f : 0.35f;
  }
  for (int v = 0; v < 32; ++v) image.at(0, v) = image.at(1, v) = 0.0f;  // two invalid columns at the left
  for (int v = 0; v < 4; ++v) {
    for (int u = 28; u < 32; ++u) image.at(u, v) = 0.0f;  // one fully invalid window pixel, top right
  }
  const std::vector<float> window = crop_window(image, {{0.0, 0.0}, 0.0}, 0.032, 8);
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) {
      if (i == 7 && j == 0) {
        EXPECT_EQ(window[j * 8 + i], 0.0f);
      } else {
        EXPECT_NEAR(window[j * 8 + i], 0.3f, 1e-6) << i << ", " << j;
      }
    }
  }
}

TEST(CropWindow, BilinearSamplesIgnoreMissingNeighbours) {
  OrthographicImage image(4, 4, 1000, 0.2, 0.5);
  std::fill(image.data().begin(), image.data().end(), 0.3f);
  image.at(1, 1) = 0.0f;
  image.at(1, 2) = 0.4f;
  // One window pixel smaller than an image pixel (one sample) at the corner of pixels (1..2, 1..2).
  const std::vector<float> between = crop_window(image, {{0.0, 0.0}, 0.0}, 0.0005, 1);
  EXPECT_NEAR(between[0], (0.3 + 0.3 + 0.4) / 3, 1e-6);
  // Right on the missing pixel there is no measurement.
  const std::vector<float> on_missing = crop_window(image, {image.point_of_pixel(1, 1), 0.0}, 0.0005, 1);
  EXPECT_EQ(on_missing[0], 0.0f);
}

TEST(CropWindow, BlobToTheImageRightAppearsBelowCentreAtQuarterTurn) {
  // Header: image point = centre + (dx cos a + dy sin a, -dx sin a + dy cos a); at a = pi/2 that is
  // centre + (dy, -dx), so image offset (+0.02, 0) is window offset dx = 0, dy = +0.02.
  const ImagePoint blob{0.012, -0.005};
  const WindowPose pose{{blob.x - 0.02, blob.y}, pi / 2};
  const OrthographicImage image = make_image(120, 100, 1000, [&](double x, double y) {
    return 0.35 - 0.05 * std::exp(-(std::pow(x - blob.x, 2) + std::pow(y - blob.y, 2)) / (2 * 0.003 * 0.003));
  });
  const double side_m = 0.064;
  const int size_px = 64;
  const std::vector<float> window = crop_window(image, pose, side_m, size_px);
  const auto nearest = std::min_element(window.begin(), window.end());  // the blob is nearest the camera
  const int index = static_cast<int>(nearest - window.begin());
  const double dx = window_offset_of_index(index % size_px, side_m, size_px);
  const double dy = window_offset_of_index(index / size_px, side_m, size_px);
  EXPECT_NEAR(dx, 0.0, 0.001);
  EXPECT_NEAR(dy, 0.02, 0.001);

  // Unrotated, the same blob is to the window's right.
  const std::vector<float> unrotated = crop_window(image, {pose.center, 0.0}, side_m, size_px);
  const int unrotated_index =
      static_cast<int>(std::min_element(unrotated.begin(), unrotated.end()) - unrotated.begin());
  EXPECT_NEAR(window_offset_of_index(unrotated_index % size_px, side_m, size_px), 0.02, 0.001);
  EXPECT_NEAR(window_offset_of_index(unrotated_index / size_px, side_m, size_px), 0.0, 0.001);
}

TEST(CropWindow, RampInImageXRunsDownTheWindowAtQuarterTurn) {
  const OrthographicImage image = make_image(80, 80, 1000, [](double x, double) { return 0.3 + 0.5 * x; });
  const int size_px = 16;
  const std::vector<float> window = crop_window(image, {{0.0, 0.0}, pi / 2}, 0.016, size_px);
  for (int j = 0; j < size_px; ++j) {
    for (int i = 1; i < size_px; ++i) EXPECT_NEAR(window[j * size_px + i], window[j * size_px], 1e-6);
    if (j > 0) {
      EXPECT_NEAR(window[j * size_px] - window[(j - 1) * size_px], 0.5 * 0.001, 1e-6);
    }
  }
  // At a = -pi/2 it runs up instead.
  const std::vector<float> reversed = crop_window(image, {{0.0, 0.0}, -pi / 2}, 0.016, size_px);
  EXPECT_NEAR(reversed[0] - reversed[(size_px - 1) * size_px], 15 * 0.5 * 0.001, 1e-6);
}

TEST(CropWindow, RandomPosesSampleAPlaneWhereTheHeaderSays) {
  // Bilinear interpolation is exact on a plane, so each window pixel (sampled once, k = 1) must equal
  // the plane at the image point the header's formula gives.
  std::mt19937 gen(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const auto plane = [](double x, double y) { return 0.3 + 0.4 * x - 0.7 * y; };
  const OrthographicImage image = make_image(200, 300, 1000, plane);
  for (int trial = 0; trial < 200; ++trial) {
    const WindowPose pose{{0.04 * unit(gen), 0.08 * unit(gen)}, pi * unit(gen)};
    const int size_px = 8 + static_cast<int>(16 * (unit(gen) + 1));  // the window stays inside the image
    const double side_m = size_px * (0.0012 + 0.0008 * unit(gen));   // window pixels 0.4 .. 2 mm: k = 1 or 2
    const std::vector<float> window = crop_window(image, pose, side_m, size_px);
    const bool single_sample = side_m / size_px * image.pixel_density() <= 1.0;
    // Nearest-pixel samples (k > 1) are off by up to half a pixel diagonal times the gradient.
    const double tolerance = single_sample ? 2e-6 : 0.5 * std::sqrt(2.0) * 0.001 * std::hypot(0.4, 0.7);
    for (int j = 0; j < size_px; ++j) {
      for (int i = 0; i < size_px; ++i) {
        const ImagePoint p =
            window_point(pose, window_offset_of_index(i, side_m, size_px), window_offset_of_index(j, side_m, size_px));
        ASSERT_NEAR(window[j * size_px + i], plane(p.x, p.y), tolerance)
            << "trial " << trial << " pixel " << i << ", " << j;
      }
    }
  }
}

// A part of a window is the window's own pixels, bit for bit, also where it reaches beyond the window
// (the grid continues: a larger window with the same pixel size and centre shifted to match).
TEST(CropWindow, PartIsTheSamePixelsOfTheWholeWindow) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  OrthographicImage image(120, 90, 1000, 0.2, 0.5);
  for (float& d : image.data()) d = unit(gen) < -0.9 ? 0.0f : static_cast<float>(0.3 + 0.05 * unit(gen));
  for (int trial = 0; trial < 20; ++trial) {
    const WindowPose pose{{0.02 * unit(gen), 0.02 * unit(gen)}, pi * unit(gen)};
    const int size_px = 40;
    const double side_m = trial % 2 == 0 ? 0.125 : 0.03;  // downsampled (k = 4) and bilinear (k = 1)
    const float outside = trial % 3 == 0 ? 0.33f : 0.0f;
    const std::vector<float> whole = crop_window(image, pose, side_m, size_px, outside);
    std::uniform_int_distribution<int> index(0, size_px);
    int c0 = index(gen), c1 = index(gen), r0 = index(gen), r1 = index(gen);
    if (c0 > c1) std::swap(c0, c1);
    if (r0 > r1) std::swap(r0, r1);
    const std::vector<float> part = crop_window_part(image, pose, side_m, size_px, c0, c1, r0, r1, outside);
    ASSERT_EQ(part.size(), static_cast<std::size_t>((c1 - c0) * (r1 - r0)));
    for (int j = r0; j < r1; ++j) {
      for (int i = c0; i < c1; ++i) {
        ASSERT_EQ(part[static_cast<std::size_t>((j - r0) * (c1 - c0) + (i - c0))], whole[j * size_px + i])
            << "trial " << trial << " pixel " << i << ", " << j;
      }
    }
  }
  // Beyond the window: the pixels of a window twice the size (same pixel size, same centre).
  const WindowPose pose{{0.003, -0.004}, 0.6};
  const std::vector<float> larger = crop_window(image, pose, 0.1, 40);
  const std::vector<float> beyond = crop_window_part(image, pose, 0.05, 20, -10, 30, -10, 30);
  ASSERT_EQ(beyond.size(), larger.size());
  for (std::size_t k = 0; k < larger.size(); ++k) EXPECT_NEAR(beyond[k], larger[k], 1e-6) << "pixel " << k;
  EXPECT_THROW(crop_window_part(image, pose, 0.05, 20, 5, 4, 0, 1), std::invalid_argument);
}

// The 64-pixel crop the policies cut from a 2000 px/m image (its cost: BM_CropWindow in bench/), at the
// native density (k = 1) and downsampled (k = 4): every window pixel is the plane at the point the
// header's formula gives, also off-centre and rotated.
TEST(CropWindow, SixtyFourPixelCropSamplesAPlaneAtNativeAndDownsampledDensity) {
  const auto plane = [](double x, double y) { return 0.3 + 0.4 * x - 0.7 * y; };
  const OrthographicImage image = make_image(400, 400, 2000, plane);  // 0.2 m: the rotated windows stay inside
  constexpr int size_px = 64;
  for (const double side_m : {0.032, 0.1}) {
    const bool single_sample = side_m / size_px * image.pixel_density() <= 1.0 + 1e-9;  // as crop_window
    EXPECT_EQ(single_sample, side_m == 0.032);
    // Bilinear samples are exact on a plane; nearest-pixel samples (k > 1) are off by up to half a pixel
    // diagonal times the gradient.
    const double tolerance = single_sample ? 2e-6 : 0.5 * std::sqrt(2.0) / 2000 * std::hypot(0.4, 0.7);
    for (int r = 0; r < 50; r += 7) {
      const WindowPose pose{{0.0001 * r, -0.0002 * r}, 0.7};
      const std::vector<float> window = crop_window(image, pose, side_m, size_px);
      ASSERT_EQ(window.size(), static_cast<std::size_t>(size_px * size_px));
      for (int j = 0; j < size_px; ++j) {
        for (int i = 0; i < size_px; ++i) {
          const ImagePoint p = window_point(pose, window_offset_of_index(i, side_m, size_px),
                                            window_offset_of_index(j, side_m, size_px));
          ASSERT_NEAR(window[j * size_px + i], plane(p.x, p.y), tolerance)
              << "side " << side_m << " shift " << r << " pixel " << i << ", " << j;
        }
      }
    }
  }
}

TEST(PatchWindow, AlignedCropThenPatchReproducesTheImageExactly) {
  // Holds at every quarter turn (they map the pixel grid onto itself) and for windows partly outside
  // the image, including no-measurement pixels.
  std::mt19937 gen(42);
  std::uniform_real_distribution<float> depth(0.25f, 0.35f);
  std::uniform_int_distribution<int> corner_px(-30, 30);
  std::uniform_int_distribution<int> quarter(0, 3);
  std::uniform_int_distribution<int> half_size_px(1, 20);
  OrthographicImage image(60, 50, 1000, 0.2, 0.5);
  for (float& d : image.data()) d = depth(gen) < 0.27f ? 0.0f : depth(gen);
  for (int trial = 0; trial < 100; ++trial) {
    const int size_px = 2 * half_size_px(gen);
    const WindowPose pose{{0.001 * corner_px(gen), 0.001 * corner_px(gen)}, quarter(gen) * pi / 2};
    const double side_m = 0.001 * size_px;
    const std::vector<float> window = crop_window(image, pose, side_m, size_px);
    std::vector<float> values = image.data();
    std::vector<float> from_nothing(values.size(), -1.0f);
    patch_window(image, values, pose, side_m, size_px, window, PatchMode::replace);
    patch_window(image, from_nothing, pose, side_m, size_px, window, PatchMode::replace);
    ASSERT_EQ(values, image.data()) << "trial " << trial;
    int written = 0;
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (from_nothing[k] == -1.0f) continue;
      ASSERT_EQ(from_nothing[k], image.data()[k]) << "trial " << trial;
      ++written;
    }
    // Exactly the image pixels under the footprint were written.
    const int u_first = std::max(0, 30 + static_cast<int>(std::lround(pose.center.x * 1000)) - size_px / 2);
    const int u_last = std::min(60, 30 + static_cast<int>(std::lround(pose.center.x * 1000)) + size_px / 2);
    const int v_first = std::max(0, 25 + static_cast<int>(std::lround(pose.center.y * 1000)) - size_px / 2);
    const int v_last = std::min(50, 25 + static_cast<int>(std::lround(pose.center.y * 1000)) + size_px / 2);
    EXPECT_EQ(written, std::max(0, u_last - u_first) * std::max(0, v_last - v_first)) << "trial " << trial;
  }
}

TEST(PatchWindow, RotatedCropThenPatchReproducesASmoothImage) {
  const auto bump = [](double x, double y) {
    return 0.35 - 0.05 * std::exp(-(std::pow(x - 0.004, 2) + std::pow(y + 0.003, 2)) / (2 * 0.02 * 0.02));
  };
  const OrthographicImage image = make_image(120, 120, 1000, bump);
  std::mt19937 gen(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const WindowPose pose{{0.01 * unit(gen), 0.01 * unit(gen)}, trial == 0 ? 0.7 : pi * unit(gen)};
    const int size_px = 48;
    const double side_m = 0.048;
    const std::vector<float> window = crop_window(image, pose, side_m, size_px);
    std::vector<float> values(image.data().size(), -1.0f);
    patch_window(image, values, pose, side_m, size_px, window, PatchMode::replace);
    int inside_count = 0;
    for (int v = 0; v < image.height(); ++v) {
      for (int u = 0; u < image.width(); ++u) {
        double dx = 0.0;
        double dy = 0.0;
        window_offset(pose, image.point_of_pixel(u, v), dx, dy);
        const double edge_distance_m = 0.5 * side_m - std::max(std::abs(dx), std::abs(dy));
        const float value = values[v * image.width() + u];
        if (std::abs(edge_distance_m) < 1e-9) continue;  // on the boundary: either is right
        if (edge_distance_m < 0) {
          ASSERT_EQ(value, -1.0f) << "outside pixel " << u << ", " << v << " written, trial " << trial;
          continue;
        }
        ++inside_count;
        // Two bilinear interpolations inside; the outer half window pixel is extrapolated from the rim.
        const double tolerance = edge_distance_m > 0.001 ? 1e-4 : 1.5e-3;
        ASSERT_NEAR(value, image.at(u, v), tolerance) << "pixel " << u << ", " << v << " trial " << trial;
      }
    }
    EXPECT_NEAR(inside_count, size_px * size_px, 2 * size_px) << "trial " << trial;
  }
}

TEST(PatchWindow, AddModeAddsInsideTheFootprintOnly) {
  const OrthographicImage image(20, 20, 1000, 0.2, 0.5);
  std::vector<float> values(400, 1.0f);
  const std::vector<float> window(16, 0.5f);
  patch_window(image, values, {{0.0, 0.0}, 0.0}, 0.004, 4, window, PatchMode::add);
  patch_window(image, values, {{0.0, 0.0}, 0.0}, 0.004, 4, window, PatchMode::add);
  for (int v = 0; v < 20; ++v) {
    for (int u = 0; u < 20; ++u) {
      const bool inside = u >= 8 && u < 12 && v >= 8 && v < 12;
      EXPECT_FLOAT_EQ(values[v * 20 + u], inside ? 2.0f : 1.0f) << u << ", " << v;
    }
  }
}

TEST(PatchWindow, MaskExcludesPixels) {
  const OrthographicImage image(20, 20, 1000, 0.2, 0.5);
  std::vector<float> values(400, 1.0f);
  // A window of 4 distinct values; the mask keeps only its left column.
  std::vector<float> window(16);
  for (int k = 0; k < 16; ++k) window[k] = 10.0f + k;
  std::vector<std::uint8_t> mask(16, 0);
  for (int j = 0; j < 4; ++j) mask[j * 4] = 1;
  patch_window(image, values, {{0.0, 0.0}, 0.0}, 0.004, 4, window, PatchMode::replace, &mask);
  for (int v = 0; v < 20; ++v) {
    for (int u = 0; u < 20; ++u) {
      const bool unmasked = u == 8 && v >= 8 && v < 12;
      EXPECT_FLOAT_EQ(values[v * 20 + u], unmasked ? 10.0f + 4 * (v - 8) : 1.0f) << u << ", " << v;
    }
  }

  // Rotated and at a coarser scale, masked values still do not bleed into their unmasked neighbours.
  std::vector<float> rotated(400, 1.0f);
  std::vector<float> uniform(16, 5.0f);
  for (int k = 0; k < 16; ++k) {
    if (mask[k] == 0) uniform[k] = 1000.0f;
  }
  patch_window(image, rotated, {{0.0, 0.0}, 0.3}, 0.012, 4, uniform, PatchMode::replace, &mask);
  int written = 0;
  for (const float value : rotated) {
    EXPECT_TRUE(value == 1.0f || value == 5.0f) << value;
    written += value == 5.0f ? 1 : 0;
  }
  EXPECT_GT(written, 20);
}

}  // namespace
}  // namespace pickahead
