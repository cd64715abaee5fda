// ParamBuffer, AdamW, gradient clipping, LR schedules and EMA: each against its
// formula, bit-exact resume through a checkpoint, and a [bench] of the AdamW
// step over 5.4 M parameters.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/allocator.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"
#include "core/ops/reduce.h"
#include "nn/adamw.h"
#include "nn/ema.h"
#include "nn/linear.h"
#include "nn/lr_schedule.h"
#include "nn/mlp.h"
#include "nn/param_buffer.h"
#include "nn_test_util.h"

using namespace caslayout;
using namespace caslayout::nn;
using nn_test::same_bits;

namespace {

// Two linears with biases: decayed weights and (with decay_matrices_only) undecayed biases.
class Net : public Module {
 public:
  explicit Net(Rng& rng) : a_(3, 5, rng), b_(5, 2, rng) {
    register_module("a", a_);
    register_module("b", b_);
  }
  std::string type_name() const override { return "Net"; }
  Var forward(const Var& x) const { return b_.forward(tanh(a_.forward(x))); }

 private:
  Linear a_, b_;
};

// One training step on a batch drawn from `rng`: the data stream is part of the
// state a resumed run must restore.
void train_step(Net& net, ParamBuffer& buf, AdamW& opt, Ema& ema, Rng& rng, const LrSchedule& sched) {
  Tensor x(Shape{4, 3}), y(Shape{4, 2});
  for (int64_t i = 0; i < x.numel(); ++i) x[i] = rng.normal();
  for (int64_t i = 0; i < y.numel(); ++i) y[i] = rng.normal();
  buf.zero_grad();
  masked_mse(net.forward(Var(x)), Var(y), Tensor(), 4.f).backward();
  buf.clip_grad_norm(0.5);
  opt.step(sched.lr(opt.step_count()));
  ema.update();
}

}  // namespace

TEST_CASE("ParamBuffer makes parameters views of one flat buffer", "[nn][optim]") {
  Rng rng(1);
  Net net(rng);
  const auto before = net.named_parameters();
  std::vector<Tensor> values;
  for (auto& [n, v] : before) values.push_back(v.value().clone());
  ParamBuffer buf(net.named_parameters("net"), decay_matrices_only);
  CHECK(buf.numel() == net.num_parameters());
  CHECK(buf.decay_numel() == 15 + 10);  // the two weight matrices come first
  CHECK(buf.segments()[0].name == "net.a.weight");
  CHECK(buf.segments()[1].name == "net.b.weight");
  CHECK(buf.segments()[2].name == "net.a.bias");
  for (size_t i = 0; i < before.size(); ++i) {
    CHECK(same_bits(before[i].second.value(), values[i]));  // values kept
    CHECK(before[i].second.value().shares_storage(buf.values()));
  }
  // Backward writes straight into the flat gradient buffer.
  Var x(Tensor::full({2, 3}, 0.5f));
  sum_all(net.forward(x)).backward();
  CHECK(buf.grad_norm() > 0);
  CHECK(buf.grads()[buf.find("net.b.bias")->offset] == 2.f);  // d Σ / d bias = batch size
  buf.zero_grad();
  CHECK(buf.grad_norm() == 0);
  buf.check_bound();
  // Clearing a grad breaks the binding, which the optimizer refuses to ignore.
  net.parameters()[0].clear_grad();
  CHECK_THROWS_AS(buf.check_bound(), InternalError);
}

