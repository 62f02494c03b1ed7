#include "png_memory.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace pickahead {

namespace {

// libpng reports errors through a callback that must not return. Exceptions must not cross libpng's C
// frames, so (as in src/image/png_io.cpp) the callback records the message and longjmps back to a setjmp
// in a "step" function whose locals are all trivially destructible; C++ allocation happens outside the
// steps, or inside the I/O callbacks with any exception caught before control returns to libpng.
struct PngErrorContext {
  char message[256] = {};
};

extern "C" void record_error(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngErrorContext*>(png_get_error_ptr(png));
  std::snprintf(context->message, sizeof(context->message), "%s", message != nullptr ? message : "unknown");
  png_longjmp(png, 1);
}

extern "C" void ignore_warning(png_structp /*png*/, png_const_charp /*message*/) {}

[[noreturn]] void fail(const std::string& problem) { throw std::runtime_error(problem); }

// ---- encoding ----

struct OutputBuffer {
  std::vector<std::uint8_t> bytes;
};

extern "C" void append_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* output = static_cast<OutputBuffer*>(png_get_io_ptr(png));
  bool ok = true;
  try {
    output->bytes.insert(output->bytes.end(), data, data + length);
  } catch (...) {  // bad_alloc must not unwind through libpng; report it the libpng way instead
    ok = false;
  }
  if (!ok) png_error(png, "out of memory while encoding");
}

extern "C" void flush_nothing(png_structp /*png*/) {}

class MemoryPngWriter {
 public:
  MemoryPngWriter() {
    png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors_, record_error, ignore_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      png_destroy_write_struct(&png_, &info_);  // the destructor does not run when the constructor throws
      fail("libpng could not allocate its write structures");
    }
  }
  MemoryPngWriter(const MemoryPngWriter&) = delete;
  MemoryPngWriter& operator=(const MemoryPngWriter&) = delete;
  ~MemoryPngWriter() { png_destroy_write_struct(&png_, &info_); }

  std::vector<std::uint8_t> write(int width, int height, const std::vector<png_text>& texts, png_bytepp rows) {
    if (!write_step(width, height, texts.data(), static_cast<int>(texts.size()), rows)) {
      fail(std::string("libpng: ") + errors_.message);
    }
    return std::move(output_.bytes);
  }

 private:
  bool write_step(int width, int height, const png_text* texts, int text_count, png_bytepp rows) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_set_write_fn(png_, &output_, append_bytes, flush_nothing);
    png_set_IHDR(png_, info_, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 16,
                 PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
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
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::size_t position = 0;
};

extern "C" void read_bytes(png_structp png, png_bytep out, png_size_t length) {
  auto* input = static_cast<InputBuffer*>(png_get_io_ptr(png));
  if (length > input->size - input->position) png_error(png, "PNG data is truncated");
  std::memcpy(out, input->data + input->position, length);
  input->position += length;
}

struct PngHeader {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  std::size_t row_bytes = 0;
};

class MemoryPngReader {
 public:
  MemoryPngReader(const std::uint8_t* data, std::size_t size) {
    input_.data = data;
    input_.size = size;
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors_, record_error, ignore_warning);
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
    if (png_ == nullptr || info_ == nullptr) {
      png_destroy_read_struct(&png_, &info_, nullptr);
      fail("libpng could not allocate its read structures");
    }
  }
  MemoryPngReader(const MemoryPngReader&) = delete;
  MemoryPngReader& operator=(const MemoryPngReader&) = delete;
  ~MemoryPngReader() { png_destroy_read_struct(&png_, &info_, nullptr); }

  PngHeader read_header() {
    PngHeader header;
    if (!header_step(header)) fail(std::string("libpng: ") + errors_.message);
    return header;
  }

  void read_rows(png_bytepp rows) {
    if (!rows_step(rows)) fail(std::string("libpng: ") + errors_.message);
  }

 private:
  bool header_step(PngHeader& header) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_set_read_fn(png_, &input_, read_bytes);
    png_read_info(png_, info_);
    png_set_interlace_handling(png_);  // we never write interlaced PNGs, but accept them
    png_read_update_info(png_, info_);
    header.width = png_get_image_width(png_, info_);
    header.height = png_get_image_height(png_, info_);
    header.bit_depth = png_get_bit_depth(png_, info_);
    header.color_type = png_get_color_type(png_, info_);
    header.row_bytes = png_get_rowbytes(png_, info_);
    return true;
  }

  bool rows_step(png_bytepp rows) {
    if (setjmp(png_jmpbuf(png_)) != 0) return false;
    png_read_image(png_, rows);
    // Reading to the end checks the trailing chunks and IEND, so a truncated blob is an error rather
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

}  // namespace

std::vector<std::uint8_t> encode_u16_png(const std::vector<std::uint16_t>& values, int width, int height,
                                         const PngTexts& texts) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("encode_u16_png: size must be positive, got " + std::to_string(width) + " x " +
                                std::to_string(height));
  }
  const std::size_t count = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (values.size() != count) {
    throw std::invalid_argument("encode_u16_png: expected " + std::to_string(count) + " values, got " +
                                std::to_string(values.size()));
  }
  std::vector<std::uint8_t> bytes(count * 2);
  for (std::size_t k = 0; k < count; ++k) {  // PNG stores 16-bit samples big-endian, whatever the host
    bytes[2 * k] = static_cast<std::uint8_t>(values[k] >> 8);
    bytes[2 * k + 1] = static_cast<std::uint8_t>(values[k] & 0xff);
  }
  std::vector<png_bytep> rows =
      row_pointers(bytes, static_cast<std::size_t>(width) * 2, static_cast<std::size_t>(height));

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

  MemoryPngWriter writer;
  return writer.write(width, height, chunks, rows.data());
}

std::vector<std::uint16_t> decode_u16_png(const std::uint8_t* data, std::size_t size, int expected_width,
                                          int expected_height) {
  constexpr std::size_t signature_bytes = 8;
  if (data == nullptr || size < signature_bytes || png_sig_cmp(data, 0, signature_bytes) != 0) {
    fail("not PNG data (bad signature, " + std::to_string(size) + " bytes)");
  }
  MemoryPngReader reader(data, size);
  const PngHeader header = reader.read_header();
  if (header.color_type != PNG_COLOR_TYPE_GRAY || header.bit_depth != 16) {
    fail("expected a 16-bit greyscale PNG, got bit depth " + std::to_string(header.bit_depth) + " and colour type " +
         std::to_string(header.color_type));
  }
  if (expected_width <= 0 || expected_height <= 0 || header.width != static_cast<png_uint_32>(expected_width) ||
      header.height != static_cast<png_uint_32>(expected_height)) {
    fail("PNG is " + std::to_string(header.width) + " x " + std::to_string(header.height) + ", expected " +
         std::to_string(expected_width) + " x " + std::to_string(expected_height));
  }
  const std::size_t width = header.width;
  const std::size_t height = header.height;
  if (header.row_bytes != width * 2) fail("unexpected row size " + std::to_string(header.row_bytes));

  std::vector<std::uint8_t> bytes(header.row_bytes * height);
  std::vector<png_bytep> rows = row_pointers(bytes, header.row_bytes, height);
  reader.read_rows(rows.data());

  std::vector<std::uint16_t> values(width * height);
  for (std::size_t k = 0; k < values.size(); ++k) {
    values[k] = static_cast<std::uint16_t>((bytes[2 * k] << 8) | bytes[2 * k + 1]);
  }
  return values;
}

}  // namespace pickahead
