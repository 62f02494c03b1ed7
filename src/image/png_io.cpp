#include "pickahead/image/png_io.hpp"

#include <png.h>

#include <cerrno>
#include <charconv>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <system_error>

namespace pickahead {

namespace {

// libpng reports errors by calling an error function that must not return. Throwing C++ exceptions
// through libpng's C frames is undefined, so the error function records the message and longjmps back
// to a setjmp in one of the small "step" functions below. Those functions hold only trivially
// destructible locals, so the longjmp skips no destructor; all C++ allocation happens between steps.
struct PngErrorContext {
  char message[256] = {};
};

extern "C" void record_png_error(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngErrorContext*>(png_get_error_ptr(png));
  std::snprintf(context->message, sizeof(context->message), "%s", message != nullptr ? message : "unknown");
  png_longjmp(png, 1);
}

extern "C" void ignore_png_warning(png_structp /*png*/, png_const_charp /*message*/) {}

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("PNG '" + path + "': " + problem);
}

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// ---- writing ----

class PngWriter {
 public:
  explicit PngWriter(const std::string& path) : path_(path) {
    file_.reset(std::fopen(path.c_str(), "wb"));
    if (!file_) fail(path, std::string("cannot open for writing: ") + std::strerror(errno));
    png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors_, record_png_error, ignore_png_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      release();  // the destructor does not run when the constructor throws
      fail(path, "libpng could not allocate its write structures");
    }
  }
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;
  ~PngWriter() { release(); }

  // rows: one pointer per row to the row's bytes in PNG order (16-bit samples big-endian).
  void write(int width, int height, int bit_depth, int color_type, const std::vector<png_text>& texts,
             png_bytepp rows) {
    if (!write_step(width, height, bit_depth, color_type, texts.data(), static_cast<int>(texts.size()), rows)) {
      abandon(std::string("libpng: ") + errors_.message);
    }
    if (std::fflush(file_.get()) != 0 || std::ferror(file_.get()) != 0) {
      abandon(std::string("write failed: ") + std::strerror(errno));
    }
    if (std::fclose(file_.release()) != 0) abandon(std::string("close failed: ") + std::strerror(errno));
    finished_ = true;
  }

 private:
  bool write_step(int width, int height, int bit_depth, int color_type, const png_text* texts, int text_count,
                  png_bytepp rows) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_init_io(png_, file_.get());
    png_set_IHDR(png_, info_, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth, color_type,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (text_count > 0) png_set_text(png_, info_, texts, text_count);
    png_write_info(png_, info_);
    png_write_image(png_, rows);
    png_write_end(png_, nullptr);
    return true;
  }

  [[noreturn]] void abandon(const std::string& problem) { fail(path_, problem); }

  void release() {
    png_destroy_write_struct(&png_, &info_);
    if (!finished_) {
      file_.reset();
      std::remove(path_.c_str());  // do not leave a truncated file behind
    }
  }

  std::string path_;
  FilePtr file_;
  PngErrorContext errors_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
  bool finished_ = false;
};

// ---- reading ----

struct PngHeader {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  int channels = 0;
  std::size_t row_bytes = 0;
};

class PngReader {
 public:
  explicit PngReader(const std::string& path) : path_(path) {
    file_.reset(std::fopen(path.c_str(), "rb"));
    if (!file_) fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
    png_byte signature[8] = {};
    const std::size_t signature_bytes = std::fread(signature, 1, sizeof(signature), file_.get());
    if (signature_bytes != sizeof(signature) || png_sig_cmp(signature, 0, sizeof(signature)) != 0) {
      fail(path, "not a PNG file (bad signature)");
    }
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors_, record_png_error, ignore_png_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      png_destroy_read_struct(&png_, &info_, nullptr);  // the destructor does not run when we throw here
      fail(path, "libpng could not allocate its read structures");
    }
  }
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;
  ~PngReader() { png_destroy_read_struct(&png_, &info_, nullptr); }

  // expand_to_rgb8: convert palette, grey, alpha and 16-bit images to 8-bit RGB.
  PngHeader read_header(bool expand_to_rgb8) {
    PngHeader header;
    if (!header_step(expand_to_rgb8, header)) fail(path_, std::string("libpng: ") + errors_.message);
    return header;
  }

  // Text chunks seen so far (those before the image data).
  std::map<std::string, std::string> texts() const {
    std::map<std::string, std::string> result;
    png_textp texts = nullptr;
    int count = 0;
    png_get_text(png_, info_, &texts, &count);
    for (int k = 0; k < count; ++k) {
      result[texts[k].key] = std::string(texts[k].text != nullptr ? texts[k].text : "", texts[k].text_length);
    }
    return result;
  }

  void read_rows(png_bytepp rows) {
    if (!rows_step(rows)) fail(path_, std::string("libpng: ") + errors_.message);
  }

 private:
  bool header_step(bool expand_to_rgb8, PngHeader& header) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_init_io(png_, file_.get());
    png_set_sig_bytes(png_, 8);
    png_read_info(png_, info_);
    if (expand_to_rgb8) {
      png_set_expand(png_);  // palette -> RGB, low-bit grey -> 8 bit, tRNS -> alpha
      png_set_strip_16(png_);
      png_set_strip_alpha(png_);
      png_set_gray_to_rgb(png_);
    }
    png_set_interlace_handling(png_);
    png_read_update_info(png_, info_);
    header.width = png_get_image_width(png_, info_);
    header.height = png_get_image_height(png_, info_);
    header.bit_depth = png_get_bit_depth(png_, info_);
    header.color_type = png_get_color_type(png_, info_);
    header.channels = png_get_channels(png_, info_);
    header.row_bytes = png_get_rowbytes(png_, info_);
    return true;
  }

  bool rows_step(png_bytepp rows) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_read_image(png_, rows);
    png_read_end(png_, nullptr);
    return true;
  }

  std::string path_;
  FilePtr file_;
  PngErrorContext errors_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

