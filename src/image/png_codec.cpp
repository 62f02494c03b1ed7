#include "pickahead/image/png_codec.hpp"

#include <png.h>

#include <charconv>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "pickahead/image/format_exact.hpp"

namespace pickahead {

namespace {

// libpng reports errors by calling an error function that must not return. Throwing C++ exceptions
// through libpng's C frames is undefined, so the error function records the message and longjmps back
// to a setjmp in one of the small "step" functions below. Those functions hold only trivially
// destructible locals, so the longjmp skips no destructor; C++ allocation happens between steps, or in
// the I/O callbacks with any exception caught before control returns to libpng.
// The callbacks have C linkage, so their names are global symbols despite the anonymous namespace:
// hence the prefix.
struct PngErrorContext {
  char message[256] = {};
};

extern "C" void pickahead_png_record_error(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngErrorContext*>(png_get_error_ptr(png));
  std::snprintf(context->message, sizeof(context->message), "%s", message != nullptr ? message : "unknown");
  png_longjmp(png, 1);
}

extern "C" void pickahead_png_ignore_warning(png_structp /*png*/, png_const_charp /*message*/) {}

[[noreturn]] void fail(const std::string& problem) { throw std::runtime_error(problem); }

// ---- encoding ----

struct OutputBuffer {
  std::vector<std::uint8_t> bytes;
};

extern "C" void pickahead_png_append_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* output = static_cast<OutputBuffer*>(png_get_io_ptr(png));
  bool ok = true;
  try {
    output->bytes.insert(output->bytes.end(), data, data + length);
  } catch (...) {  // bad_alloc must not unwind through libpng; report it the libpng way instead
    ok = false;
  }
  if (!ok) png_error(png, "out of memory while encoding");
}

extern "C" void pickahead_png_flush_nothing(png_structp /*png*/) {}

class PngEncoder {
 public:
  PngEncoder() {
    png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors_, pickahead_png_record_error, pickahead_png_ignore_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      png_destroy_write_struct(&png_, &info_);  // the destructor does not run when the constructor throws
      fail("libpng could not allocate its write structures");
    }
  }
  PngEncoder(const PngEncoder&) = delete;
  PngEncoder& operator=(const PngEncoder&) = delete;
  ~PngEncoder() { png_destroy_write_struct(&png_, &info_); }

  // rows: one pointer per row to the row's bytes in PNG order (16-bit samples big-endian).
  std::vector<std::uint8_t> encode(int width, int height, int bit_depth, int color_type,
                                   const std::vector<png_text>& texts, png_bytepp rows) {
    if (!encode_step(width, height, bit_depth, color_type, texts.data(), static_cast<int>(texts.size()), rows)) {
      fail(std::string("libpng: ") + errors_.message);
    }
    return std::move(output_.bytes);
  }

 private:
  bool encode_step(int width, int height, int bit_depth, int color_type, const png_text* texts, int text_count,
                   png_bytepp rows) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_set_write_fn(png_, &output_, pickahead_png_append_bytes, pickahead_png_flush_nothing);
    png_set_IHDR(png_, info_, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth, color_type,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (text_count > 0) png_set_text(png_, info_, texts, text_count);
    png_write_info(png_, info_);
    png_write_image(png_, rows);
    png_write_end(png_, nullptr);
    return true;
  }

