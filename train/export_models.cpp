#include "train/export_models.h"

#include <cmath>
#include <filesystem>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "train/train_config.h"

namespace caslayout::train {

std::vector<ExportedFile> export_model_set(const std::string& from, const std::string& to, bool half) {
  namespace fs = std::filesystem;
  std::vector<ExportedFile> out;
  // The vae stage's weights only warm-start cotrain (stages.cotrain.init_vae): with
  // a cotrain file the sampler reads that VAE, so the vae file is not shipped.
  const bool has_cotrain = fs::exists(fs::path(from) / "cotrain" / "model.ckpt");
  for (const auto& task : known_task_names()) {
    const fs::path src = fs::path(from) / task / "model.ckpt";
    if (!fs::exists(src) || (task == "vae" && has_cotrain)) continue;
    CheckpointReader r(src.string());
    const auto& meta = r.meta();
    if (meta.value("format", "") != "caslayout-train-checkpoint" || meta.value("task", "") != task)
      throw InputError(SourceLoc{src.string(), 0, 0, "/meta/task"},
                       "not the inference file of a \"" + task + "\" training run");
    if (!meta.value("completed", false))
      throw InputError(SourceLoc{src.string(), 0, 0, "/meta/completed"},
                       "the " + task + " run did not finish (resume it before shipping)");
    CheckpointWriter w;
    w.meta() = meta;
    w.meta()["storage"] = half ? "f16" : "f32";
    w.set_half(half);
    ExportedFile f;
    f.task = task;
    std::vector<Tensor> keep;  // the writer holds handles; the data must live until write()
    for (const auto& e : r.entries()) {
      keep.push_back(r.read(e.name));
      const Tensor& t = keep.back();
      w.add(e.name, t);
      ++f.tensors;
    }
    fs::create_directories(fs::path(to) / task);
    f.path = (fs::path(to) / task / "model.ckpt").string();
    w.write(f.path);
    f.bytes = static_cast<size_t>(fs::file_size(f.path));
    // Read the copy back: it must load, and the rounding error is measured, not assumed.
    CheckpointReader back(f.path);
    for (size_t i = 0; i < r.entries().size(); ++i) {
      Tensor t = back.read(r.entries()[i].name);
      const float *a = t.data(), *b = keep[i].data();
      for (int64_t k = 0; k < t.numel(); ++k) f.max_abs_error = std::max(f.max_abs_error, double(std::fabs(a[k] - b[k])));
    }
    out.push_back(f);
  }
  if (out.empty())
    throw InputError(SourceLoc{from, 0, 0, ""}, "no <stage>/model.ckpt in this directory (a `caslayout train --out` run?)");
  return out;
}

}  // namespace caslayout::train
