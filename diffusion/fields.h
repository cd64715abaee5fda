#pragma once
// The per-slot attributes of a CasLayout node (docs/design/cascade.md §2) and their widths.
// A stage's tensors carry each field as its own (B, N, width) block.
#include <cstdint>
#include <string>

namespace caslayout::diffusion {

enum class Field : uint8_t {
  Category,     // type one-hot over the vocabulary V (±1 when noised, DS convention)
  Size,         // half-extents (a, b, h), min–max scaled to [−1, 1]
  Translation,  // centre (X, Y, Z), min–max scaled to [−1, 1]
  Rotation,     // (cos θ, sin θ)
  Feat,         // feature code: 4 tokens × 64 code one-hots in ±1 = 256
                //   (docs/design/cascade.md §6, reading A)
  RelLatent,    // relation latent, 32 per node, standardised
};
constexpr int kNumFields = 6;

constexpr int kSizeDims = 3, kTranslationDims = 3, kRotationDims = 2, kFeatDims = 256,
              kRelLatentDims = 32;
constexpr int kArchObbDims = 8;  // (s3, t3, cos, sin) of a building element, for L_rc

const char* field_name(Field f);
// Width of a field; Category's width is the vocabulary size.
int field_width(Field f, int vocab_size);

// A small bit set of fields.
class FieldSet {
 public:
  constexpr FieldSet() = default;
  constexpr FieldSet(std::initializer_list<Field> fs) {
    for (Field f : fs) bits_ |= bit(f);
  }
  constexpr bool has(Field f) const { return bits_ & bit(f); }
  constexpr bool empty() const { return bits_ == 0; }
  FieldSet& add(Field f) {
    bits_ |= bit(f);
    return *this;
  }
  constexpr bool operator==(const FieldSet& o) const { return bits_ == o.bits_; }
  std::string str() const;  // "{size, feat}"

 private:
  static constexpr uint8_t bit(Field f) { return static_cast<uint8_t>(1u << static_cast<int>(f)); }
  uint8_t bits_ = 0;
};

}  // namespace caslayout::diffusion
