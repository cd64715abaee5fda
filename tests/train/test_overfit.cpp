// Every task overfits one small batch (the loss falls by at least 90 %) with the
// same batch and noise at every step (RunOptions::overfit_one_batch), and the
// co-training gradient reaches the VAE encoder through the latents.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>

#include "core/ops/elementwise.h"
#include "diffusion/sampler_random.h"
#include "diffusion/stage_spec.h"
#include "train/stage_task.h"
#include "train/trainer.h"
#include "train/vae_task.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

namespace {

struct Tasks {
  std::unique_ptr<StageTask> stage;
  std::unique_ptr<RelationVaeTask> vae, frozen;
  std::unique_ptr<EncoderLatents> latents;
  std::unique_ptr<CoTrainTask> co;
  TrainTask* task = nullptr;
};

// The task `name` on tiny networks; stages that read latents get them from a
// frozen, randomly initialised VAE encoder (deterministic latents are all the
// overfit check needs).
Tasks make_tasks(const std::string& name, const TrainConfig& cfg, const TrainData& data) {
  Tasks t;
  Rng init(3);
  if (name == "vae" || name == "cotrain") {
    t.vae = std::make_unique<RelationVaeTask>(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, init);
    t.task = t.vae.get();
  }
  if (name != "vae") {
    t.stage = std::make_unique<StageTask>(diffusion::stage_spec_by_name(name == "cotrain" ? "box" : name), cfg.model,
                                          stage_task_options(cfg, name), init);
    t.task = t.stage.get();
  }
  if (name == "cotrain") {
    t.co = std::make_unique<CoTrainTask>(*t.vae, *t.stage, 1.0, 1.0, CotrainLatent::Sample);
    t.task = t.co.get();
  } else if (t.stage && t.stage->reads_latents()) {
    Rng vinit(5);
    t.frozen = std::make_unique<RelationVaeTask>(resolve_vae_config(cfg), data.vocab(), data.normalizer().elements, vinit);
    t.frozen->set_training(false);
    t.latents = std::make_unique<EncoderLatents>(*t.frozen, "random init", name == "relation_latent");
    t.latents->fit(data, 8, 1);
    t.stage->set_latent_source(t.latents.get());
  }
  return t;
}

}  // namespace

TEST_CASE("every task overfits one small batch (loss falls >= 90%)", "[train][overfit][slow]") {
  TrainConfig cfg = testing::tiny_config();
  cfg.model.denoiser.dropout = 0.0;  // memorising needs the same network every step
  cfg.adamw.lr = 3e-3;
  cfg.adamw.weight_decay = 0.0;
  cfg.val_every = 0;
  cfg.checkpoint_every = 0;
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  for (const std::string name : {"type", "property", "relation_latent", "box", "vae", "cotrain"}) {
    Tasks t = make_tasks(name, cfg, data);
    std::vector<double> losses;
    RunOptions ro;
    ro.dir = testing::scratch_dir("overfit_" + name);
    ro.steps = 400;
    ro.batch_size = 2;
    ro.overfit_one_batch = true;
    ro.on_step = [&](const StepRecord& r) { losses.push_back(r.loss); };
    RunResult r = Trainer(*t.task, data, cfg, ro).run();
    REQUIRE(r.status == RunStatus::Completed);
    double last = 0;
    for (size_t i = losses.size() - 10; i < losses.size(); ++i) last += losses[i] / 10;
    INFO(name << ": first loss " << losses.front() << ", mean of the last 10 " << last);
    CHECK(last <= 0.1 * losses.front());
  }
}

TEST_CASE("co-training: the box-diffusion loss reaches the VAE encoder through the latents", "[train][cotrain]") {
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  Tasks t = make_tasks("cotrain", cfg, data);
  TrainBatch batch = data.train_batch(0, 4);
  diffusion::SeededRandom noise(1);
  Rng rng(2);
  TaskRandom r{noise, rng};
  // Only the box stage's loss, on latents produced by the VAE encoder.
  relation::VaeBatch vb = t.vae->vae_batch(batch);
  relation::VaeLossTerms vt = t.vae->vae_loss(vb, rng);
  LossTerms box = t.stage->loss_with(batch, r, relation::latents_to_slots(vt.latents, vb, batch.nodes.N));
  box.total.backward();
  double enc = 0, dec = 0;
  int enc_params = 0;
  for (const auto& [name, p] : t.vae->parameters()) {
    if (!p.has_grad()) continue;
    double s = 0;
    for (int64_t i = 0; i < p.grad().numel(); ++i) s += std::fabs(p.grad()[i]);
    if (name.rfind("vae.encoder.", 0) == 0) enc += s, ++enc_params;
    if (name.rfind("vae.decoder.", 0) == 0) dec += s;
  }
  REQUIRE(enc_params > 0);
  REQUIRE(enc > 0);     // the diffusion loss trains the encoder ...
  REQUIRE(dec == 0.0);  // ... and only through the latents (the decoder is not on the path)
  // The co-training total is the 1 : 1 sum of the two losses.
  diffusion::SeededRandom noise2(1);
  Rng rng2(2);
  LossTerms both = t.co->loss(batch, TaskRandom{noise2, rng2});
  REQUIRE(both.total.value()[0] == Approx(vt.total.value()[0] + box.total.value()[0]).epsilon(1e-6));
  std::vector<std::string> names;
  for (const auto& [n, v] : both.terms) names.push_back(n);
  REQUIRE(names == std::vector<std::string>{"loss_eps", "loss_recon", "loss_rel_ce", "loss_kl"});
}

TEST_CASE("co-training: the noisy VAE term adds the edited copies' VAE loss, in training only", "[train][cotrain]") {
  TrainConfig cfg = testing::tiny_config();
  cfg.p_relation_noise = 1.0;
  cfg.relation_noise_rate = 0.5;
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  data.set_noisy_graph_copies(true);
  Tasks t = make_tasks("cotrain", cfg, data);
  CoTrainTask noisy(*t.vae, *t.stage, 1.0, 1.0, CotrainLatent::Sample, 0.5);
  TrainBatch batch = data.train_batch(0, 4);
  // The same draws in the same order: the paper's loss, then the copies' VAE loss.
  diffusion::SeededRandom noise(1);
  Rng rng(2);
  LossTerms plain = t.co->loss(batch, TaskRandom{noise, rng});
  relation::VaeLossTerms copies = t.vae->vae_loss(t.vae->vae_batch(batch, /*noisy=*/true), rng);
  diffusion::SeededRandom noise2(1);
  Rng rng2(2);
  LossTerms both = noisy.loss(batch, TaskRandom{noise2, rng2});
  REQUIRE(both.total.value()[0] ==
          Approx(plain.total.value()[0] + 0.5 * copies.total.value()[0]).epsilon(1e-6));
  REQUIRE(copies.rel_ce.value()[0] != Approx(plain.terms[2].second.value()[0]).epsilon(1e-3));  // other targets
  REQUIRE(both.terms.back().first == "loss_rel_ce_noisy");
  // Validation: the paper's loss alone (val batches carry no copies).
  noisy.set_training(false);
  TrainBatch vb = data.val_batch(0, 4);
  diffusion::SeededRandom noise3(1);
  Rng rng3(2);
  LossTerms val = noisy.loss(vb, TaskRandom{noise3, rng3});
  REQUIRE(val.terms.size() == 4);
  noisy.set_training(true);
}
