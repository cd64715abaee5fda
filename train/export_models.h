#pragma once
// Shipping a trained model set (models/<room>/, docs/training.md "Shipped
// models"): copies the inference file <stage>/model.ckpt of every stage of a
// `caslayout train --out DIR` run, optionally with half-precision tensors. The
// header is kept whole, so the copy loads exactly like the original.
#include <string>
#include <vector>

namespace caslayout::train {

struct ExportedFile {
  std::string task;  // type, property, cotrain, relation_latent, box, vae
  std::string path;  // written file
  size_t bytes = 0;
  size_t tensors = 0;
  double max_abs_error = 0;  // largest |half − f32| over all values (0 for f32)
};

// Exports every task directory of `from` that holds a model.ckpt. Throws
// InputError if none does, or if a file is not a finished training checkpoint.
std::vector<ExportedFile> export_model_set(const std::string& from, const std::string& to, bool half);

}  // namespace caslayout::train
