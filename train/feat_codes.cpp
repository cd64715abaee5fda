#include "train/feat_codes.h"

#include "core/error.h"
#include "data/featcodes.h"
#include "diffusion/fields.h"

namespace caslayout::train {

void attach_feat_codes(const std::string& path, const std::string& room_type, const std::vector<data::Room>* sets,
                       size_t num_sets, data::BatchSpec& spec, std::ostream* log) {
  data::FeatCodeTable t = data::load_featcodes(path);
  if (t.room_type != room_type)
    throw InputError(SourceLoc{path, 0, 0, "/room_type"},
                     "the feature-code table is for \"" + t.room_type + "\", the run for \"" + room_type + "\"");
  if (t.feat_dim() != diffusion::kFeatDims)
    throw InputError(SourceLoc{path, 0, 0, "/codes_per_object"},
                     detail::cat(t.codes_per_object, " x ", t.code_size, " codes make ", t.feat_dim(),
                                 " feat channels, the stage networks read ", diffusion::kFeatDims));
  spec.feat_codes = t.code_map();
  spec.codes_per_object = t.codes_per_object;
  spec.code_size = t.code_size;
  if (log) {
    size_t objs = 0, coded = 0;
    for (size_t s = 0; s < num_sets; ++s)
      for (const auto& r : sets[s])
        for (const auto& o : r.objects) ++objs, coded += spec.feat_codes.count(o.jid);
    *log << "feature codes: " << path << ": " << t.models.size() << " models, " << coded << " of " << objs
         << " objects have a code\n";
  }
}

}  // namespace caslayout::train
