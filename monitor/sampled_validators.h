#pragma once
// The sampled validators of `caslayout train` (train/sample_metrics.h): for each
// task, layouts sampled with the run's current EMA weights on the first
// cfg.sample_rooms val rooms (cfg.sample_sampler, cfg.sample_steps steps, seed
// cfg.sample_seed), scored with the eval/ metrics. What each task is scored by
// (names and directions in train/sample_metrics.cpp; docs/training.md):
//   type              S1 on the val floor plans: TKL against the train rooms' class
//                     frequencies, objects per room
//   property          S2 on the val rooms' classes: distance of each sampled size to
//                     the nearest real size of its class among the train objects
//   box, cotrain      S4 on the val rooms' own objects (classes and sizes kept), with
//                     the relation latents the VAE encodes from their own graphs: R_out,
//                     IoU, R_walk; the box stage's x0 translation error at t = 100, 500,
//                     900 (train/latent_probe.h, posterior means); cotrain also the
//                     VAE's val edge accuracy
//   relation_latent   S3 then S4 on the val rooms' own objects (what `sample rearrange`
//                     does), with the run's cotrain (or box + vae) weights: R_out, IoU,
//                     R_walk
//   vae               the VAE's val edge accuracy
// The weights go through a model-set folder DIR/.sample_set/ of symbolic links (the
// scored file, and for relation_latent and box the stage files they read), which
// infer::ModelSet loads like any run.
#include <memory>
#include <string>

#include "train/sample_metrics.h"
#include "train/train_config.h"
#include "train/train_data.h"

namespace caslayout::monitor {

// nullptr for a task without sampled metrics. out_dir: the run root (OUT), whose
// other stages' model.ckpt the relation_latent and box validators read.
std::unique_ptr<train::SampledValidator> make_sampled_validator(const std::string& task,
                                                                const train::TrainConfig& cfg,
                                                                const train::TrainData& data,
                                                                const std::string& out_dir);

}  // namespace caslayout::monitor