  PngErrorContext errors_;
  OutputBuffer output_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

// ---- decoding ----

struct InputBuffer {
  std::span<const std::uint8_t> bytes;
  std::size_t position = 0;
};

extern "C" void pickahead_png_read_bytes(png_structp png, png_bytep out, png_size_t length) {
  auto* input = static_cast<InputBuffer*>(png_get_io_ptr(png));
  if (length > input->bytes.size() - input->position) png_error(png, "PNG data is truncated");
  std::memcpy(out, input->bytes.data() + input->position, length);
  input->position += length;
}

struct PngHeader {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  int channels = 0;
  std::size_t row_bytes = 0;
};

class PngDecoder {
 public:
  explicit PngDecoder(std::span<const std::uint8_t> png) {
    constexpr std::size_t signature_bytes = 8;
    if (png.data() == nullptr || png.size() < signature_bytes || png_sig_cmp(png.data(), 0, signature_bytes) != 0) {
      fail("not PNG data (bad signature, " + std::to_string(png.size()) + " bytes)");
    }
    input_.bytes = png;
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors_, pickahead_png_record_error, pickahead_png_ignore_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      png_destroy_read_struct(&png_, &info_, nullptr);  // the destructor does not run when we throw here
      fail("libpng could not allocate its read structures");
    }
  }
  PngDecoder(const PngDecoder&) = delete;
  PngDecoder& operator=(const PngDecoder&) = delete;
  ~PngDecoder() { png_destroy_read_struct(&png_, &info_, nullptr); }

  // expand_to_rgb8: convert palette, grey, alpha and 16-bit images to 8-bit RGB.
  PngHeader read_header(bool expand_to_rgb8) {
    PngHeader header;
    if (!header_step(expand_to_rgb8, header)) fail(std::string("libpng: ") + errors_.message);
    return header;
  }

  // Text chunks seen so far (those before the image data).
  PngTexts texts() const {
    PngTexts result;
    png_textp texts = nullptr;
    int count = 0;
    png_get_text(png_, info_, &texts, &count);
    for (int k = 0; k < count; ++k) {
      result.emplace_back(texts[k].key, std::string(texts[k].text != nullptr ? texts[k].text : "", texts[k].text_length));
    }
    return result;
  }

  void read_rows(png_bytepp rows) {
    if (!rows_step(rows)) fail(std::string("libpng: ") + errors_.message);
  }

 private:
  bool header_step(bool expand_to_rgb8, PngHeader& header) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_set_read_fn(png_, &input_, pickahead_png_read_bytes);
    png_read_info(png_, info_);
    if (expand_to_rgb8) {
      png_set_expand(png_);  // palette -> RGB, low-bit grey -> 8 bit, tRNS -> alpha
      png_set_strip_16(png_);
      png_set_strip_alpha(png_);
      png_set_gray_to_rgb(png_);
    }
    png_set_interlace_handling(png_);  // we never write interlaced PNGs, but accept them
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
    // Reading to the end checks the trailing chunks and IEND, so truncated data is an error rather
    // than an image that happens to have all its rows.
    png_read_end(png_, nullptr);
    return true;
  }

  PngErrorContext errors_;
  InputBuffer input_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

std::vector<png_bytep> row_pointers(std::vector<std::uint8_t>& bytes, std::size_t row_bytes, std::size_t rows) {
  std::vector<png_bytep> pointers(rows);
  for (std::size_t r = 0; r < rows; ++r) pointers[r] = bytes.data() + r * row_bytes;
  return pointers;
}

// Decodes all rows into one buffer of header.row_bytes per row.
std::vector<std::uint8_t> read_pixels(PngDecoder& decoder, const PngHeader& header) {
  std::vector<std::uint8_t> bytes(header.row_bytes * header.height);
  std::vector<png_bytep> rows = row_pointers(bytes, header.row_bytes, header.height);
  decoder.read_rows(rows.data());
  return bytes;
}

void check_dimensions(const PngHeader& header) {
  constexpr png_uint_32 max_side_px = static_cast<png_uint_32>(std::numeric_limits<int>::max());
  if (header.width == 0 || header.height == 0 || header.width > max_side_px || header.height > max_side_px) {
    fail("unsupported size " + std::to_string(header.width) + " x " + std::to_string(header.height));
  }
}

// count: values (or bytes) given for `per_pixel` values per pixel.
void check_size(const char* caller, int width, int height, std::size_t count, std::size_t per_pixel,
                const char* unit) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument(std::string(caller) + ": size must be positive, got " + std::to_string(width) + " x " +
                                std::to_string(height));
  }
  const std::size_t expected = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * per_pixel;
  if (count != expected) {
    throw std::invalid_argument(std::string(caller) + ": expected " + std::to_string(expected) + " " + unit + ", got " +
                                std::to_string(count));
  }
}

