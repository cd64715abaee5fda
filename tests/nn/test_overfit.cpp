// A 2-block transformer with self- and cross-attention (AdaLN, GEGLU) memorises
// a tiny synthetic task: the loss must fall by at least 95%. Exercises the
// whole nn stack end to end: modules, fused ops, masks, ParamBuffer, AdamW,
// clipping, schedule.
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>

#include "core/ops/loss.h"
#include "nn/adamw.h"
#include "nn/block.h"
#include "nn/linear.h"
#include "nn/lr_schedule.h"
#include "nn/param_buffer.h"
#include "nn/positional.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;

namespace {

class TinyDenoiser : public Module {
 public:
  TinyDenoiser(int64_t feat, int64_t dim, int64_t ctx_dim, Rng& rng)
      : in_(feat, dim, rng), time_(16, 32, 16, rng), ctx_in_(ctx_dim, dim, rng), head_(dim, feat, rng) {
    register_module("in", in_);
    register_module("time", time_);
    register_module("ctx_in", ctx_in_);
    BlockConfig c;
    c.dim = dim;
    c.heads = 4;
    c.num_cross = 1;
    c.t_dim = 16;
    for (int i = 0; i < 2; ++i) blocks_.emplace(c, rng);
    register_module("blocks", blocks_);
    register_module("head", head_);
  }
  std::string type_name() const override { return "TinyDenoiser"; }
  // x: (B, N, feat), t: (B), ctx: (B, M, ctx_dim) -> (B, N, feat)
  Var forward(const Var& x, const Tensor& t, const Var& ctx, const Tensor& key_mask, const Tensor& ctx_mask) const {
    Var h = in_.forward(x);
    Var tau = time_.forward(t);
    Var c = ctx_in_.forward(ctx);
    for (size_t i = 0; i < blocks_.size(); ++i) h = blocks_[i].forward(h, tau, key_mask, {{c, ctx_mask}});
    return head_.forward(h);
  }

 private:
  Linear in_;
  TimestepEmbedding time_;
  Linear ctx_in_;
  ModuleList<TransformerBlock> blocks_;
  Linear head_;
};

}  // namespace

TEST_CASE("a 2-block transformer with cross-attention overfits a tiny task", "[nn][train]") {
  const int64_t b = 4, n = 6, m = 5, feat = 4, dim = 32, ctx_dim = 8;
  Rng rng(2024);
  TinyDenoiser net(feat, dim, ctx_dim, rng);
  Tensor x = random_tensor({b, n, feat}, rng), ctx = random_tensor({b, m, ctx_dim}, rng);
  Tensor target = random_tensor({b, n, feat}, rng);
  Tensor t = Tensor::from({b}, {10.f, 200.f, 500.f, 900.f});
  Tensor key_mask = nn_test::mask_of({b, n}, "111111 111110 111100 111111");
  Tensor ctx_mask = nn_test::mask_of({b, m}, "11111 11110 11111 11000");
  const float valid = 21.f;

  ParamBuffer params(net.named_parameters());
  AdamW opt(params, AdamWConfig{3e-3, 0.9, 0.999, 1e-8, 0.0});
  LrSchedule sched{LrShape::LinearWarmup, 3e-3, 10};
  auto t0 = std::chrono::steady_clock::now();
  double first = 0, last = 0;
  const int steps = 60;
  for (int s = 0; s < steps; ++s) {
    params.zero_grad();
    Var loss = masked_mse(net.forward(Var(x), t, Var(ctx), key_mask, ctx_mask), Var(target), key_mask, valid);
    loss.backward();
    params.clip_grad_norm(10.0);
    opt.step(sched.lr(s));
    if (s == 0) first = loss.value()[0];
    last = loss.value()[0];
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("overfit: %lld params, loss %.4f -> %.6f (%.2f%% drop) in %d steps, %.2f s\n",
              static_cast<long long>(net.num_parameters()), first, last, 100 * (1 - last / first), steps, secs);
  CHECK(last <= 0.05 * first);
}
