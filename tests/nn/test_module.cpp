// Module: dotted parameter paths, registration rules, train/eval, summaries,
// the docs/design/cascade.md parameter counts, and state round trips through a checkpoint.
#include <catch2/catch.hpp>

#include "core/ops/reduce.h"
#include "nn/block.h"
#include "nn/embedding.h"
#include "nn/linear.h"
#include "nn/mlp.h"
#include "nn/module.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;
using nn_test::input_error;
using nn_test::same_bits;

namespace {

// A toy network with nesting and a list, to exercise paths.
class Toy : public Module {
 public:
  Toy(int64_t d, Rng& rng) : emb_(10, d, rng), head_(d, 3, rng, false) {
    register_module("emb", emb_);
    for (int i = 0; i < 2; ++i) blocks_.emplace(std::vector<int64_t>{d, 2 * d, d}, Activation::Gelu, rng);
    register_module("blocks", blocks_);
    register_module("head", head_);
    scale_ = Var(Tensor::full(Shape{1}, 0.5f));
    register_param("scale", scale_);
  }
  std::string type_name() const override { return "Toy"; }
  Var forward(const IndexTensor& ids) const {
    Var h = emb_.forward(ids);
    for (size_t i = 0; i < blocks_.size(); ++i) h = blocks_[i].forward(h);
    return head_.forward(h);
  }
  void register_again() { register_param("scale", scale_); }

 private:
  Embedding emb_;
  ModuleList<Mlp> blocks_;
  Linear head_;
  Var scale_;
};

BlockConfig model_md_block(int64_t d, int cross) {
  BlockConfig c;
  c.dim = d;
  c.heads = static_cast<int>(d / 64);
  c.num_cross = cross;
  c.t_dim = 128;
  return c;  // AdaLN, GEGLU 4d, q/k/v bias-free, output bias, context width d
}

}  // namespace

TEST_CASE("named_parameters yields dotted paths in registration order", "[nn]") {
  Rng rng(1);
  Toy toy(4, rng);
  std::vector<std::string> names;
  for (auto& [n, v] : toy.named_parameters()) names.push_back(n);
  const std::vector<std::string> want = {
      "scale",           "emb.weight",      "blocks.0.layers.0.weight", "blocks.0.layers.0.bias",
      "blocks.0.layers.1.weight", "blocks.0.layers.1.bias", "blocks.1.layers.0.weight",
      "blocks.1.layers.0.bias",   "blocks.1.layers.1.weight", "blocks.1.layers.1.bias", "head.weight"};
  CHECK(names == want);
  for (auto& [n, v] : toy.named_parameters("model")) CHECK(n.rfind("model.", 0) == 0);
  for (auto& v : toy.parameters()) CHECK(v.requires_grad());
  CHECK(toy.num_parameters() == 1 + 40 + 2 * (4 * 8 + 8 + 8 * 4 + 4) + 12);
  CHECK_THROWS_AS(toy.register_again(), InternalError);
}

TEST_CASE("train/eval propagates; freezing clears requires_grad", "[nn]") {
  Rng rng(2);
  Toy toy(4, rng);
  CHECK(toy.training());
  toy.eval();
  CHECK_FALSE(toy.training());
  for (auto& [n, c] : toy.children()) CHECK_FALSE(c->training());
  toy.train();
  CHECK(toy.children()[1].second->children()[0].second->training());
  toy.set_requires_grad(false);
  for (auto& v : toy.parameters()) CHECK_FALSE(v.requires_grad());
}

TEST_CASE("summary counts parameters per child", "[nn]") {
  Rng rng(3);
  Toy toy(4, rng);
  auto rows = toy.summary(1);
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].path == "");
  CHECK(rows[0].params == toy.num_parameters());
  CHECK(rows[1].path == "emb");
  CHECK(rows[1].params == 40);
  CHECK(rows[2].path == "blocks");
  CHECK(rows[2].params == 2 * 76);
  CHECK(rows[3].params == 12);
  const std::string table = toy.summary_table(2);
  CHECK(table.find("blocks.1") != std::string::npos);
  CHECK(table.find("Mlp(4 -> 8 -> 4, gelu)") != std::string::npos);
}

