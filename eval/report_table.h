#pragma once
// The evaluation table in the paper's style: one line per metric with the
// generated set's value, the real set's value (reference), the paper's CasLayout
// number for the room type where one exists, and a note. Substitute metrics are
// marked "*" and never shown beside a paper number (docs/design/metrics.md §11).
#include <string>

#include "eval/evaluate.h"

namespace caslayout::eval {

// The paper's CasLayout value for a metric row and room type, as printed in the
// paper (with / without floor plan where it gives both), or "" if none.
std::string paper_value(const std::string& key, const std::string& room_type);

// The text table; `gen_label` and `real_label` head the two value columns.
std::string format_report(const EvalReport& rep, const std::string& gen_label, const std::string& real_label);

}  // namespace caslayout::eval