TEST_CASE("AdamW follows the decoupled-decay formula", "[nn][optim]") {
  Rng rng(2);
  Net net(rng);
  ParamBuffer buf(net.named_parameters(), decay_matrices_only);
  AdamWConfig cfg{0.01, 0.9, 0.99, 1e-8, 0.1};
  AdamW opt(buf, cfg);
  const int64_t n = buf.numel();
  std::vector<double> p(static_cast<size_t>(n)), m(p.size(), 0.0), v(p.size(), 0.0);
  for (int64_t i = 0; i < n; ++i) p[static_cast<size_t>(i)] = buf.values()[i];
  for (int t = 1; t <= 5; ++t) {
    for (int64_t i = 0; i < n; ++i) buf.grads()[i] = std::sin(0.7 * i + t);
    opt.step();
    for (int64_t i = 0; i < n; ++i) {
      const size_t k = static_cast<size_t>(i);
      const double g = buf.grads()[i];
      if (i < buf.decay_numel()) p[k] *= 1 - cfg.lr * cfg.weight_decay;
      m[k] = cfg.beta1 * m[k] + (1 - cfg.beta1) * g;
      v[k] = cfg.beta2 * v[k] + (1 - cfg.beta2) * g * g;
      const double mh = m[k] / (1 - std::pow(cfg.beta1, t)), vh = v[k] / (1 - std::pow(cfg.beta2, t));
      p[k] -= cfg.lr * mh / (std::sqrt(vh) + cfg.eps);
    }
  }
  double worst = 0;
  for (int64_t i = 0; i < n; ++i) worst = std::max(worst, std::fabs(p[static_cast<size_t>(i)] - buf.values()[i]));
  CHECK(worst < 1e-6);
  CHECK(opt.step_count() == 5);
}

TEST_CASE("clip_grad_norm scales to the bound and reports the norm", "[nn][optim]") {
  Rng rng(3);
  Net net(rng);
  ParamBuffer buf(net.named_parameters());
  for (int64_t i = 0; i < buf.numel(); ++i) buf.grads()[i] = (i % 2 ? 1.f : -1.f) * 0.5f;
  const double norm = std::sqrt(0.25 * buf.numel());
  CHECK(buf.clip_grad_norm(100.0) == Approx(norm));  // below the bound: untouched
  CHECK(buf.grad_norm() == Approx(norm));
  CHECK(buf.clip_grad_norm(1.0) == Approx(norm));
  CHECK(buf.grad_norm() == Approx(1.0).epsilon(1e-5));
}

TEST_CASE("learning-rate schedules", "[nn][optim]") {
  LrSchedule c;
  c.base_lr = 0.1;
  c.validate();
  CHECK(c.lr(0) == 0.1);
  CHECK(c.lr(12345) == 0.1);
  LrSchedule w{LrShape::LinearWarmup, 0.1, 4};
  w.validate();
  CHECK(w.lr(0) == Approx(0.025));
  CHECK(w.lr(3) == Approx(0.1));
  CHECK(w.lr(100) == Approx(0.1));
  LrSchedule cos{LrShape::Cosine, 0.1, 2, 12, 0.01};
  cos.validate();
  CHECK(cos.lr(1) == Approx(0.1));
  CHECK(cos.lr(2) == Approx(0.1));
  CHECK(cos.lr(7) == Approx(0.01 + 0.09 * 0.5));  // halfway through the cosine
  CHECK(cos.lr(12) == Approx(0.01));
  CHECK(cos.lr(50) == Approx(0.01));
  // A warm restart at 8000 of a 16000-step cosine: the 8000-step schedule up to
  // there, the 16000-step one after (a finished run resumed with more steps).
  LrSchedule first{LrShape::Cosine, 5e-4, 100, 8000, 2e-5}, full{LrShape::Cosine, 5e-4, 100, 16000, 2e-5};
  LrSchedule restarted = full;
  restarted.restarts = {8000};
  restarted.validate();
  for (int64_t s : {0, 99, 100, 4000, 7999}) CHECK(restarted.lr(s) == first.lr(s));
  for (int64_t s : {8000, 12000, 15999, 16000}) CHECK(restarted.lr(s) == full.lr(s));
  CHECK(restarted.lr(8000) > 10 * restarted.lr(7999));  // the jump back up
  LrSchedule late = full;
  late.restarts = {16000};
  CHECK_THROWS_AS(late.validate(), InternalError);
  // Two restarts: an 8000-step run resumed to 12000, then to 20000.
  LrSchedule mid{LrShape::Cosine, 5e-4, 100, 12000, 2e-5}, longer{LrShape::Cosine, 5e-4, 100, 20000, 2e-5};
  LrSchedule twice = longer;
  twice.restarts = {8000, 12000};
  twice.validate();
  for (int64_t s : {0, 100, 7999}) CHECK(twice.lr(s) == first.lr(s));
  for (int64_t s : {8000, 10000, 11999}) CHECK(twice.lr(s) == mid.lr(s));
  for (int64_t s : {12000, 16000, 20000}) CHECK(twice.lr(s) == longer.lr(s));
  CHECK(twice.lr(12000) > 5 * twice.lr(11999));
  LrSchedule unordered = longer;
  unordered.restarts = {12000, 8000};
  CHECK_THROWS_AS(unordered.validate(), InternalError);
  LrSchedule per_epoch;
  per_epoch.base_lr = 1e-4;
  per_epoch.decay_per_epoch = 0.02;
  per_epoch.steps_per_epoch = 256;
  per_epoch.validate();
  CHECK(per_epoch.lr(255) == Approx(1e-4));
  CHECK(per_epoch.lr(256 * 3) == Approx(1e-4 * std::pow(0.98, 3)));
  LrSchedule bad{LrShape::Cosine, 0.1, 5, 5};
  CHECK_THROWS_AS(bad.validate(), InternalError);
  CHECK(lr_shape_from_name("cosine") == LrShape::Cosine);
  CHECK_FALSE(lr_shape_from_name("cosin").has_value());
}

