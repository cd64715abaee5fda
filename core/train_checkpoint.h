#pragma once
// The format tag every checkpoint of `caslayout train` carries in its header
// (train/trainer.h lists the header's fields). Here, below every layer that reads
// such files (train/ resumes and exports them, infer/ loads the model sets, the CLI
// scores them), so that none of them spells it again.

#include <string>

#include "core/checkpoint_io.h"

namespace caslayout {

constexpr const char* kTrainCheckpointFormat = "caslayout-train-checkpoint";

// The tensor prefix under which a checkpoint holds the weights to sample with. An
// inference file (model.ckpt, best.ckpt, an export) stores the EMA weights as
// "model.*". A full training checkpoint (step_*.ckpt, with optimizer state) stores the
// step's live weights as "model.*" and the EMA weights as "ema.*", and its header says
// "inference_weights": "ema": loading its "model.*" would sample with the noisy live
// weights (issue #21, session 15: every step checkpoint scored before then was).
inline std::string inference_weights_prefix(const CheckpointReader& r) {
  const auto& m = r.meta();
  const bool full = m.contains("adamw") && m.contains("ema") && m.contains("inference_weights") &&
                    m["inference_weights"] == "ema";
  return full ? "ema" : "model";
}

}  // namespace caslayout