TEST_CASE("blocks have docs/design/cascade.md's exact parameter counts", "[nn]") {
  // docs/design/cascade.md §3 table, d = 256: 5 × (self + cross) = 7,558,400; S4 (self + 2 cross) 9,200,640.
  Rng rng(4);
  TransformerBlock b1(model_md_block(256, 1), rng);
  TransformerBlock b2(model_md_block(256, 2), rng);
  CHECK(5 * b1.num_parameters() == 7558400);
  CHECK(5 * b2.num_parameters() == 9200640);
  // Paths as the STYLE guide spells them.
  bool found = false;
  for (auto& [n, v] : b2.named_parameters("blocks.2"))
    found = found || n == "blocks.2.cross.1.wq.weight";
  CHECK(found);
}

TEST_CASE("module state round-trips through a checkpoint bit-exactly", "[nn][checkpoint]") {
  Rng r1(5), r2(99);
  Toy a(6, r1), b(6, r2);  // same layout, different values
  const std::string path = nn_test::tmp_path("toy.clck");
  CheckpointWriter w;
  w.meta()["config"] = {{"dim", 6}};
  a.save_state(w, "model");
  w.write(path);

  CheckpointReader r(path);
  b.load_state(r, "model");
  auto pa = a.named_parameters(), pb = b.named_parameters();
  for (size_t i = 0; i < pa.size(); ++i) {
    INFO(pa[i].first);
    CHECK(same_bits(pa[i].second.value(), pb[i].second.value()));
  }
  // Identical outputs.
  IndexTensor ids(Shape{2, 3}, {1, 2, 3, 4, 5, 6});
  CHECK(same_bits(a.forward(ids).value(), b.forward(ids).value()));
}

TEST_CASE("loading a checkpoint of another shape names the file and every tensor", "[nn][checkpoint]") {
  Rng r1(6), r2(7);
  Toy small(4, r1), big(5, r2);
  const std::string path = nn_test::tmp_path("toy_small.clck");
  CheckpointWriter w;
  small.save_state(w, "model");
  w.write(path);
  CheckpointReader r(path);
  const auto before = big.named_parameters()[1].second.value().clone();
  const std::string msg = input_error([&] { big.load_state(r, "model"); });
  INFO(msg);
  CHECK(msg.find(path) != std::string::npos);
  CHECK(msg.find("model.emb.weight is [10, 4] in the file, the model expects [10, 5]") != std::string::npos);
  CHECK(msg.find("model.head.weight is [3, 4] in the file, the model expects [3, 5]") != std::string::npos);
  CHECK(msg.find("10 problems") != std::string::npos);  // every mis-shaped tensor, in one message
  // Nothing was changed by the failed load.
  CHECK(same_bits(big.named_parameters()[1].second.value(), before));

  // Missing and unexpected: a model with one block more / less.
  class Two : public Module {
   public:
    Two(int n, Rng& rng) {
      for (int i = 0; i < n; ++i) l_.emplace(3, 3, rng);
      register_module("l", l_);
    }
    std::string type_name() const override { return "Two"; }
    ModuleList<Linear> l_;
  };
  Rng r3(8);
  Two two(2, r3), three(3, r3);
  const std::string p2 = nn_test::tmp_path("two.clck");
  CheckpointWriter w2;
  three.save_state(w2);
  w2.write(p2);
  CheckpointReader rr(p2);
  const std::string m2 = input_error([&] { two.load_state(rr); });
  CHECK(m2.find("unexpected (2):\n    l.2.weight [3, 3]\n    l.2.bias [3]") != std::string::npos);
  CheckpointWriter w3;
  two.save_state(w3);
  w3.write(p2);
  CheckpointReader rr2(p2);
  const std::string m3 = input_error([&] { three.load_state(rr2); });
  CHECK(m3.find("missing (2):\n    l.2.weight [3, 3]\n    l.2.bias [3]") != std::string::npos);
}

TEST_CASE("copy_state_from copies values between identical layouts", "[nn]") {
  Rng r1(9), r2(10);
  Toy a(4, r1), b(4, r2), c(5, r2);
  b.copy_state_from(a);
  for (size_t i = 0; i < a.parameters().size(); ++i)
    CHECK(same_bits(a.parameters()[i].value(), b.parameters()[i].value()));
  CHECK_THROWS_AS(c.copy_state_from(a), InternalError);
}

TEST_CASE("save_module / load_module round-trip a module with its config", "[nn][checkpoint]") {
  Rng r1(11), r2(12);
  Toy a(4, r1), b(4, r2);
  const std::string path = nn_test::tmp_path("toy_file.clck");
  save_module(a, path, {{"dim", 4}});
  const auto meta = load_module(b, path);
  CHECK(meta["config"]["dim"] == 4);
  for (size_t i = 0; i < a.parameters().size(); ++i)
    CHECK(same_bits(a.parameters()[i].value(), b.parameters()[i].value()));
}
