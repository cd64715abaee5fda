#include "train/run_log.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "core/error.h"
#include "data/file_util.h"
#include "data/json_cursor.h"

namespace caslayout::train {

const std::vector<LogPoint>* LogSplit::find(const std::string& name) const {
  auto it = series.find(name);
  return it == series.end() ? nullptr : &it->second;
}

const LogSplit* RunLog::split(const std::string& name) const {
  auto it = splits.find(name);
  return it == splits.end() ? nullptr : &it->second;
}

const std::vector<std::string>& run_log_splits() {
  static const std::vector<std::string> kSplits = {"train", "val", "sample", "sample_reference"};
  return kSplits;
}

bool is_loss_term(const std::string& key) {
  return key != "split" && key != "step" && key != "grad_norm" && key != "lr" && key != "time_s";
}

RunLog read_run_log(const std::string& path) {
  if (!data::path_exists(path) || data::is_directory(path))
    throw InputError(SourceLoc{path, 0, 0, ""},
                     "no such log file (a training stage writes RUN/<stage>/log.jsonl as it runs)");
  const std::string text = data::read_text_file(path);
  RunLog log;
  log.path = path;
  const auto& known = run_log_splits();

  // Line starts, and the last line with content (the only one allowed to be cut).
  std::vector<std::pair<size_t, size_t>> spans;  // [begin, end) of each line, '\n' and '\r' excluded
  for (size_t b = 0; b <= text.size();) {
    size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    size_t end = e;
    if (end > b && text[end - 1] == '\r') --end;
    spans.emplace_back(b, end);
    b = e + 1;
  }
  auto blank = [&](const std::pair<size_t, size_t>& s) {
    return std::all_of(text.begin() + static_cast<long>(s.first), text.begin() + static_cast<long>(s.second),
                       [](char c) { return c == ' ' || c == '\t'; });
  };
  size_t last = spans.size();
  for (size_t i = spans.size(); i-- > 0;)
    if (!blank(spans[i])) {
      last = i;
      break;
    }

  for (size_t i = 0; i < spans.size(); ++i) {
    if (blank(spans[i])) continue;
    ++log.lines;
    const int line_no = static_cast<int>(i + 1);
    const std::string line = text.substr(spans[i].first, spans[i].second - spans[i].first);
    std::optional<data::JsonCursor> rec;
    try {
      rec = data::JsonCursor::parse(line, path, line_no);
    } catch (const InputError&) {
      if (i != last) throw;
      log.cut_last_line = true;  // being written: the rest of the line is not there yet
      break;
    }
    if (!rec->is_object()) rec->fail("expected a JSON object per line");
    const std::string split = rec->at("split").as_string();
    if (std::find(known.begin(), known.end(), split) == known.end()) {
      ++log.skipped;
      continue;
    }
    const int64_t step = rec->at("step").as_int();
    LogSplit& s = log.splits[split];
    ++s.records;
    for (const auto& key : rec->keys()) {
      if (key == "split" || key == "step") continue;
      const data::JsonCursor v = rec->at(key);
      double value;
      if (v.is_number()) value = v.as_double();
      else if (v.is_null()) value = std::numeric_limits<double>::quiet_NaN();  // how NaN/inf are logged
      else continue;                                                            // strings, flags: not series
      auto [it, fresh] = s.series.try_emplace(key);
      if (fresh) s.names.push_back(key);
      it->second.push_back(LogPoint{step, value});
    }
  }
  return log;
}

std::vector<StageDir> find_stage_logs(const std::string& run) {
  if (!data::is_directory(run))
    throw InputError(SourceLoc{run, 0, 0, ""},
                     data::path_exists(run) ? "not a folder (expected a run or stage folder holding log.jsonl)"
                                            : "no such folder");
  if (data::path_exists(data::join_path(run, "log.jsonl"))) {
    std::string name = data::base_name(run);
    if (name == "." || name == ".." || name == "/") {
      std::error_code ec;
      name = std::filesystem::canonical(run, ec).filename().string();
      if (ec || name.empty()) name = "stage";
    }
    return {StageDir{name, run}};
  }
  static const std::vector<std::string> kOrder = {"type", "property", "vae", "cotrain", "relation_latent", "box"};
  std::vector<StageDir> out;
  for (const auto& name : data::list_directory(run)) {
    const std::string dir = data::join_path(run, name);
    if (data::is_directory(dir) && data::path_exists(data::join_path(dir, "log.jsonl"))) out.push_back({name, dir});
  }
  auto rank = [&](const StageDir& s) {
    return static_cast<size_t>(std::find(kOrder.begin(), kOrder.end(), s.stage) - kOrder.begin());
  };
  std::stable_sort(out.begin(), out.end(), [&](const StageDir& a, const StageDir& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.stage < b.stage;
  });
  if (out.empty())
    throw InputError(SourceLoc{run, 0, 0, ""},
                     "no log.jsonl found: neither the folder nor any of its subfolders holds one (expected a "
                     "`caslayout train --out` folder or one of its stage folders)");
  return out;
}

}  // namespace caslayout::train
