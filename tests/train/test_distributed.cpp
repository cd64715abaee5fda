// Data-parallel training without MPI: ranks are simulated in one process, so the
// arithmetic of train/distributed.h is checked on every build — shards cover the
// batch, the shard noise is the one-process noise, and the count-weighted shares
// of N "ranks" sum to the one-process loss and gradient. (Under mpirun the same
// functions run across processes: tests/cli/mpi_train.sh.)
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>

#include "core/ops/elementwise.h"
#include "diffusion/stage_spec.h"
#include "nn/param_buffer.h"
#include "train/distributed.h"
#include "train/stage_task.h"
#include "train/seeds.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;

TEST_CASE("shard_range splits a batch into contiguous, balanced rows", "[distributed]") {
  for (int batch : {1, 4, 7, 32})
    for (int size = 1; size <= std::min(batch, 5); ++size) {
      int next = 0;
      for (int r = 0; r < size; ++r) {
        ShardRange s = shard_range(batch, r, size);
        CHECK(s.lo == next);
        CHECK((s.rows() == batch / size || s.rows() == batch / size + 1));
        next = s.hi;
      }
      CHECK(next == batch);
    }
  CHECK(shard_range(4, 0, 1).whole());
  CHECK_FALSE(shard_range(4, 1, 2).whole());
}

TEST_CASE("RowShardRandom hands each shard its rows of the one-process draws", "[distributed]") {
  const int B = 7;
  const size_t m = 40;  // values per row (above the bulk-fill threshold in total)
  diffusion::SeededRandom full(99);
  std::vector<uint64_t> t(B);
  for (auto& v : t) v = full.uniform_index(1000);
  std::vector<float> eps(B * m);
  full.fill_normal(eps.data(), eps.size());
  std::vector<double> eps2(B * 3);
  full.fill_normal(eps2.data(), eps2.size());

  for (int size : {2, 3}) {
    for (int r = 0; r < size; ++r) {
      ShardRange s = shard_range(B, r, size);
      diffusion::SeededRandom base(99);
      RowShardRandom shard(base, s);
      for (int b = s.lo; b < s.hi; ++b) CHECK(shard.uniform_index(1000) == t[b]);
      std::vector<float> e(s.rows() * m);
      shard.fill_normal(e.data(), e.size());
      for (size_t i = 0; i < e.size(); ++i) REQUIRE(e[i] == eps[s.lo * m + i]);
      std::vector<double> e2(s.rows() * 3);
      shard.fill_normal(e2.data(), e2.size());
      for (size_t i = 0; i < e2.size(); ++i) REQUIRE(e2[i] == eps2[s.lo * 3 + i]);
    }
  }
  diffusion::SeededRandom base(1);
  RowShardRandom shard(base, shard_range(B, 0, 2));
  std::vector<float> odd(5);
  CHECK_THROWS(shard.fill_normal(odd.data(), odd.size()));  // 5 values are not per-row over 4 rows
}

namespace {

// The tiny fixture network with dropout off (dropout masks are the one draw a
// shard does not reproduce).
TrainConfig no_dropout_config() {
  TrainConfig cfg = testing::tiny_config();
  cfg.model.denoiser.dropout = 0.0;
  return cfg;
}

}  // namespace

TEST_CASE("slice_batch keeps the rows of every per-room array", "[distributed]") {
  TrainConfig cfg = no_dropout_config();
  TrainDataOptions o;
  o.quiet = true;
  TrainData data(cfg, cfg.model.denoiser.n_max, o, nullptr);
  TrainBatch b = data.train_batch(3, 4);
  TrainBatch s = slice_batch(b, 1, 3);
  const auto& n = b.nodes;
  const auto& q = s.nodes;
  REQUIRE(q.B == 2);
  CHECK(q.N == n.N);
  CHECK(q.uids == std::vector<std::string>(n.uids.begin() + 1, n.uids.begin() + 3));
  CHECK(s.room_ids == std::vector<size_t>(b.room_ids.begin() + 1, b.room_ids.begin() + 3));
  const size_t bn = static_cast<size_t>(n.N), mm = static_cast<size_t>(n.M) * n.M;
  CHECK(std::equal(q.translation.begin(), q.translation.end(), n.translation.begin() + 3 * bn));
  CHECK(std::equal(q.type_index.begin(), q.type_index.end(), n.type_index.begin() + bn));
  CHECK(std::equal(q.floor_mask.begin(), q.floor_mask.end(), n.floor_mask.begin() + mm));
  CHECK(q.rotation_k[0] == n.rotation_k[1]);
  CHECK(s.rooms.size() == 2);
  CHECK(s.rooms[1].uid == b.rooms[2].uid);
  CHECK_THROWS(slice_batch(b, 2, 2));
}

