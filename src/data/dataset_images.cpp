// The images table: depth images stored as lossless 16-bit PNG with their geometry.
#include <stdexcept>

#include "dataset_impl.hpp"
#include "pickahead/image/png_codec.hpp"

namespace pickahead {

namespace {

using sql::Rows;
using sql::Transaction;
using dataset_storage::EncodedImage;
using dataset_storage::encode_image;

}  // namespace

namespace dataset_storage {

EncodedImage encode_image(const OrthographicImage& image) {
  if (image.empty()) throw std::invalid_argument("dataset: cannot store an empty image");
  // With the same text chunks as write_depth_png, so that a blob saved to a file (e.g. sqlite3's
  // writefile()) reads back with read_depth_png. The columns stay authoritative.
  return {&image, encode_depth_png(image)};
}

}  // namespace dataset_storage

std::int64_t Dataset::Impl::insert_image(const EncodedImage& encoded) {
  const OrthographicImage& image = *encoded.image;
  const CameraPose& camera = image.camera();
  const Rows rows = db->query(
      "INSERT INTO images (width, height, pixel_density_px_per_m, depth_min_m, depth_max_m, camera_x, camera_y, "
      "camera_z, camera_a, data) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) RETURNING id",
      {std::int64_t{image.width()}, std::int64_t{image.height()}, image.pixel_density(), image.depth_min_m(),
       image.depth_max_m(), camera.x, camera.y, camera.z, camera.a, sql::Blob{encoded.png}},
      "cannot insert image");
  return rows.int64(0, 0);
}

std::int64_t Dataset::store_image(const OrthographicImage& image) {
  impl_->require_writable("store an image");
  const EncodedImage encoded = encode_image(image);
  Transaction transaction(*impl_->db, true);
  const std::int64_t id = impl_->insert_image(encoded);
  transaction.commit();
  return id;
}

OrthographicImage Dataset::load_image(std::int64_t id) const {
  const std::string name = "image " + std::to_string(id);
  const Rows rows = impl_->db->query(
      "SELECT width, height, pixel_density_px_per_m, depth_min_m, depth_max_m, camera_x, camera_y, camera_z, "
      "camera_a, data FROM images WHERE id = ?1",
      {id}, "cannot read " + name);
  if (rows.empty()) impl_->db->fail(name + " does not exist");
  OrthographicImage image;
  try {
    image = OrthographicImage(rows.integer(0, 0), rows.integer(0, 1), rows.real(0, 2), rows.real(0, 3),
                              rows.real(0, 4), CameraPose{rows.real(0, 5), rows.real(0, 6), rows.real(0, 7), rows.real(0, 8)});
  } catch (const std::invalid_argument& error) {
    impl_->db->fail(name + " has bad geometry: " + error.what());
  }
  try {
    image.from_u16(decode_grey16_png(rows.blob(0, 9), image.width(), image.height()).values);
  } catch (const std::runtime_error& error) {
    impl_->db->fail(name + ": data does not decode: " + error.what());
  }
  return image;
}

}  // namespace pickahead