std::vector<png_bytep> row_pointers(std::vector<std::uint8_t>& bytes, std::size_t row_bytes, std::size_t rows) {
  std::vector<png_bytep> pointers(rows);
  for (std::size_t r = 0; r < rows; ++r) pointers[r] = bytes.data() + r * row_bytes;
  return pointers;
}

void check_dimensions(const std::string& path, const PngHeader& header) {
  constexpr png_uint_32 max_side_px = static_cast<png_uint_32>(std::numeric_limits<int>::max());
  if (header.width == 0 || header.height == 0 || header.width > max_side_px || header.height > max_side_px) {
    fail(path, "unsupported size " + std::to_string(header.width) + " x " + std::to_string(header.height));
  }
}

// Shortest text that reads back as exactly the same double (locale independent).
std::string format_exact(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

// Parses whitespace-separated doubles; throws the caller's message when the text is not exactly `count`
// numbers.
std::vector<double> parse_numbers(const std::string& path, const std::string& key, const std::string& text,
                                  std::size_t count) {
  std::vector<double> numbers;
  const char* cursor = text.data();
  const char* const end = text.data() + text.size();
  const auto skip_space = [&] {
    while (cursor != end && (*cursor == ' ' || *cursor == '\t' || *cursor == '\n' || *cursor == '\r')) ++cursor;
  };
  skip_space();
  while (cursor != end) {
    double value = 0.0;
    const auto result = std::from_chars(cursor, end, value);
    if (result.ec != std::errc() || (result.ptr != end && *result.ptr != ' ' && *result.ptr != '\t' &&
                                     *result.ptr != '\n' && *result.ptr != '\r')) {
      numbers.clear();
      break;
    }
    numbers.push_back(value);
    cursor = result.ptr;
    skip_space();
  }
  if (numbers.size() != count) {
    fail(path, "bad metadata " + key + " = '" + text + "' (expected " + std::to_string(count) + " number" +
                   (count == 1 ? "" : "s") + ")");
  }
  return numbers;
}

const std::string density_key = "pickahead.pixel_density";
const std::string depth_min_key = "pickahead.depth_min";
const std::string depth_max_key = "pickahead.depth_max";
const std::string camera_key = "pickahead.camera";

png_text make_text(const std::string& key, const std::string& value) {
  png_text text{};
  text.compression = PNG_TEXT_COMPRESSION_NONE;
  // libpng copies the strings in png_set_text and does not modify them.
  text.key = const_cast<char*>(key.c_str());
  text.text = const_cast<char*>(value.c_str());
  text.text_length = value.size();
  return text;
}

void check_rgb_layout(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0) {
    throw std::invalid_argument("write_rgb_png '" + path + "': size must be positive, got " +
                                std::to_string(image.width) + " x " + std::to_string(image.height));
  }
  const std::size_t expected = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
  if (image.rgb.size() != expected) {
    throw std::invalid_argument("write_rgb_png '" + path + "': rgb has " + std::to_string(image.rgb.size()) +
                                " bytes, expected " + std::to_string(expected));
  }
}

}  // namespace

