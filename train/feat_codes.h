#pragma once
// Feature codes for training (docs/design/cascade.md §6): loads a `caslayout data featcodes`
// table into the batch spec, so S2's feat channels carry the ±1 code one-hots
// of every object whose jid the table knows (loss only there).
#include <ostream>
#include <string>
#include <vector>

#include "data/batch.h"
#include "data/layout.h"

namespace caslayout::train {

// Fills spec.feat_codes / codes_per_object / code_size from the table at
// `path`. Throws InputError if the table is for another room type or its codes
// do not make the networks' feat width. Logs the share of objects with a code
// over the `num_sets` room sets.
void attach_feat_codes(const std::string& path, const std::string& room_type, const std::vector<data::Room>* sets,
                       size_t num_sets, data::BatchSpec& spec, std::ostream* log);

}  // namespace caslayout::train
