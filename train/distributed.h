#pragma once
// Data-parallel training (docs/distributed.md): the process group of a run and
// the few collectives the trainer needs, with a one-process fallback when the
// build has no MPI or the process was not started by an MPI launcher; plus the
// pieces that make rank r compute exactly its share of the batch the
// one-process run draws.
//
// The scheme: every rank draws the SAME global batch of the step (the data
// order and augmentations depend only on (seed, step)) and keeps rows
// [lo, hi) of it (ShardRange); the diffusion noise of those rows is cut out of
// the one-process draws (RowShardRandom); each stage loss divides by a count
// of the whole batch (valid slots, element slots), so a rank weights its term k
// by c_k,r / Σ_r c_k,r after one small allreduce of the counts (reduce_loss),
// and the plain allreduce SUM of the flat gradient buffer is then exactly the
// one-process gradient in exact arithmetic. The checkpoint holds nothing
// rank-specific, so a run resumes on any number of ranks.
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/var.h"
#include "diffusion/sampler_random.h"
#include "train/task.h"
#include "train/train_data.h"

namespace caslayout::train {

// Time and volume of the collectives since construction (or reset_stats).
struct CommStats {
  int64_t grad_bytes = 0;    // floats reduced by sum_buckets, in bytes (this rank's buffer)
  int64_t grad_calls = 0;    // sum_buckets calls (one per step)
  int64_t buckets = 0;       // MPI_Iallreduce calls they made
  double grad_seconds = 0;   // wall time inside sum_buckets
  double small_seconds = 0;  // wall time of the small collectives (loss counts, stop flag, checks)
};

class Communicator {
 public:
  // The group of this process: MPI_COMM_WORLD after init_world() ran in an
  // MPI-launched process, otherwise a group of one (tests, single-machine runs).
  static Communicator& current();
  // Called once by `caslayout train` before anything else: initialises MPI
  // (MPI_THREAD_FUNNELED: OpenMP workers never call MPI) when this build has MPI
  // and the process was started by mpirun / srun (launcher_world_size() > 0),
  // and finalises it at exit. InputError when a launcher started several ranks
  // of a build without MPI (they would all train into the same directory).
  static Communicator& init_world();
  // World size the launcher announced in the environment (Open MPI, PMI, PMIx,
  // Slurm), 0 when none did.
  static int launcher_world_size();
  static bool built_with_mpi();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  // "MPI (Open MPI v4.1.4), 2 ranks" or "1 process (built without MPI)".
  std::string description() const;

  // In-place element-wise reductions over the ranks; every rank receives the
  // same values. No-ops on a group of one.
  void sum(double* v, size_t n);
  void max(double* v, size_t n);
  // Sum of the flat float buffer v[0, n): one MPI_Iallreduce per bucket of at
  // most bucket_bytes, all waited for before returning.
  void sum_buckets(float* v, size_t n);
  void barrier();
  // Ends every rank of the job with `code` (MPI_Abort); an error on one rank
  // must not leave the others blocked in a collective.
  [[noreturn]] void abort(int code);

  size_t bucket_bytes() const { return bucket_bytes_; }
  void set_bucket_bytes(size_t b);
  const CommStats& stats() const { return stats_; }
  void reset_stats() { stats_ = CommStats{}; }

  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

 private:
  Communicator() = default;
  bool mpi_ = false;
  int rank_ = 0, size_ = 1;
  size_t bucket_bytes_ = size_t{8} << 20;  // 8 MiB (2 Mi floats) per Iallreduce
  CommStats stats_;
};

// Rows [lo, hi) of a global batch of `batch` rows, balanced over the ranks
// (the first batch % size ranks get one row more).
struct ShardRange {
  int lo = 0, hi = 0, batch = 0;
  int rows() const { return hi - lo; }
  bool whole() const { return lo == 0 && hi == batch; }
};
ShardRange shard_range(int batch, int rank, int size);

// Rows [lo, hi) of a batch: every per-room array of the NodeBatch, the rooms,
// graphs, graph slots, ids and uids.
TrainBatch slice_batch(const TrainBatch& b, int lo, int hi);

// A RandomSource that hands rows [lo, hi) of the draws a batch of `batch` rows
// would take from `base`: each fill_normal(n) of the shard (n = rows · m) draws
// batch · m values and keeps rows lo..hi; a run of `rows` uniform_index(k) calls
// (one per row, as the training objective draws t) draws `batch` values and
// keeps lo..hi. Valid for draws that are per-row and row-major, which is what
// the stage objective (make_stage_targets) makes.
class RowShardRandom final : public diffusion::RandomSource {
 public:
  RowShardRandom(diffusion::RandomSource& base, ShardRange shard);
  void fill_normal(double* out, size_t n) override;
  void fill_normal(float* out, size_t n) override;
  uint64_t uniform_index(uint64_t n) override;

 private:
  template <typename T>
  void fill(T* out, size_t n);
  diffusion::RandomSource& base_;
  ShardRange shard_;
  std::vector<uint64_t> index_run_;  // the batch's draws of the current uniform_index run
  size_t index_pos_ = 0;             // how many of the shard's rows the run has served
  uint64_t index_n_ = 0;
};

// The global loss of a step from the ranks' shares. Use: local = contribution(lt, shard);
// comm.sum(local); then finish_loss(lt, shard, summed).
struct ShardLoss {
  double loss = 0;
  std::vector<std::pair<std::string, double>> terms, metrics;  // as the one-process run logs them
  bool by_counts = false;        // the task gave term counts (exact); else weighted by rows
  std::vector<double> weights;   // by_counts: per term coef_k · c_k / C_k; else {rows / batch}
};
// What this rank adds to the allreduce: by counts [c_k..., c_k·term_k..., metrics...],
// else [rows/B · total, rows/B · term_k..., metrics...]; metrics marked additive are
// added as they are, the others weighted by rows/B. InternalError when the task's
// term_coefs do not reproduce its total.
std::vector<double> loss_contribution(const LossTerms& lt, const ShardRange& shard);
ShardLoss finish_loss(const LossTerms& lt, const ShardRange& shard, const std::vector<double>& summed);
// The Var whose backward gives this rank's share of the global gradient
// (Σ_k weights_k · term_k, or weights_0 · total); undefined when it reaches no parameter.
Var shard_objective(const LossTerms& lt, const ShardLoss& s);

// The dropout / posterior-sample generator of a shard: the one-process generator
// for the shard starting at row 0, an independent split of it for the others
// (deterministic in (seed, step, lo); the masks are not the one-process masks).
Rng shard_rng(uint64_t seed, const ShardRange& shard);

// A 52-bit hash of a float buffer (exact in a double), to check that replicas agree.
double buffer_hash(const float* v, size_t n);

}  // namespace caslayout::train
