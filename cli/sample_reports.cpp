#include "cli/sample_reports.h"

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "relation/compliance.h"

namespace caslayout::cli {

namespace {

std::string ms_text(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << s * 1000.0 << " ms";
  return os.str();
}

nlohmann::json rate_json(const relation::RowCount& rc) {
  return {{"satisfied", rc.satisfied},
          {"total", rc.total},
          {"rate", rc.total > 0 ? nlohmann::json(rc.rate()) : nlohmann::json(nullptr)}};
}

void print_stage_timing(const infer::StageTiming& t, int batch) {
  std::cerr << "  stage " << std::left << std::setw(16) << diffusion::stage_name(t.stage) << std::right
            << std::setw(12) << ms_text(t.seconds) << " total, " << ms_text(t.seconds / std::max<int64_t>(1, t.scenes))
            << " per scene, " << ms_text(t.seconds / std::max(1, t.runs)) << " per batch of up to " << batch
            << "; network on " << std::setprecision(1)
            << static_cast<double>(t.slots) / static_cast<double>(std::max<int64_t>(1, t.scenes)) << " slots per scene\n";
}

void print_refinement(const infer::RefineSummary& rf, int restarts) {
  std::cerr << "  refine " << std::left << std::setw(16) << "" << std::right << std::setw(12) << ms_text(rf.seconds)
            << " total, " << ms_text(rf.seconds / static_cast<double>(rf.scenes)) << " per scene; kept in "
            << rf.applied << " of " << rf.scenes << " scenes; graph edges met " << rf.satisfied_before << " -> "
            << rf.satisfied_after << " of " << rf.edges << "; " << std::setprecision(1)
            << static_cast<double>(rf.sweeps) / static_cast<double>(rf.scenes) << " sweeps per scene (summed over up to "
            << restarts << (restarts == 1 ? " run)\n" : " runs)\n");
}

}  // namespace

nlohmann::json report_compliance(const std::vector<infer::SceneRequest>& requests, const infer::PipelineResult& res,
                                 const relation::RelationExtractor& extractor) {
  nlohmann::json out;
  relation::ComplianceReport total;
  for (size_t k = 0; k < requests.size(); ++k)
    total.add(relation::score_compliance(*requests[k].graph, res.rooms[k], extractor));
  std::cerr << "compliance with the input graphs (" << requests.size() << " samples):\n";
  for (int r = 0; r < relation::kNumReportRows; ++r) {
    const auto& rc = total.rows[static_cast<size_t>(r)];
    const char* name = relation::report_row_name(static_cast<relation::ReportRow>(r));
    std::cerr << "  " << std::left << std::setw(22) << name << std::right << std::setw(7) << rc.satisfied << " / "
              << std::setw(6) << rc.total << "  ";
    // A category the input graphs never use has no rate (not 100%).
    if (rc.total > 0)
      std::cerr << std::fixed << std::setprecision(1) << 100.0 * rc.rate() << "%\n";
    else
      std::cerr << "n/a\n";
    out[name] = rate_json(rc);
  }
  const auto o = total.overall();
  std::cerr << "  " << std::left << std::setw(22) << "overall" << std::right << std::setw(7) << o.satisfied << " / "
            << std::setw(6) << o.total << "  " << std::fixed << std::setprecision(1) << 100.0 * o.rate() << "%\n";
  out["overall"] = {{"satisfied", o.satisfied}, {"total", o.total}, {"rate", o.rate()}};
  return out;
}

void report_timings(const RunSummary& run, const infer::PipelineOptions& po, const infer::PipelineResult& res) {
  const double scenes = static_cast<double>(run.scenes);
  size_t objects = 0;
  for (const auto& r : res.rooms) objects += r.objects.size();
  std::cerr << "sample: " << std::fixed << std::setprecision(2) << objects / scenes << " objects per scene\n";
  std::cerr << "sample " << infer::task_name(run.task) << ": " << run.scenes << " scenes in " << std::fixed
            << std::setprecision(2) << res.seconds << " s (" << ms_text(res.seconds / scenes) << " per scene); "
            << run.files << " files in " << run.out_dir << "\n";
  for (const auto& t : res.timings) print_stage_timing(t, po.batch);
  if (run.task == infer::Task::Graph && po.symmetry_ties)
    std::cerr << "  symmetry ties: " << res.symmetry_ties << " objects took their symmetric partner's size and codes\n";
  if (res.refine.scenes > 0) print_refinement(res.refine, po.refine.restarts);
  if (run.task == infer::Task::Complete && po.guidance_weight > 0 && res.guidance_loss_first > 0)
    std::cerr << "  guidance: relation CE of the kept objects " << std::setprecision(4) << res.guidance_loss_first
              << " (first step) -> " << res.guidance_loss_last << " (last step, last batch)\n";
}

}  // namespace caslayout::cli