std::vector<png_text> text_chunks(const PngTexts& texts) {
  std::vector<png_text> chunks;
  chunks.reserve(texts.size());
  for (const auto& [key, value] : texts) {
    png_text text{};
    text.compression = PNG_TEXT_COMPRESSION_NONE;
    // libpng copies the strings in png_set_text and does not modify them.
    text.key = const_cast<char*>(key.c_str());
    text.text = const_cast<char*>(value.c_str());
    text.text_length = value.size();
    chunks.push_back(text);
  }
  return chunks;
}

// ---- depth metadata ----

const std::string density_key = "pickahead.pixel_density";
const std::string depth_min_key = "pickahead.depth_min";
const std::string depth_max_key = "pickahead.depth_max";
const std::string camera_key = "pickahead.camera";

// Parses whitespace-separated doubles; throws naming the key when the text is not exactly `count` numbers.
std::vector<double> parse_numbers(const std::string& key, const std::string& text, std::size_t count) {
  std::vector<double> numbers;
  const char* cursor = text.data();
  const char* const end = text.data() + text.size();
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  const auto skip_space = [&] {
    while (cursor != end && is_space(*cursor)) ++cursor;
  };
  skip_space();
  while (cursor != end) {
    double value = 0.0;
    const auto result = std::from_chars(cursor, end, value);
    if (result.ec != std::errc() || (result.ptr != end && !is_space(*result.ptr))) {
      numbers.clear();
      break;
    }
    numbers.push_back(value);
    cursor = result.ptr;
    skip_space();
  }
  if (numbers.size() != count) {
    fail("bad metadata " + key + " = '" + text + "' (expected " + std::to_string(count) + " number" +
         (count == 1 ? "" : "s") + ")");
  }
  return numbers;
}

// The last chunk with the key, as a reader that collects the chunks into a map would see it.
const std::string* find_text(const PngTexts& texts, const std::string& key) {
  const std::string* found = nullptr;
  for (const auto& [k, value] : texts) {
    if (k == key) found = &value;
  }
  return found;
}

}  // namespace

std::vector<std::uint8_t> encode_grey16_png(const Grey16Image& image) {
  check_size("encode_grey16_png", image.width, image.height, image.values.size(), 1, "values");
  std::vector<std::uint8_t> bytes(image.values.size() * 2);
  for (std::size_t k = 0; k < image.values.size(); ++k) {  // PNG stores 16-bit samples big-endian
    bytes[2 * k] = static_cast<std::uint8_t>(image.values[k] >> 8);
    bytes[2 * k + 1] = static_cast<std::uint8_t>(image.values[k] & 0xff);
  }
  std::vector<png_bytep> rows =
      row_pointers(bytes, static_cast<std::size_t>(image.width) * 2, static_cast<std::size_t>(image.height));
  PngEncoder encoder;
  return encoder.encode(image.width, image.height, 16, PNG_COLOR_TYPE_GRAY, text_chunks(image.texts), rows.data());
}

Grey16Image decode_grey16_png(std::span<const std::uint8_t> png, int expected_width, int expected_height) {
  PngDecoder decoder(png);
  const PngHeader header = decoder.read_header(false);
  if (header.color_type != PNG_COLOR_TYPE_GRAY || header.bit_depth != 16) {
    fail("expected a 16-bit greyscale PNG, got bit depth " + std::to_string(header.bit_depth) + " and colour type " +
         std::to_string(header.color_type));
  }
  if (expected_width > 0 || expected_height > 0) {
    if (header.width != static_cast<png_uint_32>(expected_width) ||
        header.height != static_cast<png_uint_32>(expected_height)) {
      fail("PNG is " + std::to_string(header.width) + " x " + std::to_string(header.height) + ", expected " +
           std::to_string(expected_width) + " x " + std::to_string(expected_height));
    }
  }
  check_dimensions(header);
  if (header.row_bytes != std::size_t{header.width} * 2) fail("unexpected row size " + std::to_string(header.row_bytes));

  Grey16Image image;
  image.width = static_cast<int>(header.width);
  image.height = static_cast<int>(header.height);
  image.texts = decoder.texts();
  const std::vector<std::uint8_t> bytes = read_pixels(decoder, header);
  image.values.resize(bytes.size() / 2);
  for (std::size_t k = 0; k < image.values.size(); ++k) {
    image.values[k] = static_cast<std::uint16_t>((bytes[2 * k] << 8) | bytes[2 * k + 1]);
  }
  return image;
}

