#include "infer/sample_output_models.h"

#include "core/error.h"

namespace caslayout::infer {

void load_model_library(const std::string& path, const data::Vocab& vocab, ModelLibrary* lib) {
  const bool json = path.size() > 5 && path.compare(path.size() - 5, 5, ".json") == 0;
  if (json) {
    lib->featcodes_owned = data::load_featcodes(path);
    lib->featcodes = &lib->featcodes_owned;
  } else {
    lib->sizes_owned = data::load_model_table(path, vocab);
    lib->sizes = &lib->sizes_owned;
  }
  const std::string& rt = json ? lib->featcodes_owned.room_type : lib->sizes_owned.room_type;
  if (rt != vocab.room_type)
    throw InputError(SourceLoc{path, 0, 0, "--model-table"},
                     "the model table is for " + rt + ", the samples are " + vocab.room_type);
}

RetrievalCounts assign_model_ids(std::vector<data::Room>* samples, const ModelLibrary& lib,
                                 const std::vector<std::vector<std::vector<int>>>* codes) {
  CL_CHECK(lib.featcodes || lib.sizes, "assign_model_ids without a table");
  CL_CHECK(!codes || codes->size() == samples->size(), "feature codes for ", codes ? codes->size() : 0, " of ",
           samples->size(), " samples");
  RetrievalCounts n;
  static const std::vector<int> kNone;
  for (size_t i = 0; i < samples->size(); ++i) {
    auto& objs = (*samples)[i].objects;
    CL_CHECK(!codes || (*codes)[i].size() == objs.size(), "sample ", i, ": codes for ", (*codes)[i].size(), " of ",
             objs.size(), " objects");
    for (size_t k = 0; k < objs.size(); ++k) {
      data::Object& o = objs[k];
      if (!o.jid.empty()) continue;  // given objects keep their model
      const std::vector<int>& c = codes ? (*codes)[i][k] : kNone;
      if (lib.featcodes) {
        data::Retrieval r = data::retrieve_model(*lib.featcodes, o.label, {o.obb.hx, o.obb.hy, o.obb.hz}, c);
        if (!r.model) {
          ++n.missing;
          continue;
        }
        o.jid = r.model->jid;
        ++(r.by_size ? n.by_size : n.by_code);
      } else {
        o.jid = data::nearest_model_by_size(*lib.sizes, o.label, o.obb);
        ++(o.jid.empty() ? n.missing : n.by_size);
      }
    }
  }
  return n;
}

}  // namespace caslayout::infer