void write_depth_png(const std::string& path, const OrthographicImage& image) {
  if (image.empty()) fail(path, "cannot write an empty image");
  const std::size_t width = static_cast<std::size_t>(image.width());
  const std::size_t height = static_cast<std::size_t>(image.height());
  const std::vector<std::uint16_t> values = image.to_u16();
  std::vector<std::uint8_t> bytes(values.size() * 2);
  for (std::size_t k = 0; k < values.size(); ++k) {  // PNG stores 16-bit samples big-endian
    bytes[2 * k] = static_cast<std::uint8_t>(values[k] >> 8);
    bytes[2 * k + 1] = static_cast<std::uint8_t>(values[k] & 0xff);
  }
  std::vector<png_bytep> rows = row_pointers(bytes, width * 2, height);

  const CameraPose& camera = image.camera();
  const std::string density = format_exact(image.pixel_density());
  const std::string depth_min = format_exact(image.depth_min_m());
  const std::string depth_max = format_exact(image.depth_max_m());
  const std::string camera_text = format_exact(camera.x) + " " + format_exact(camera.y) + " " + format_exact(camera.z) +
                                  " " + format_exact(camera.a);
  const std::vector<png_text> texts = {make_text(density_key, density), make_text(depth_min_key, depth_min),
                                       make_text(depth_max_key, depth_max), make_text(camera_key, camera_text)};

  PngWriter writer(path);
  writer.write(image.width(), image.height(), 16, PNG_COLOR_TYPE_GRAY, texts, rows.data());
}

OrthographicImage read_depth_png(const std::string& path) {
  PngReader reader(path);
  const PngHeader header = reader.read_header(false);
  check_dimensions(path, header);
  if (header.color_type != PNG_COLOR_TYPE_GRAY || header.bit_depth != 16) {
    fail(path, "expected a 16-bit greyscale PNG, got bit depth " + std::to_string(header.bit_depth) +
                   " and colour type " + std::to_string(header.color_type));
  }

  const OrthographicImage defaults;
  double density = defaults.pixel_density();
  double depth_min = defaults.depth_min_m();
  double depth_max = defaults.depth_max_m();
  CameraPose camera;
  const std::map<std::string, std::string> texts = reader.texts();
  if (auto it = texts.find(density_key); it != texts.end()) density = parse_numbers(path, it->first, it->second, 1)[0];
  if (auto it = texts.find(depth_min_key); it != texts.end()) {
    depth_min = parse_numbers(path, it->first, it->second, 1)[0];
  }
  if (auto it = texts.find(depth_max_key); it != texts.end()) {
    depth_max = parse_numbers(path, it->first, it->second, 1)[0];
  }
  if (auto it = texts.find(camera_key); it != texts.end()) {
    const std::vector<double> pose = parse_numbers(path, it->first, it->second, 4);
    camera = {pose[0], pose[1], pose[2], pose[3]};
  }

  OrthographicImage image;
  try {
    image = OrthographicImage(static_cast<int>(header.width), static_cast<int>(header.height), density, depth_min,
                              depth_max, camera);
  } catch (const std::invalid_argument& error) {
    fail(path, std::string("bad metadata: ") + error.what());
  }

  std::vector<std::uint8_t> bytes(header.row_bytes * header.height);
  std::vector<png_bytep> rows = row_pointers(bytes, header.row_bytes, header.height);
  reader.read_rows(rows.data());

  const std::size_t width = header.width;
  std::vector<std::uint16_t> values(width * header.height);
  for (std::size_t r = 0; r < header.height; ++r) {
    const std::uint8_t* row = rows[r];
    for (std::size_t c = 0; c < width; ++c) {
      values[r * width + c] = static_cast<std::uint16_t>((row[2 * c] << 8) | row[2 * c + 1]);
    }
  }
  image.from_u16(values);
  return image;
}

void write_rgb_png(const std::string& path, const RgbImage& image) {
  check_rgb_layout(path, image);
  std::vector<std::uint8_t> bytes = image.rgb;  // libpng wants non-const row pointers
  std::vector<png_bytep> rows =
      row_pointers(bytes, static_cast<std::size_t>(image.width) * 3, static_cast<std::size_t>(image.height));
  PngWriter writer(path);
  writer.write(image.width, image.height, 8, PNG_COLOR_TYPE_RGB, {}, rows.data());
}

RgbImage read_rgb_png(const std::string& path) {
  PngReader reader(path);
  const PngHeader header = reader.read_header(true);
  check_dimensions(path, header);
  if (header.channels != 3 || header.bit_depth != 8) {
    fail(path, "could not convert to 8-bit RGB (bit depth " + std::to_string(header.bit_depth) + ", " +
                   std::to_string(header.channels) + " channels)");
  }
  RgbImage image;
  image.width = static_cast<int>(header.width);
  image.height = static_cast<int>(header.height);
  std::vector<std::uint8_t> bytes(header.row_bytes * header.height);
  std::vector<png_bytep> rows = row_pointers(bytes, header.row_bytes, header.height);
  reader.read_rows(rows.data());
  const std::size_t packed_row_bytes = static_cast<std::size_t>(image.width) * 3;
  image.rgb.resize(packed_row_bytes * header.height);
  for (std::size_t r = 0; r < header.height; ++r) {
    std::memcpy(image.rgb.data() + r * packed_row_bytes, rows[r], packed_row_bytes);
  }
  return image;
}

}  // namespace pickahead