TEST_CASE("count-weighted shares of simulated ranks sum to the one-process loss and gradient", "[distributed]") {
  testing::OneThread one;
  TrainConfig cfg = no_dropout_config();
  TrainDataOptions o;
  o.quiet = true;
  TrainData data(cfg, cfg.model.denoiser.n_max, o, nullptr);
  const int B = 5;
  for (const char* stage : {"type", "property"}) {
    Rng init(3);
    StageTask task(diffusion::stage_spec_by_name(stage), cfg.model, stage_task_options(cfg, stage), init);
    task.set_training(true);
    nn::ParamBuffer params(task.parameters());
    const uint64_t noise_seed = derive_seed(cfg.seed, SeedStream::Noise, 11);
    const TrainBatch batch = data.train_batch(11, B);

    // One process.
    params.zero_grad();
    diffusion::SeededRandom n1(noise_seed);
    Rng r1(5);
    LossTerms full = task.loss(batch, TaskRandom{n1, r1});
    full.total.backward();
    const std::vector<float> g1(params.grads().data(), params.grads().data() + params.numel());
    const double loss1 = full.total.value()[0];

    for (int size : {2, 3}) {
      // Phase 1 on every "rank": its loss on its rows; the contributions are summed (the allreduce).
      std::vector<LossTerms> lts;
      std::vector<double> summed;
      for (int r = 0; r < size; ++r) {
        ShardRange s = shard_range(B, r, size);
        diffusion::SeededRandom base(noise_seed);
        RowShardRandom noise(base, s);
        Rng rng(5);
        lts.push_back(task.loss(slice_batch(batch, s.lo, s.hi), TaskRandom{noise, rng}));
        std::vector<double> c = loss_contribution(lts.back(), s);
        if (summed.empty()) summed.assign(c.size(), 0.0);
        for (size_t i = 0; i < c.size(); ++i) summed[i] += c[i];
      }
      // Phase 2: every rank's weighted objective; the gradient buffer sums them (the grad allreduce).
      params.zero_grad();
      for (int r = 0; r < size; ++r) {
        ShardRange s = shard_range(B, r, size);
        ShardLoss sl = finish_loss(lts[r], s, summed);
        CHECK(sl.by_counts);
        CHECK(sl.loss == Approx(loss1).epsilon(1e-5));
        for (size_t k = 0; k < full.terms.size(); ++k) {
          CHECK(sl.terms[k].first == full.terms[k].first);
          CHECK(sl.terms[k].second == Approx(full.terms[k].second.value()[0]).epsilon(1e-5).margin(1e-9));
        }
        CHECK(sl.metrics[0].second == full.metrics[0].second);  // valid_slots: summed counts
        Var obj = shard_objective(lts[r], sl);
        REQUIRE(obj.defined());
        obj.backward();
      }
      double num = 0, den = 0;
      for (int64_t i = 0; i < params.numel(); ++i) {
        const double d = params.grads()[i] - g1[static_cast<size_t>(i)];
        num += d * d, den += double(g1[static_cast<size_t>(i)]) * g1[static_cast<size_t>(i)];
      }
      INFO(stage << " over " << size << " ranks");
      CHECK(den > 0);
      CHECK(std::sqrt(num / den) < 1e-5);
    }
  }
}

TEST_CASE("tasks without term counts are weighted by their rows", "[distributed]") {
  LossTerms lt;
  lt.total = Var(Tensor::from({1}, {2.f}), true);
  lt.terms = {{"a", lt.total}};
  lt.metrics = {{"mean_thing", 4.0}};
  ShardRange s = shard_range(4, 0, 2);  // 2 of 4 rows
  std::vector<double> c = loss_contribution(lt, s);
  REQUIRE(c.size() == 3);
  CHECK(c[0] == 1.0);
  CHECK(c[2] == 2.0);
  ShardLoss sl = finish_loss(lt, s, {3.0, 3.0, 5.0});
  CHECK_FALSE(sl.by_counts);
  CHECK(sl.loss == 3.0);
  CHECK(sl.metrics[0].second == 5.0);
  REQUIRE(sl.weights.size() == 1);
  CHECK(sl.weights[0] == 0.5);

  // Coefficients that do not rebuild the total are a bug in the task.
  LossTerms bad = lt;
  bad.term_counts = {3};
  bad.term_coefs = {2.0};
  CHECK_THROWS(loss_contribution(bad, s));
}

TEST_CASE("a plain process is a group of one", "[distributed]") {
  Communicator& c = Communicator::current();
  CHECK(c.size() == 1);
  CHECK(c.rank() == 0);
  CHECK_FALSE(c.distributed());
  double v[2] = {1.5, -2};
  c.sum(v, 2);
  c.max(v, 2);
  CHECK(v[0] == 1.5);
  CHECK(v[1] == -2);
  std::vector<float> g = {1.f, 2.f};
  c.sum_buckets(g.data(), g.size());
  CHECK(g[1] == 2.f);
  CHECK(c.stats().grad_calls == 0);
}
