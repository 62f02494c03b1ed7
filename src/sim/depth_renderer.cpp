#include "depth_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pickahead::sim {

double geom_half_extent(const mjModel* m, int g, const double* xmat, int k) {
  const double* size = m->geom_size + 3 * g;
  // Row k of the rotation: the world axis k expressed in the geom frame.
  const double r0 = std::abs(xmat[3 * k + 0]), r1 = std::abs(xmat[3 * k + 1]), r2 = std::abs(xmat[3 * k + 2]);
  switch (m->geom_type[g]) {
    case mjGEOM_BOX: return r0 * size[0] + r1 * size[1] + r2 * size[2];
    case mjGEOM_SPHERE: return size[0];
    case mjGEOM_CYLINDER: return r2 * size[1] + size[0] * std::sqrt(std::max(0.0, 1.0 - r2 * r2));
    case mjGEOM_CAPSULE: return r2 * size[1] + size[0];
    default: return m->geom_rbound[g];  // meshes and others: the bounding sphere
  }
}

RenderedView render_view(const mjModel* m, const mjData* d, const OrthographicImage& geometry,
                         const std::vector<bool>& visible_groups) {
  if (geometry.camera().a != 0.0) throw std::invalid_argument("render_view: camera yaw must be 0");
  RenderedView view{geometry, {}};
  const int width = geometry.width(), height = geometry.height();
  const double camera_z = geometry.camera().z;
  auto& depth = view.depth.data();
  depth.assign(static_cast<std::size_t>(width) * height, static_cast<float>(camera_z));  // table plane
  view.geom.assign(depth.size(), -1);
  std::vector<double> best(depth.size(), camera_z);

  const double density = geometry.pixel_density();
  const double vec[3] = {0, 0, -1};
  for (int g = 0; g < m->ngeom; ++g) {
    const int group = m->geom_group[g];
    if (group < 0 || group >= static_cast<int>(visible_groups.size()) || !visible_groups[group]) continue;
    if (m->geom_type[g] == mjGEOM_PLANE) continue;
    const double* pos = d->geom_xpos + 3 * g;
    const double* mat = d->geom_xmat + 9 * g;
    const double ex = geom_half_extent(m, g, mat, 0), ey = geom_half_extent(m, g, mat, 1);
    // Footprint in pixels (image y points along world -y).
    const ImagePoint lo = geometry.world_to_image(pos[0] - ex, pos[1] + ey);
    const ImagePoint hi = geometry.world_to_image(pos[0] + ex, pos[1] - ey);
    const int u0 = std::max(0, static_cast<int>(std::floor(lo.x * density + width / 2.0)));
    const int u1 = std::min(width - 1, static_cast<int>(std::ceil(hi.x * density + width / 2.0)));
    const int v0 = std::max(0, static_cast<int>(std::floor(lo.y * density + height / 2.0)));
    const int v1 = std::min(height - 1, static_cast<int>(std::ceil(hi.y * density + height / 2.0)));
    if (u0 > u1 || v0 > v1) continue;
    const bool is_mesh = m->geom_type[g] == mjGEOM_MESH;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        double wx, wy;
        geometry.image_to_world(geometry.point_of_pixel(u, v), wx, wy);
        const double pnt[3] = {wx, wy, camera_z};
        const double dist = is_mesh ? mj_rayMesh(m, d, g, pnt, vec)
                                    : mju_rayGeom(pos, mat, m->geom_size + 3 * g, pnt, vec, m->geom_type[g]);
        const std::size_t i = static_cast<std::size_t>(v) * width + u;
        if (dist >= 0 && dist < best[i]) {
          best[i] = dist;
          view.geom[i] = g;
        }
      }
    }
  }
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<float>(best[i]);
  return view;
}

RgbImage shade(const mjModel* m, const RenderedView& view) {
  RgbImage image{view.depth.width(), view.depth.height(), {}};
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  const double camera_z = view.depth.camera().z;
  for (std::size_t i = 0; i < view.geom.size(); ++i) {
    const int g = view.geom[i];
    const float* rgba = g >= 0 ? m->geom_rgba + 4 * g : m->geom_rgba;  // geom 0 is the table plane
    // Brighter with height, so that stacked objects read apart.
    const double height = camera_z - view.depth.data()[i];
    const double light = std::clamp(0.65 + 3.0 * height, 0.0, 1.0);
    for (int c = 0; c < 3; ++c) {
      image.rgb[3 * i + c] = static_cast<std::uint8_t>(std::clamp(255.0 * rgba[c] * light, 0.0, 255.0));
    }
  }
  return image;
}

}  // namespace pickahead::sim
