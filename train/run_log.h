#pragma once
// Reads the JSON-lines log a training stage writes (RUN/<stage>/log.jsonl) back
// into series, for learning curves (`caslayout train curves`): per split and per
// numeric key, the (step, value) pairs in file order. The splits kept are
//   train             every step: loss, its terms, grad_norm, lr, time_s
//   val               every val_every steps: loss and its terms (EMA weights)
//   sample            every sample_every steps: metrics of sampled layouts
//   sample_reference  once: the same metrics on the real validation rooms
// Other splits ("error" lines, anything newer) are skipped. A last line that does
// not parse is skipped as well (the file may be being written); a bad line before
// it is an InputError naming file and line.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace caslayout::train {

struct LogPoint {
  int64_t step = 0;
  double value = 0;  // NaN where the log holds null (a non-finite value)
};

struct LogSplit {
  std::vector<std::string> names;                       // numeric keys, by first appearance (one line's by name)
  std::map<std::string, std::vector<LogPoint>> series;  // key -> points in file order
  int64_t records = 0;                                  // lines of this split
  // The points of `name`, or nullptr when the split has no such key.
  const std::vector<LogPoint>* find(const std::string& name) const;
};

struct RunLog {
  std::string path;
  std::map<std::string, LogSplit> splits;  // "train", "val", "sample", "sample_reference" (those present)
  int64_t lines = 0;                       // non-empty lines read, including skipped ones
  int64_t skipped = 0;                     // lines of other splits
  bool cut_last_line = false;              // the last line did not parse and was skipped
  const LogSplit* split(const std::string& name) const;  // nullptr when absent
};

// The splits read_run_log keeps, in their order of use.
const std::vector<std::string>& run_log_splits();

// Keys of train and val records that are not loss terms: step, grad_norm, lr, time_s.
bool is_loss_term(const std::string& key);

// Reads a log.jsonl. Throws InputError naming the path when it does not exist or
// cannot be read, and file:line for a bad line (not JSON, not an object, no
// "split" string, no integral "step") before the last one.
RunLog read_run_log(const std::string& path);

// The stage folders of a run: RUN itself when it holds log.jsonl (its stage name
// is the folder name), else RUN's subfolders that hold one, in training order
// (type, property, vae, cotrain, relation_latent, box, then others by name).
// Throws InputError naming RUN when it is not a folder or none was found.
struct StageDir {
  std::string stage, dir;  // dir/log.jsonl exists
};
std::vector<StageDir> find_stage_logs(const std::string& run);

}  // namespace caslayout::train