TEST_CASE("EMA: warm-up decay, first update copies, swap and copy_to", "[nn][optim]") {
  Rng rng(4);
  Net net(rng), eval_net(rng);
  ParamBuffer buf(net.named_parameters());
  Ema ema(buf);
  CHECK(ema.decay(0) == 0.0);
  CHECK(ema.decay(9) == Approx(1 - std::pow(10.0, -0.75)));
  CHECK(ema.decay(100000000) == 0.9999);
  buf.values().fill(2.f);
  ema.update();  // decay_0 = 0: the shadow becomes the parameters
  CHECK(ema.shadow()[0] == 2.f);
  buf.values().fill(4.f);
  ema.update();
  const double d1 = ema.decay(1);
  CHECK(ema.shadow()[3] == Approx(d1 * 2 + (1 - d1) * 4));
  ema.swap();
  CHECK(buf.values()[3] == Approx(d1 * 2 + (1 - d1) * 4));
  ema.swap();
  CHECK(buf.values()[3] == 4.f);
  ema.copy_to(eval_net);
  CHECK(eval_net.parameters()[0].value()[0] == ema.shadow()[0]);
}

TEST_CASE("training resumed from a checkpoint continues bit-exactly", "[nn][optim][checkpoint]") {
  const int steps = 12;
  LrSchedule sched{LrShape::Cosine, 0.05, 3, steps, 0.001};
  AdamWConfig cfg{0.05, 0.9, 0.999, 1e-8, 0.02};

  // Straight run.
  Rng init_a(5), data_a(6);
  Net a(init_a);
  ParamBuffer buf_a(a.named_parameters());
  AdamW opt_a(buf_a, cfg);
  Ema ema_a(buf_a);
  for (int s = 0; s < steps; ++s) train_step(a, buf_a, opt_a, ema_a, data_a, sched);

  // Half, save everything, load into fresh objects built from another seed, finish.
  const std::string path = nn_test::tmp_path("resume.clck");
  {
    Rng init_b(5), data_b(6);
    Net b(init_b);
    ParamBuffer buf_b(b.named_parameters());
    AdamW opt_b(buf_b, cfg);
    Ema ema_b(buf_b);
    for (int s = 0; s < steps / 2; ++s) train_step(b, buf_b, opt_b, ema_b, data_b, sched);
    CheckpointWriter w;
    b.save_state(w, "model");
    opt_b.save_state(w);
    ema_b.save_state(w);
    w.meta()["rng"] = rng_state_to_json(data_b);
    w.write(path);
  }
  Rng init_c(999), data_c(0);
  Net c(init_c);
  ParamBuffer buf_c(c.named_parameters());
  AdamW opt_c(buf_c, cfg);
  Ema ema_c(buf_c);
  {
    CheckpointReader r(path);
    c.load_state(r, "model");
    opt_c.load_state(r);
    ema_c.load_state(r);
    rng_state_from_json(data_c, r.meta()["rng"], path, "/meta/rng");
  }
  CHECK(opt_c.step_count() == steps / 2);
  for (int s = steps / 2; s < steps; ++s) train_step(c, buf_c, opt_c, ema_c, data_c, sched);

  CHECK(same_bits(buf_a.values(), buf_c.values()));
  CHECK(same_bits(opt_a.exp_avg(), opt_c.exp_avg()));
  CHECK(same_bits(opt_a.exp_avg_sq(), opt_c.exp_avg_sq()));
  CHECK(same_bits(ema_a.shadow(), ema_c.shadow()));
  // And the run did train: the parameters moved.
  Rng init_d(5);
  Net fresh(init_d);
  CHECK_FALSE(same_bits(fresh.parameters()[0].value(), a.parameters()[0].value()));

  // An optimizer state saved for another model is refused, naming the file and tensor.
  Rng r2(7);
  Mlp other({3, 4, 2}, Activation::Gelu, r2);
  ParamBuffer buf_o(other.named_parameters());
  AdamW opt_o(buf_o, cfg);
  CheckpointReader r(path);
  const std::string msg = nn_test::input_error([&] { opt_o.load_state(r); });
  CHECK(msg.find(path) != std::string::npos);
  CHECK(msg.find("adamw.m.layers.0.weight") != std::string::npos);
  CHECK(msg.find("unexpected") != std::string::npos);
}

