#include "train/progress.h"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/error.h"

namespace caslayout::train {

JsonlLog::JsonlLog(const std::string& path, int64_t keep_bytes) : path_(path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (keep_bytes >= 0 && fs::exists(path, ec) && static_cast<int64_t>(fs::file_size(path, ec)) > keep_bytes)
    fs::resize_file(path, static_cast<uintmax_t>(keep_bytes), ec);
  if (ec) throw InputError(SourceLoc{path, 0, 0, ""}, "cannot truncate the log: " + ec.message());
  f_ = std::fopen(path.c_str(), "ab");
  if (!f_) throw InputError(SourceLoc{path, 0, 0, ""}, "cannot open the log for writing");
  std::fseek(f_, 0, SEEK_END);
  bytes_ = std::ftell(f_);
}

JsonlLog::~JsonlLog() {
  if (f_) std::fclose(f_);
}

void JsonlLog::write(const nlohmann::json& record) {
  std::string line = record.dump() + "\n";
  if (std::fwrite(line.data(), 1, line.size(), f_) != line.size() || std::fflush(f_) != 0)
    throw InputError(SourceLoc{path_, 0, 0, ""}, "cannot write the log (disk full?)");
  bytes_ += static_cast<int64_t>(line.size());
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  int64_t t = static_cast<int64_t>(std::llround(s));
  std::ostringstream os;
  if (t >= 3600) os << t / 3600 << "h" << std::setw(2) << std::setfill('0') << (t % 3600) / 60 << "m";
  else if (t >= 60) os << t / 60 << "m" << std::setw(2) << std::setfill('0') << t % 60 << "s";
  else os << t << "s";
  return os.str();
}

ProgressLine::ProgressLine(std::ostream& os, std::string label, int64_t total_steps, bool tty, int64_t every)
    : os_(os), label_(std::move(label)), total_(total_steps), every_(every > 0 ? every : 1), tty_(tty) {}

void ProgressLine::update(int64_t step, const std::vector<std::pair<std::string, double>>& terms, double loss,
                          int64_t steps_this_run, double seconds) {
  const bool last = step >= total_;
  if (tty_) {
    if (!last && last_draw_ >= 0 && seconds - last_draw_ < 0.2) return;
  } else if (!last && step % every_ != 0) {
    return;
  }
  last_draw_ = seconds;
  const double rate = seconds > 0 ? steps_this_run / seconds : 0;
  std::ostringstream line;
  line << "[" << label_ << "] step " << step << "/" << total_ << "  loss " << std::setprecision(4) << loss;
  for (const auto& [name, v] : terms) {
    std::string short_name = name.rfind("loss_", 0) == 0 ? name.substr(5) : name;
    line << " " << short_name << " " << std::setprecision(4) << v;
  }
  line << "  " << std::fixed << std::setprecision(2) << rate << " it/s  ETA "
       << format_duration(rate > 0 ? (total_ - step) / rate : -1);
  if (tty_) {
    os_ << "\r" << line.str() << "\033[K" << std::flush;
    open_ = true;
  } else {
    os_ << line.str() << "\n" << std::flush;
  }
}

void ProgressLine::note(const std::string& text) {
  if (open_) os_ << "\r\033[K";
  os_ << "[" << label_ << "] " << text << "\n" << std::flush;
  open_ = false;
  last_draw_ = -1;
}

void ProgressLine::finish() {
  if (open_) os_ << "\n" << std::flush;
  open_ = false;
}

}  // namespace caslayout::train
