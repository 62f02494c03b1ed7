#pragma once
// Top-down orthographic height map by vertical ray casting, only against the geoms whose footprint
// covers a pixel (much cheaper than mj_ray against every geom for every pixel).

#include <mujoco/mujoco.h>

#include <vector>

#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead::sim {

struct RenderedView {
  OrthographicImage depth;  // meters from the camera plane
  std::vector<int> geom;    // geom hit per pixel, -1 for the table plane
};

// Renders geoms whose group has visible[group] != 0 (the gripper's group is left out) into an image of
// the given geometry (camera yaw must be 0: image x = world x). The table plane z = 0 is the background.
RenderedView render_view(const mjModel* model, const mjData* data, const OrthographicImage& geometry,
                         const std::vector<bool>& visible_groups);

RgbImage shade(const mjModel* model, const RenderedView& view);

// Half extent of a geom along world axis k (0..2) given its world rotation matrix (row-major 3x3).
double geom_half_extent(const mjModel* model, int geom, const double* xmat, int k);

}  // namespace pickahead::sim