std::vector<std::uint8_t> encode_rgb_png(const RgbImage& image) {
  check_size("encode_rgb_png", image.width, image.height, image.rgb.size(), 3, "bytes");
  std::vector<std::uint8_t> bytes = image.rgb;  // libpng wants non-const row pointers
  std::vector<png_bytep> rows =
      row_pointers(bytes, static_cast<std::size_t>(image.width) * 3, static_cast<std::size_t>(image.height));
  PngEncoder encoder;
  return encoder.encode(image.width, image.height, 8, PNG_COLOR_TYPE_RGB, {}, rows.data());
}

RgbImage decode_rgb_png(std::span<const std::uint8_t> png) {
  PngDecoder decoder(png);
  const PngHeader header = decoder.read_header(true);
  check_dimensions(header);
  if (header.channels != 3 || header.bit_depth != 8) {
    fail("could not convert to 8-bit RGB (bit depth " + std::to_string(header.bit_depth) + ", " +
         std::to_string(header.channels) + " channels)");
  }
  RgbImage image;
  image.width = static_cast<int>(header.width);
  image.height = static_cast<int>(header.height);
  const std::vector<std::uint8_t> bytes = read_pixels(decoder, header);
  const std::size_t packed_row_bytes = static_cast<std::size_t>(image.width) * 3;
  image.rgb.resize(packed_row_bytes * header.height);
  for (std::size_t r = 0; r < header.height; ++r) {
    std::memcpy(image.rgb.data() + r * packed_row_bytes, bytes.data() + r * header.row_bytes, packed_row_bytes);
  }
  return image;
}

std::vector<std::uint8_t> encode_depth_png(const OrthographicImage& image) {
  const CameraPose& camera = image.camera();
  Grey16Image grey{image.width(), image.height(), image.to_u16(), {}};
  grey.texts = {{density_key, format_exact(image.pixel_density())},
                {depth_min_key, format_exact(image.depth_min_m())},
                {depth_max_key, format_exact(image.depth_max_m())},
                {camera_key, format_exact(camera.x) + " " + format_exact(camera.y) + " " + format_exact(camera.z) +
                                 " " + format_exact(camera.a)}};
  return encode_grey16_png(grey);
}

OrthographicImage decode_depth_png(std::span<const std::uint8_t> png) {
  const Grey16Image grey = decode_grey16_png(png);
  const OrthographicImage defaults;
  double density = defaults.pixel_density();
  double depth_min = defaults.depth_min_m();
  double depth_max = defaults.depth_max_m();
  CameraPose camera;
  if (const auto* text = find_text(grey.texts, density_key)) density = parse_numbers(density_key, *text, 1)[0];
  if (const auto* text = find_text(grey.texts, depth_min_key)) depth_min = parse_numbers(depth_min_key, *text, 1)[0];
  if (const auto* text = find_text(grey.texts, depth_max_key)) depth_max = parse_numbers(depth_max_key, *text, 1)[0];
  if (const auto* text = find_text(grey.texts, camera_key)) {
    const std::vector<double> pose = parse_numbers(camera_key, *text, 4);
    camera = {pose[0], pose[1], pose[2], pose[3]};
  }

  OrthographicImage image;
  try {
    image = OrthographicImage(grey.width, grey.height, density, depth_min, depth_max, camera);
  } catch (const std::invalid_argument& error) {
    fail(std::string("bad metadata: ") + error.what());
  }
  image.from_u16(grey.values);
  return image;
}

}  // namespace pickahead
