#pragma once
// Shipping a trained model set (models/<room>/, docs/training.md "Shipped
// models"): copies the inference file <stage>/model.ckpt of every stage of a
// `caslayout train --out DIR` run, optionally with half-precision tensors. The
// header is kept whole, so the copy loads exactly like the original.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace caslayout::train {

struct ExportedFile {
  std::string task;  // type, property, cotrain, relation_latent, box, vae
  std::string path;  // written file
  size_t bytes = 0;
  size_t tensors = 0;
  double max_abs_error = 0;  // largest |half − f32| over all values (0 for f32)
  std::string source;        // the file copied (model.ckpt or best.ckpt)
  nlohmann::json best = nullptr;  // for a best.ckpt: {"metric", "value", "step", ...}
};

// Which weights of a stage: the finished run's (model.ckpt, the EMA weights at the
// last step) or the best sampled score's (best.ckpt, logging.keep_best).
enum class ExportWhich { Last, Best };
ExportWhich parse_export_which(const std::string& s);  // InputError naming --which

// Exports every task directory of `from` that holds a model.ckpt. Throws
// InputError if none does, or if a file is not a finished training checkpoint.
// With ExportWhich::Best a stage that kept a best.ckpt gives that file instead (its
// run need not have finished), the others their model.ckpt; InputError when no
// stage of `from` has a best.ckpt.
std::vector<ExportedFile> export_model_set(const std::string& from, const std::string& to, bool half,
                                           ExportWhich which = ExportWhich::Last);

}  // namespace caslayout::train
