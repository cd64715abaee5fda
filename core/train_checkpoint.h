#pragma once
// The format tag every checkpoint of `caslayout train` carries in its header
// (train/trainer.h lists the header's fields). Here, below every layer that reads
// such files (train/ resumes and exports them, infer/ loads the model sets, the CLI
// scores them), so that none of them spells it again.

namespace caslayout {

constexpr const char* kTrainCheckpointFormat = "caslayout-train-checkpoint";

}  // namespace caslayout
