#include "train/export_models.h"

#include <cmath>
#include <filesystem>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/train_checkpoint.h"
#include "train/train_config.h"

namespace caslayout::train {

ExportWhich parse_export_which(const std::string& s) {
  if (s == "last") return ExportWhich::Last;
  if (s == "best") return ExportWhich::Best;
  throw InputError(SourceLoc{"", 0, 0, "--which"}, "expected best or last, got \"" + s + "\"");
}

std::vector<ExportedFile> export_model_set(const std::string& from, const std::string& to, bool half,
                                           ExportWhich which) {
  namespace fs = std::filesystem;
  std::vector<ExportedFile> out;
  if (which == ExportWhich::Best) {
    bool any = false;
    for (const auto& task : known_task_names()) any = any || fs::exists(fs::path(from) / task / "best.ckpt");
    if (!any)
      throw InputError(SourceLoc{from, 0, 0, "--which"},
                       "no stage of this run kept a best checkpoint (<stage>/best.ckpt): set logging.keep_best in "
                       "the training config, or export --which last");
  }
  // The vae stage's weights only warm-start cotrain (stages.cotrain.init_vae): with
  // a cotrain file the sampler reads that VAE, so the vae file is not shipped.
  const bool has_cotrain = fs::exists(fs::path(from) / "cotrain" / "model.ckpt");
  for (const auto& task : known_task_names()) {
    const fs::path best = fs::path(from) / task / "best.ckpt";
    const bool use_best = which == ExportWhich::Best && fs::exists(best);
    const fs::path src = use_best ? best : fs::path(from) / task / "model.ckpt";
    if (!fs::exists(src) || (task == "vae" && has_cotrain)) continue;
    CheckpointReader r(src.string());
    const auto& meta = r.meta();
    if (meta.value("format", "") != kTrainCheckpointFormat || meta.value("task", "") != task)
      throw InputError(SourceLoc{src.string(), 0, 0, "/meta/task"},
                       "not the inference file of a \"" + task + "\" training run");
    if (!use_best && !meta.value("completed", false))
      throw InputError(SourceLoc{src.string(), 0, 0, "/meta/completed"},
                       "the " + task + " run did not finish (resume it before shipping)");
    CheckpointWriter w;
    w.meta() = meta;
    w.meta()["storage"] = half ? "f16" : "f32";
    w.set_half(half);
    ExportedFile f;
    f.task = task;
    f.source = src.string();
    if (use_best) f.best = meta.value("best", nlohmann::json());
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
