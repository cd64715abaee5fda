#include "nn/module.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "core/error.h"

namespace caslayout::nn {

std::string join_name(const std::string& prefix, const std::string& name) {
  if (prefix.empty()) return name;
  if (name.empty()) return prefix;
  return prefix + "." + name;
}

void Module::check_name(const std::string& name) const {
  CL_CHECK(!name.empty() && name.find('.') == std::string::npos, "Module ", type_name(),
           ": bad member name '", name, "' (non-empty, no '.')");
  auto taken = [&name](const auto& list) {
    return std::any_of(list.begin(), list.end(), [&name](const auto& p) { return p.first == name; });
  };
  CL_CHECK(!taken(params_) && !taken(buffers_) && !taken(children_), "Module ", type_name(), ": name '",
           name, "' registered twice");
}

void Module::register_param(const std::string& name, Var& slot) {
  check_name(name);
  CL_CHECK(slot.defined(), "Module: parameter '", name, "' registered before it was initialised");
  slot.set_requires_grad(true);
  params_.emplace_back(name, &slot);
}

void Module::register_buffer(const std::string& name, Tensor& slot) {
  check_name(name);
  CL_CHECK(slot.defined(), "Module: buffer '", name, "' registered before it was initialised");
  buffers_.emplace_back(name, &slot);
}

void Module::register_module(const std::string& name, Module& child) {
  check_name(name);
  CL_CHECK(&child != this, "Module: a module cannot be its own child");
  children_.emplace_back(name, &child);
}

void Module::collect(const std::string& prefix, std::vector<NamedParam>* params,
                     std::vector<std::pair<std::string, Tensor>>* buffers) const {
  if (params)
    for (const auto& [n, v] : params_) params->emplace_back(join_name(prefix, n), *v);
  if (buffers)
    for (const auto& [n, t] : buffers_) buffers->emplace_back(join_name(prefix, n), *t);
  for (const auto& [n, c] : children_) c->collect(join_name(prefix, n), params, buffers);
}

std::vector<NamedParam> Module::named_parameters(const std::string& prefix) const {
  std::vector<NamedParam> out;
  collect(prefix, &out, nullptr);
  return out;
}

std::vector<Var> Module::parameters() const {
  std::vector<Var> out;
  for (auto& [n, v] : named_parameters()) out.push_back(v);
  return out;
}

std::vector<std::pair<std::string, Tensor>> Module::named_buffers(const std::string& prefix) const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect(prefix, nullptr, &out);
  return out;
}

int64_t Module::num_parameters() const {
  int64_t n = 0;
  for (const auto& [name, v] : named_parameters()) n += v.numel();
  return n;
}

void Module::train(bool on) {
  training_ = on;
  for (auto& [n, c] : children_) c->train(on);
}

void Module::set_requires_grad(bool on) {
  for (auto& [n, v] : named_parameters()) v.set_requires_grad(on);
}

std::vector<ExpectedTensor> Module::state_layout(const std::string& prefix) const {
  std::vector<ExpectedTensor> out;
  for (const auto& [n, v] : named_parameters(prefix)) out.push_back({n, v.shape()});
  for (const auto& [n, t] : named_buffers(prefix)) out.push_back({n, t.shape()});
  return out;
}

void Module::save_state(CheckpointWriter& w, const std::string& prefix) const {
  for (const auto& [n, v] : named_parameters(prefix)) w.add(n, v.value());
  for (const auto& [n, t] : named_buffers(prefix)) w.add(n, t);
}

void Module::load_state(const CheckpointReader& r, const std::string& prefix) {
  r.check_matches(state_layout(prefix), prefix.empty() ? "" : prefix + ".");
  for (auto& [n, v] : named_parameters(prefix)) r.read_into(n, v.value());
  for (auto& [n, t] : named_buffers(prefix)) r.read_into(n, t);
}

void Module::copy_state_from(const Module& other) {
  auto mine = named_parameters();
  auto theirs = other.named_parameters();
  CL_CHECK(mine.size() == theirs.size(), "copy_state_from: ", mine.size(), " vs ", theirs.size(),
           " parameters");
  for (size_t i = 0; i < mine.size(); ++i) {
    CL_CHECK(mine[i].first == theirs[i].first && mine[i].second.shape() == theirs[i].second.shape(),
             "copy_state_from: parameter ", i, " is ", mine[i].first, " ", mine[i].second.shape().str(),
             " here but ", theirs[i].first, " ", theirs[i].second.shape().str(), " in the source");
    mine[i].second.value().copy_from(theirs[i].second.value());
  }
  auto bm = named_buffers();
  auto bt = other.named_buffers();
  CL_CHECK(bm.size() == bt.size(), "copy_state_from: buffer counts differ");
  for (size_t i = 0; i < bm.size(); ++i) {
    CL_CHECK(bm[i].first == bt[i].first && bm[i].second.shape() == bt[i].second.shape(),
             "copy_state_from: buffer ", bm[i].first, " vs ", bt[i].first);
    bm[i].second.copy_from(bt[i].second);
  }
}

void Module::summarise(const std::string& path, int depth, int max_depth,
                       std::vector<SummaryRow>& rows) const {
  rows.push_back({path, type_name(), depth, num_parameters()});
  if (depth >= max_depth) return;
  for (const auto& [n, c] : children_) c->summarise(join_name(path, n), depth + 1, max_depth, rows);
}

std::vector<SummaryRow> Module::summary(int max_depth) const {
  std::vector<SummaryRow> rows;
  summarise("", 0, max_depth, rows);
  return rows;
}

std::string Module::summary_table(int max_depth) const {
  auto rows = summary(max_depth);
  size_t w = 6;  // "(root)"
  for (const auto& r : rows) w = std::max(w, r.path.size() + 2 * static_cast<size_t>(r.depth) + 1);
  std::ostringstream os;
  os << std::left << std::setw(static_cast<int>(w)) << "module" << "  " << std::right << std::setw(12)
     << "params" << "  type\n";
  for (const auto& r : rows) {
    std::string label = std::string(2 * static_cast<size_t>(r.depth), ' ') + (r.path.empty() ? "(root)" : r.path);
    os << std::left << std::setw(static_cast<int>(w)) << label << "  " << std::right << std::setw(12)
       << r.params << "  " << r.type << "\n";
  }
  return os.str();
}

void save_module(const Module& m, const std::string& path, const nlohmann::json& config) {
  CheckpointWriter w;
  w.meta()["config"] = config;
  m.save_state(w);
  w.write(path);
}

nlohmann::json load_module(Module& m, const std::string& path) {
  CheckpointReader r(path);
  m.load_state(r);
  return r.meta();
}

}  // namespace caslayout::nn
