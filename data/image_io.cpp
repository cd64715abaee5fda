#include "data/image_io.h"

#include <climits>
#include <cstring>

#include "core/error.h"
#include "data/file_util.h"

// The stb implementations live here and nowhere else. Only PNG is compiled in:
// a smaller decoder is a smaller attack surface for damaged files.
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#define STBI_MAX_DIMENSIONS 16384
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_image.h>
#include <stb_image_write.h>
#pragma GCC diagnostic pop

namespace caslayout::data {

Image decode_png(const std::vector<uint8_t>& bytes, const std::string& file, int max_side) {
  if (bytes.size() > static_cast<size_t>(INT_MAX))
    throw InputError(SourceLoc{file, 0, 0, ""}, "image file too large");
  int w = 0, h = 0, c = 0;
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  int len = static_cast<int>(bytes.size());
  if (!stbi_info_from_memory(data, len, &w, &h, &c)) {
    const char* why = stbi_failure_reason();
    throw InputError(SourceLoc{file, 0, 0, ""},
                     std::string("not a readable PNG: stb_image failed: \"") + (why ? why : "unknown") + "\"");
  }
  if (w <= 0 || h <= 0 || w > max_side || h > max_side)
    throw InputError(SourceLoc{file, 0, 0, ""},
                     detail::cat("image is ", w, "x", h, ", expected sides between 1 and ", max_side));
  if (stbi_is_16_bit_from_memory(data, len))
    throw InputError(SourceLoc{file, 0, 0, ""}, "16-bit PNGs are not supported (expected 8-bit)");
  stbi_uc* px = stbi_load_from_memory(data, len, &w, &h, &c, 0);
  if (!px) {
    const char* why = stbi_failure_reason();
    throw InputError(SourceLoc{file, 0, 0, ""},
                     std::string("not a readable PNG: stb_image failed: \"") + (why ? why : "unknown") + "\"");
  }
  Image img;
  img.width = w, img.height = h, img.channels = c;
  img.pixels.assign(px, px + static_cast<size_t>(w) * h * c);
  stbi_image_free(px);
  return img;
}

Image read_png(const std::string& path, int max_side) {
  return decode_png(read_binary_file(path, 1ull << 28), path, max_side);
}

Image read_mask_png(const std::string& path) {
  Image img = read_png(path);
  if (img.channels == 1) return img;
  if (img.channels == 2)  // grey + alpha
    throw InputError(SourceLoc{path, 0, 0, ""}, "expected a single-channel (or RGB) mask, found grey+alpha");
  Image m;
  m.width = img.width, m.height = img.height, m.channels = 1;
  m.pixels.resize(static_cast<size_t>(img.width) * img.height);
  for (size_t i = 0; i < m.pixels.size(); ++i) m.pixels[i] = img.pixels[i * img.channels];
  return m;
}

namespace {
void append_bytes(void* ctx, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(ctx);
  const auto* p = static_cast<const uint8_t*>(data);
  out->insert(out->end(), p, p + size);
}
}  // namespace

std::vector<uint8_t> encode_png(const Image& img) {
  CL_CHECK(img.width > 0 && img.height > 0 && (img.channels == 1 || img.channels == 3 || img.channels == 4),
           "encode_png: bad image ", img.width, "x", img.height, "x", img.channels);
  CL_CHECK(img.pixels.size() == static_cast<size_t>(img.width) * img.height * img.channels, "encode_png: size");
  std::vector<uint8_t> out;
  int ok = stbi_write_png_to_func(append_bytes, &out, img.width, img.height, img.channels, img.pixels.data(),
                                  img.width * img.channels);
  CL_CHECK(ok, "stbi_write_png_to_func failed");
  return out;
}

void write_png(const std::string& path, const Image& img) { write_file_atomic(path, encode_png(img)); }

}  // namespace caslayout::data
