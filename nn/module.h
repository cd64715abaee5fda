#pragma once
// Module: the base of every network piece. A module owns its parameters (Vars
// that require grad) and its child modules as members, and registers both by
// name in its constructor, so parameters are addressed by dotted paths such as
// "blocks.2.cross.wq.weight" — never by position, which breaks silently on
// refactors (STYLE B5). The training flag lives here (no hidden global).
//
// Requires: register_param / register_buffer / register_module are called while
//   the module is built (its constructor, or ModuleList::add), with names free of
//   '.' and each at most once; the registered members are the module's own
//   members (so they live exactly as long as it does).
// Ensures: named_parameters() lists every parameter once with its dotted path
//   (a module's own parameters first, then each child's, in registration
//   order); save_state / load_state write and read exactly that set (plus
//   buffers), and load_state validates names and shapes of the whole set before
//   changing anything (a checksum error found while reading may leave the
//   module partly loaded; the error still names the file and tensor).
// Modules are neither copyable nor movable: registration stores member addresses.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/checkpoint_io.h"
#include "core/tensor.h"
#include "core/var.h"

namespace caslayout::nn {

using NamedParam = std::pair<std::string, Var>;

// "a" + "b" -> "a.b"; an empty prefix adds nothing.
std::string join_name(const std::string& prefix, const std::string& name);

struct SummaryRow {
  std::string path;  // dotted path of the module ("" for the root)
  std::string type;  // Module::type_name()
  int depth = 0;
  int64_t params = 0;  // parameters of the module and all its descendants
};

class Module {
 public:
  virtual ~Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;
  Module(Module&&) = delete;
  Module& operator=(Module&&) = delete;

  // Short description for summaries, e.g. "Linear(64 -> 128)".
  virtual std::string type_name() const = 0;

  // Parameters with dotted paths under `prefix` (own first, then children's).
  std::vector<NamedParam> named_parameters(const std::string& prefix = "") const;
  std::vector<Var> parameters() const;
  // Non-trainable state saved with the parameters (none of the built-in layers has any).
  std::vector<std::pair<std::string, Tensor>> named_buffers(const std::string& prefix = "") const;
  int64_t num_parameters() const;
  const std::vector<std::pair<std::string, Module*>>& children() const { return children_; }

  // Mode, recursive over children. Dropout reads it; layers without
  // mode-dependent behaviour ignore it.
  void train(bool on = true);
  void eval() { train(false); }
  bool training() const { return training_; }
  // Freezes (false) or unfreezes every parameter of this subtree.
  void set_requires_grad(bool on);

  // Parameters and buffers as (full name, shape), the set load_state expects.
  std::vector<ExpectedTensor> state_layout(const std::string& prefix = "") const;
  // Adds parameters and buffers as "<prefix>.<path>" (bare paths if prefix is "").
  void save_state(CheckpointWriter& w, const std::string& prefix = "") const;
  // Validates that the archive holds exactly this module's tensors under prefix
  // (one InputError listing every missing, unexpected and mis-shaped tensor),
  // then reads them into the existing parameter storage.
  void load_state(const CheckpointReader& r, const std::string& prefix = "");
  // Copies all parameter and buffer values from a module of identical layout
  // (e.g. EMA weights into an evaluation copy). InternalError on a mismatch.
  void copy_state_from(const Module& other);

  // One row per module down to max_depth (root = depth 0).
  std::vector<SummaryRow> summary(int max_depth = 2) const;
  // The summary as an aligned text table with a total line.
  std::string summary_table(int max_depth = 2) const;

 protected:
  Module() = default;
  // `slot` must already hold its initial value; it is marked requires_grad.
  void register_param(const std::string& name, Var& slot);
  void register_buffer(const std::string& name, Tensor& slot);
  void register_module(const std::string& name, Module& child);

 private:
  void check_name(const std::string& name) const;
  void collect(const std::string& prefix, std::vector<NamedParam>* params,
               std::vector<std::pair<std::string, Tensor>>* buffers) const;
  void summarise(const std::string& path, int depth, int max_depth, std::vector<SummaryRow>& rows) const;

  std::vector<std::pair<std::string, Var*>> params_;
  std::vector<std::pair<std::string, Tensor*>> buffers_;
  std::vector<std::pair<std::string, Module*>> children_;
  bool training_ = true;
};

// Whole-file conveniences for a module alone: its state as bare paths plus
// meta["config"] = config. load_module returns the file's meta (to check the
// config the caller rebuilt the module from).
void save_module(const Module& m, const std::string& path, const nlohmann::json& config = nlohmann::json::object());
nlohmann::json load_module(Module& m, const std::string& path);

// An indexed list of child modules named "0", "1", ... (so a block's path is
// "blocks.2"). Items are owned here and never move.
template <typename T>
class ModuleList : public Module {
 public:
  ModuleList() = default;
  T& add(std::unique_ptr<T> m) {
    items_.push_back(std::move(m));
    register_module(std::to_string(items_.size() - 1), *items_.back());
    return *items_.back();
  }
  template <typename... Args>
  T& emplace(Args&&... args) {
    return add(std::make_unique<T>(std::forward<Args>(args)...));
  }
  size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  T& operator[](size_t i) { return *items_.at(i); }
  const T& operator[](size_t i) const { return *items_.at(i); }
  std::string type_name() const override { return "ModuleList[" + std::to_string(items_.size()) + "]"; }

 private:
  std::vector<std::unique_ptr<T>> items_;
};

}  // namespace caslayout::nn
