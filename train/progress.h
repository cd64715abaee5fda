#pragma once
// What a run tells its user while it goes: a JSON-lines log of every loss
// (flushed per line, so `tail -f` and a crash both see everything written) and
// a live progress line on stderr (step, loss terms, it/s, ETA), redrawn in
// place on a terminal and printed every N steps otherwise.
#include <cstdint>
#include <cstdio>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace caslayout::train {

class JsonlLog {
 public:
  // Opens `path` for appending after cutting it to `keep_bytes` (resume drops the
  // lines written after the checkpoint it continues from); keep_bytes < 0 keeps all.
  JsonlLog(const std::string& path, int64_t keep_bytes);
  ~JsonlLog();
  JsonlLog(const JsonlLog&) = delete;
  JsonlLog& operator=(const JsonlLog&) = delete;
  void write(const nlohmann::json& record);  // one line, flushed
  int64_t bytes() const { return bytes_; }    // file length after the last write
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  FILE* f_ = nullptr;
  int64_t bytes_ = 0;
};

class ProgressLine {
 public:
  // tty: redraw one line with '\r' (at most every 0.2 s); else one line per `every` steps.
  ProgressLine(std::ostream& os, std::string label, int64_t total_steps, bool tty, int64_t every);
  // After each training step; seconds = wall time of the steps run so far in this process.
  void update(int64_t step, const std::vector<std::pair<std::string, double>>& terms, double loss,
              int64_t steps_this_run, double seconds);
  // A full line of its own (validation, checkpoints, warnings), not overwritten.
  void note(const std::string& text);
  void finish();  // ends the redrawn line

 private:
  std::ostream& os_;
  std::string label_;
  int64_t total_, every_;
  bool tty_;
  double last_draw_ = -1;
  bool open_ = false;
};

// "1h02m", "4m05s", "12s".
std::string format_duration(double seconds);

}  // namespace caslayout::train
