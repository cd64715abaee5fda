#include "diffusion/stage_spec.h"

#include <array>

#include "core/error.h"

namespace caslayout::diffusion {

const char* field_name(Field f) {
  switch (f) {
    case Field::Category: return "category";
    case Field::Size: return "size";
    case Field::Translation: return "translation";
    case Field::Rotation: return "rotation";
    case Field::Feat: return "feat";
    case Field::RelLatent: return "rel_latent";
  }
  return "?";
}

int field_width(Field f, int vocab_size) {
  switch (f) {
    case Field::Category: return vocab_size;
    case Field::Size: return kSizeDims;
    case Field::Translation: return kTranslationDims;
    case Field::Rotation: return kRotationDims;
    case Field::Feat: return kFeatDims;
    case Field::RelLatent: return kRelLatentDims;
  }
  return 0;
}

std::string FieldSet::str() const {
  std::string s = "{";
  for (int i = 0; i < kNumFields; ++i)
    if (has(static_cast<Field>(i))) s += (s.size() > 1 ? ", " : "") + std::string(field_name(static_cast<Field>(i)));
  return s + "}";
}

namespace {

// docs/design/cascade.md §1. `feat` is produced by S2 for retrieval only and never read by
// later stages (paper: conditioning on it over-fits), so it is encoded only in S2.
std::array<StageSpec, kNumStages> make_specs() {
  using F = Field;
  std::array<StageSpec, kNumStages> s;
  s[0] = {StageId::Type, "type", {F::Category}, {}, {F::Size, F::Translation, F::Rotation},
          {F::Category, F::Size, F::Translation, F::Rotation}, {Context::FloorPlan}, true, true};
  s[1] = {StageId::Property, "property", {F::Size, F::Feat}, {F::Category}, {F::Translation, F::Rotation},
          {F::Category, F::Size, F::Translation, F::Rotation, F::Feat}, {Context::FloorPlan}, true, false};
  s[2] = {StageId::RelationLatent, "relation_latent", {F::RelLatent}, {F::Category, F::Size},
          {F::Translation, F::Rotation},
          {F::Category, F::Size, F::Translation, F::Rotation, F::RelLatent}, {Context::FloorPlan}, true, false};
  s[3] = {StageId::Box, "box", {F::Translation, F::Rotation}, {F::Category, F::Size, F::RelLatent}, {},
          {F::Category, F::Size, F::Translation, F::Rotation, F::RelLatent},
          {Context::RelLatent, Context::FloorPlan}, true, false};
  return s;
}

const std::array<StageSpec, kNumStages>& specs() {
  static const std::array<StageSpec, kNumStages> s = make_specs();
  return s;
}

}  // namespace

const StageSpec& stage_spec(StageId id) { return specs()[static_cast<size_t>(id)]; }

const StageSpec& stage_spec_by_name(const std::string& name) {
  for (const auto& s : specs())
    if (s.name == name) return s;
  throw InputError(SourceLoc{"", 0, 0, "stage"},
                   "unknown stage \"" + name + "\" (expected one of: type, property, relation_latent, box)");
}

const std::vector<StageId>& all_stages() {
  static const std::vector<StageId> v{StageId::Type, StageId::Property, StageId::RelationLatent, StageId::Box};
  return v;
}

const char* stage_name(StageId id) { return stage_spec(id).name.c_str(); }

int noised_width(const StageSpec& spec, int vocab_size) {
  int w = 0;
  for (int i = 0; i < kNumFields; ++i)
    if (spec.noised.has(static_cast<Field>(i))) w += field_width(static_cast<Field>(i), vocab_size);
  return w;
}

}  // namespace caslayout::diffusion
