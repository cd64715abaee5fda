#pragma once
// PNG in and out. This is the only translation unit that includes the stb
// implementations (stb_image for reading, stb_image_write for writing).
#include <cstdint>
#include <string>
#include <vector>

namespace caslayout::data {

// 8-bit image, row-major, `channels` interleaved values per pixel.
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<uint8_t> pixels;
  uint8_t at(int row, int col, int c = 0) const { return pixels[(static_cast<size_t>(row) * width + col) * channels + c]; }
};

// Decodes a PNG from memory; images larger than max_side on a side are refused.
// Throws InputError naming `file` with stb_image's reason.
Image decode_png(const std::vector<uint8_t>& bytes, const std::string& file, int max_side = 8192);
Image read_png(const std::string& path, int max_side = 8192);

// A mask (one channel): grey PNGs as they are; RGB(A) PNGs by their first channel
// (what ATISS's room_layout keeps). Throws if the PNG is not 8-bit grey/RGB(A).
Image read_mask_png(const std::string& path);

// Encodes an 8-bit image (1, 3 or 4 channels) as PNG bytes.
std::vector<uint8_t> encode_png(const Image& img);
// Atomic write (FILE.tmp + rename).
void write_png(const std::string& path, const Image& img);

}  // namespace caslayout::data