TEST_CASE("AdamW step over 5.4 M parameters", "[bench]") {
  // docs/design/performance.md §3/§4: the reference denoiser has 5,418,528 parameters;
  // target <= 6 ms per step.
  Rng rng(8);
  Var w(Tensor(Shape{5418528}), true);
  for (int64_t i = 0; i < w.numel(); ++i) w.value()[i] = 0.01f * static_cast<float>(i % 97);
  ParamBuffer buf({{"w", w}});
  for (int64_t i = 0; i < buf.numel(); ++i) buf.grads()[i] = 1e-3f * static_cast<float>(i % 89) - 0.04f;
  AdamW opt(buf, AdamWConfig());
  Ema ema(buf);
  for (int i = 0; i < 3; ++i) opt.step();  // warm up: first touch of m and v
  const uint64_t fresh = pool_stats().fresh_bytes;
  const int reps = 30;
  std::vector<double> ms;
  for (int i = 0; i < reps; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    opt.step();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::vector<double> ema_ms, clip_ms;
  for (int i = 0; i < reps; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    ema.update();
    auto t1 = std::chrono::steady_clock::now();
    buf.clip_grad_norm(1e9);
    auto t2 = std::chrono::steady_clock::now();
    ema_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    clip_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  std::sort(ema_ms.begin(), ema_ms.end());
  std::sort(clip_ms.begin(), clip_ms.end());
  std::printf("AdamW step, %lld params: median %.2f ms, best %.2f ms (%.1f GB/s); EMA %.2f ms; grad norm %.2f ms\n",
              static_cast<long long>(buf.numel()), ms[reps / 2], ms[0], 7.0 * 4 * buf.numel() / (ms[0] * 1e6),
              ema_ms[reps / 2], clip_ms[reps / 2]);
  CHECK(pool_stats().fresh_bytes == fresh);  // no allocation per step
  // Best of passes, as docs/design/performance.md quotes absolute times (the machine is shared and noisy).
  CHECK(ms[0] <= 6.0);
}
