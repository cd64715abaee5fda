// `caslayout train curves RUN`: learning curves of a training run as PNG (one
// figure per stage) and, on request, every logged value as a long-format CSV.
// The log is read by train/run_log.h, the pictures drawn by eval/line_plot.h;
// this file only decides what goes in which panel (docs/curves.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "core/error.h"
#include "data/file_util.h"
#include "data/image_io.h"
#include "eval/line_plot.h"
#include "train/run_log.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;
using eval::Panel;
using eval::Series;
using train::LogPoint;
using train::LogSplit;
using train::RunLog;

constexpr size_t kMaxPlotPoints = 2000;  // per series: a 480 px panel shows no more
const eval::Rgb kTrainColor = eval::palette_color(0), kValColor = eval::palette_color(1),
                kSampleColor = eval::palette_color(2), kRealColor = eval::palette_color(3);

// Every k-th point, k chosen so at most kMaxPlotPoints remain (the last one always kept).
void thin(std::vector<double>* x, std::vector<double>* y) {
  const size_t n = x->size();
  if (n <= kMaxPlotPoints) return;
  const size_t k = (n + kMaxPlotPoints - 1) / kMaxPlotPoints;
  std::vector<double> tx, ty;
  for (size_t i = 0; i < n; i += k) tx.push_back((*x)[i]), ty.push_back((*y)[i]);
  if ((n - 1) % k != 0) tx.push_back(x->back()), ty.push_back(y->back());
  *x = std::move(tx), *y = std::move(ty);
}

void split_points(const std::vector<LogPoint>& pts, std::vector<double>* x, std::vector<double>* y) {
  x->clear(), y->clear();
  for (const auto& p : pts) x->push_back(static_cast<double>(p.step)), y->push_back(p.value);
}

const std::vector<LogPoint>* series_of(const RunLog& log, const std::string& split, const std::string& name) {
  const LogSplit* s = log.split(split);
  return s ? s->find(name) : nullptr;
}

// The train series of `name`: the raw values faint (when smoothed) under their running mean.
void add_train(Panel* p, const RunLog& log, const std::string& name, int window) {
  const auto* pts = series_of(log, "train", name);
  if (!pts || pts->empty()) return;
  Series raw, smooth;
  split_points(*pts, &raw.x, &raw.y);
  smooth.x = raw.x;
  smooth.y = eval::running_mean(raw.y, window);
  smooth.name = window > 1 ? "train (mean " + std::to_string(window) + ")" : "train";
  smooth.color = kTrainColor;
  thin(&smooth.x, &smooth.y);
  if (window > 1) {
    raw.color = eval::lighten(kTrainColor, 0.72);
    raw.thickness = 1;
    raw.in_range = false;  // spikes of single batches must not squash the mean
    thin(&raw.x, &raw.y);
    p->series.push_back(std::move(raw));
  }
  p->series.push_back(std::move(smooth));
}

void add_points(Panel* p, const RunLog& log, const std::string& split, const std::string& name,
                const std::string& label, const eval::Rgb& color) {
  const auto* pts = series_of(log, split, name);
  if (!pts || pts->empty()) return;
  Series s;
  split_points(*pts, &s.x, &s.y);
  s.name = label, s.color = color, s.markers = s.x.size() <= 40;  // dots while they stay apart
  p->series.push_back(std::move(s));
}

struct StagePlot {
  std::vector<Panel> panels;
  int loss_terms = 0, sample_metrics = 0;
};

StagePlot build_panels(const RunLog& log, int window) {
  StagePlot out;
  Panel loss;
  loss.title = "loss", loss.x_label = "step", loss.y_label = "loss", loss.log_y = true, loss.integer_x = true;
  add_train(&loss, log, "loss", window);
  add_points(&loss, log, "val", "loss", "val", kValColor);
  out.panels.push_back(std::move(loss));

  // One panel per loss term, as validation logs them (the train terms when there is no validation).
  const LogSplit* terms_from = log.split("val") ? log.split("val") : log.split("train");
  if (terms_from)
    for (const auto& name : terms_from->names) {
      if (name == "loss" || !train::is_loss_term(name)) continue;
      Panel p;
      p.title = name, p.x_label = "step", p.y_label = "loss", p.log_y = true, p.integer_x = true;
      add_train(&p, log, name, window);
      add_points(&p, log, "val", name, "val", kValColor);
      out.panels.push_back(std::move(p));
      ++out.loss_terms;
    }

  // One panel per sampled metric, the value on the real rooms as a dashed line.
  std::vector<std::string> metrics;
  for (const char* split : {"sample", "sample_reference"})
    if (const LogSplit* s = log.split(split))
      for (const auto& name : s->names)
        // "seconds" is what a sampled validation cost (docs/training.md), not a metric.
        if (name != "seconds" && std::find(metrics.begin(), metrics.end(), name) == metrics.end())
          metrics.push_back(name);
  for (const auto& name : metrics) {
    Panel p;
    p.title = "sample: " + name, p.x_label = "step", p.y_label = name, p.integer_x = true;
    add_points(&p, log, "sample", name, "sampled", kSampleColor);
    const auto* ref = series_of(log, "sample_reference", name);
    if (ref && !ref->empty() && std::isfinite(ref->back().value))
      p.refs.push_back({"real " + eval::format_tick(ref->back().value), ref->back().value, kRealColor});
    out.panels.push_back(std::move(p));
    ++out.sample_metrics;
  }
  return out;
}

// Shortest %g text that reads back as the same double: 0.0005, 0.8, 1e-07 ("nan" for NaN).
std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Rows of one stage: split by split (train, val, sample, sample_reference), key by key, in file order.
size_t append_csv(std::string* csv, const std::string& stage, const RunLog& log) {
  size_t rows = 0;
  for (const auto& split : train::run_log_splits()) {
    const LogSplit* s = log.split(split);
    if (!s) continue;
    for (const auto& name : s->names)
      for (const auto& p : s->series.at(name)) {
        *csv += csv_field(stage) + "," + split + "," + std::to_string(p.step) + "," + csv_field(name) + "," +
                number_text(p.value) + "\n";
        ++rows;
      }
  }
  return rows;
}

int64_t records(const RunLog& log, const std::string& split) {
  const LogSplit* s = log.split(split);
  return s ? s->records : 0;
}

// Auto smoothing: a running mean over 1 % of the train steps (at most 1000).
int auto_window(const RunLog& log) {
  const int64_t n = records(log, "train");
  return static_cast<int>(std::clamp<int64_t>((n + 50) / 100, 1, 1000));
}

std::string figure_title(const std::string& stage, const std::string& dir, const RunLog& log) {
  std::ostringstream os;
  os << stage << ": " << dir;
  const auto* steps = series_of(log, "train", "loss");
  if (steps && !steps->empty()) os << ", step " << steps->back().step;
  const auto* val = series_of(log, "val", "loss");
  if (val && !val->empty()) os << ", val loss " << eval::format_tick(val->back().value);
  return os.str();
}

// X.png -> X_<stage>.png (X -> X_<stage>.png without the extension).
std::string stage_out_path(const std::string& out, const std::string& stage) {
  fs::path p(out);
  const std::string ext = p.extension() == ".png" ? ".png" : "";
  std::string stem = ext.empty() ? out : (p.parent_path() / p.stem()).string();
  return stem + "_" + stage + ".png";
}

void make_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
}

int run_train_curves(const std::vector<std::string>& args) {
  std::string run, out, csv;
  int smooth = 0, columns = 3;
  ArgParser p("train curves",
              "Plot the learning curves of a training run from its log.jsonl files: the loss, each loss term and\n"
              "each sampled layout metric against the step, one PNG per stage.");
  p.positional("RUN", &run,
               "a stage folder holding log.jsonl (e.g. runs/bedroom/box), or a `caslayout train --out` folder\n"
               "      whose stage subfolders hold one");
  p.option("--out", &out, "FILE.png",
           "picture to write (default: <stage folder>/curves.png); for a run with several stages FILE_<stage>.png");
  p.option("--csv", &csv, "FILE", "also write every logged value as CSV: stage,split,step,metric,value");
  p.option("--smooth", &smooth, "N", "running mean over N train steps (1 = raw; 0 = 1 % of the steps)");
  p.option("--columns", &columns, "N", "panels per row");
  p.epilog(
      "Panels: loss (train, its running mean, val; log scale), one per loss term, one per sampled metric with the\n"
      "value on the real validation rooms as a dashed line \"real\". See docs/curves.md.\n\n"
      "examples:\n  caslayout train curves runs/bedroom\n"
      "  caslayout train curves runs/bedroom/box --out box.png --csv box.csv --smooth 200");
  if (!p.parse(args)) return 0;
  if (smooth < 0) throw UsageError("train curves: --smooth expects N >= 0 (0 = automatic)");
  if (columns < 1) throw UsageError("train curves: --columns expects N >= 1");

  const auto stages = train::find_stage_logs(run);
  std::string table = "stage,split,step,metric,value\n";
  size_t rows = 0;
  eval::PlotStyle style;
  style.columns = columns;
  for (const auto& st : stages) {
    const RunLog log = train::read_run_log(data::join_path(st.dir, "log.jsonl"));
    const int window = smooth > 0 ? smooth : auto_window(log);
    const StagePlot plot = build_panels(log, window);
    const data::Image img = eval::render_figure(plot.panels, figure_title(st.stage, st.dir, log), style);
    const std::string png = out.empty() ? data::join_path(st.dir, "curves.png")
                            : stages.size() == 1 ? out
                                                 : stage_out_path(out, st.stage);
    make_parent(png);
    data::write_png(png, img);
    if (!csv.empty()) rows += append_csv(&table, st.stage, log);
    std::cout << st.stage << ": " << png << " (" << img.width << "x" << img.height << " px, " << plot.panels.size()
              << " panels: loss, " << plot.loss_terms << " loss terms, " << plot.sample_metrics
              << " sampled metrics; points: " << records(log, "train") << " train (mean of " << window << "), "
              << records(log, "val") << " val, " << records(log, "sample") << " sample, "
              << records(log, "sample_reference") << " reference"
              << (log.cut_last_line ? "; last line incomplete, skipped" : "") << ")\n";
  }
  if (!csv.empty()) {
    make_parent(csv);
    data::write_file_atomic(csv, table);
    std::cout << "csv: " << csv << " (" << rows << " rows)\n";
  }
  return 0;
}

}  // namespace
CL_COMMAND("train curves", "plot a run's learning curves (loss, terms, sampled metrics) as PNG, values as CSV", run_train_curves);
}  // namespace caslayout::cli
