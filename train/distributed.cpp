#include "train/distributed.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/timer.h"

#ifdef CASLAYOUT_WITH_MPI
#include <mpi.h>
#endif

namespace caslayout::train {

// ---- Communicator ------------------------------------------------------------------

namespace {

int env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return 0;
  char* end = nullptr;
  long n = std::strtol(v, &end, 10);
  return end && *end == '\0' && n > 0 && n < (1 << 24) ? static_cast<int>(n) : 0;
}

#ifdef CASLAYOUT_WITH_MPI
void finalize_mpi() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}

void check_mpi(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char msg[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, msg, &len);
  // The default handler (MPI_ERRORS_ARE_FATAL) aborts first; this is for others.
  CL_CHECK(false, what, ": ", std::string(msg, static_cast<size_t>(len)));
}
#endif

}  // namespace

Communicator& Communicator::current() {
  static Communicator c;
  return c;
}

bool Communicator::built_with_mpi() {
#ifdef CASLAYOUT_WITH_MPI
  return true;
#else
  return false;
#endif
}

int Communicator::launcher_world_size() {
  // Open MPI's mpirun, MPICH/Hydra and srun --mpi=pmi2 (PMI), PMIx launchers
  // (srun --mpi=pmix: the rank only). Slurm's own SLURM_NTASKS is not a sign: a
  // batch script sees it outside any job step.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (int n = env_int(v)) return n;
  if (std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) return 1;
  return 0;
}

Communicator& Communicator::init_world() {
  Communicator& c = current();
  if (c.mpi_) return c;
  const int announced = launcher_world_size();
#ifdef CASLAYOUT_WITH_MPI
  if (announced == 0) return c;  // a plain process: no MPI at all
  int provided = 0;
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) {
    check_mpi(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    std::atexit(finalize_mpi);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  c.mpi_ = true;
#else
  if (announced > 1)
    throw InputError(SourceLoc{"", 0, 0, "mpirun"},
                     detail::cat("started as one of ", announced,
                                 " ranks, but this caslayout was built without MPI (CASLAYOUT_MPI=OFF or no MPI "
                                 "found): every rank would train alone into the same directory; rebuild with "
                                 "libopenmpi-dev installed (docs/distributed.md)"));
#endif
  return c;
}

std::string Communicator::description() const {
  if (!mpi_) return built_with_mpi() ? "1 process (not started by an MPI launcher)" : "1 process (built without MPI)";
  std::string lib = "MPI";
#ifdef CASLAYOUT_WITH_MPI
  char ver[MPI_MAX_LIBRARY_VERSION_STRING];
  int len = 0;
  MPI_Get_library_version(ver, &len);
  std::string v(ver, static_cast<size_t>(len));
  lib = "MPI (" + v.substr(0, v.find_first_of(",\n")) + ")";
#endif
  return lib + ", " + std::to_string(size_) + (size_ == 1 ? " rank" : " ranks");
}

void Communicator::set_bucket_bytes(size_t b) {
  CL_CHECK(b >= sizeof(float), "bucket of ", b, " bytes");
  bucket_bytes_ = b;
}

void Communicator::sum(double* v, size_t n) {
  if (size_ == 1 || n == 0) return;
#ifdef CASLAYOUT_WITH_MPI
  Stopwatch sw;
  check_mpi(MPI_Allreduce(MPI_IN_PLACE, v, static_cast<int>(n), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
  stats_.small_seconds += sw.seconds();
#endif
}

void Communicator::max(double* v, size_t n) {
  if (size_ == 1 || n == 0) return;
#ifdef CASLAYOUT_WITH_MPI
  Stopwatch sw;
  check_mpi(MPI_Allreduce(MPI_IN_PLACE, v, static_cast<int>(n), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  stats_.small_seconds += sw.seconds();
#endif
}

void Communicator::sum_buckets(float* v, size_t n) {
  if (size_ == 1 || n == 0) return;
#ifdef CASLAYOUT_WITH_MPI
  Stopwatch sw;
  const size_t per = std::max<size_t>(1, bucket_bytes_ / sizeof(float));
  std::vector<MPI_Request> req;
  req.reserve(n / per + 1);
  for (size_t at = 0; at < n; at += per) {
    const int len = static_cast<int>(std::min(per, n - at));
    req.emplace_back();
    check_mpi(MPI_Iallreduce(MPI_IN_PLACE, v + at, len, MPI_FLOAT, MPI_SUM, MPI_COMM_WORLD, &req.back()),
              "MPI_Iallreduce");
  }
  check_mpi(MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  stats_.grad_seconds += sw.seconds();
  stats_.grad_bytes += static_cast<int64_t>(n * sizeof(float));
  stats_.grad_calls += 1;
  stats_.buckets += static_cast<int64_t>(req.size());
#endif
}

void Communicator::barrier() {
  if (size_ == 1) return;
#ifdef CASLAYOUT_WITH_MPI
  Stopwatch sw;
  check_mpi(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
  stats_.small_seconds += sw.seconds();
#endif
}

void Communicator::abort(int code) {
  std::cerr.flush();
#ifdef CASLAYOUT_WITH_MPI
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::_Exit(code);
}

// ---- shards ------------------------------------------------------------------------

ShardRange shard_range(int batch, int rank, int size) {
  CL_CHECK(size >= 1 && rank >= 0 && rank < size && batch >= 1, "shard of rank ", rank, " / ", size);
  const int base = batch / size, extra = batch % size;
  ShardRange s;
  s.batch = batch;
  s.lo = rank * base + std::min(rank, extra);
  s.hi = s.lo + base + (rank < extra ? 1 : 0);
  return s;
}

namespace {

// Rows [lo, hi) of a (B, ...) array stored flat.
template <typename T>
std::vector<T> rows(const std::vector<T>& a, int B, int lo, int hi) {
  if (a.empty()) return a;
  CL_CHECK(a.size() % static_cast<size_t>(B) == 0, "array of ", a.size(), " values for ", B, " rooms");
  const size_t w = a.size() / static_cast<size_t>(B);
  return std::vector<T>(a.begin() + static_cast<std::ptrdiff_t>(lo * w), a.begin() + static_cast<std::ptrdiff_t>(hi * w));
}

template <typename T>
std::vector<T> items(const std::vector<T>& a, int lo, int hi) {
  if (a.empty()) return a;
  return std::vector<T>(a.begin() + lo, a.begin() + hi);
}

}  // namespace

TrainBatch slice_batch(const TrainBatch& b, int lo, int hi) {
  const data::NodeBatch& n = b.nodes;
  CL_CHECK(0 <= lo && lo < hi && hi <= n.B, "rows [", lo, ", ", hi, ") of a batch of ", n.B);
  if (lo == 0 && hi == n.B) return b;
  TrainBatch out;
  data::NodeBatch& o = out.nodes;
  o.B = hi - lo;
  o.N = n.N, o.V = n.V, o.M = n.M, o.feat_dim = n.feat_dim;
  o.type_onehot = rows(n.type_onehot, n.B, lo, hi);
  o.type_index = rows(n.type_index, n.B, lo, hi);
  o.size = rows(n.size, n.B, lo, hi);
  o.translation = rows(n.translation, n.B, lo, hi);
  o.rotation = rows(n.rotation, n.B, lo, hi);
  o.feat = rows(n.feat, n.B, lo, hi);
  o.slot_mask = rows(n.slot_mask, n.B, lo, hi);
  o.element_mask = rows(n.element_mask, n.B, lo, hi);
  o.furniture_mask = rows(n.furniture_mask, n.B, lo, hi);
  o.known_mask = rows(n.known_mask, n.B, lo, hi);
  o.floor_mask = rows(n.floor_mask, n.B, lo, hi);
  o.has_floor_plan = rows(n.has_floor_plan, n.B, lo, hi);
  o.rotation_k = rows(n.rotation_k, n.B, lo, hi);
  o.uids = items(n.uids, lo, hi);
  out.rooms = items(b.rooms, lo, hi);
  out.graphs = items(b.graphs, lo, hi);
  out.graph_slots = items(b.graph_slots, lo, hi);
  out.room_ids = items(b.room_ids, lo, hi);
  out.seed = b.seed;
  return out;
}

// ---- RowShardRandom ----------------------------------------------------------------

RowShardRandom::RowShardRandom(diffusion::RandomSource& base, ShardRange shard) : base_(base), shard_(shard) {
  CL_CHECK(shard.rows() > 0 && shard.hi <= shard.batch, "empty shard");
}

template <typename T>
void RowShardRandom::fill(T* out, size_t n) {
  CL_CHECK(index_pos_ == 0, "RowShardRandom: fill_normal inside a run of per-row uniform_index draws");
  const size_t r = static_cast<size_t>(shard_.rows());
  CL_CHECK(n % r == 0, "RowShardRandom: ", n, " normals are not per-row over ", r, " rows");
  const size_t m = n / r;
  std::vector<T> all(m * static_cast<size_t>(shard_.batch));
  base_.fill_normal(all.data(), all.size());
  std::copy(all.begin() + static_cast<std::ptrdiff_t>(m * shard_.lo),
            all.begin() + static_cast<std::ptrdiff_t>(m * shard_.hi), out);
}

void RowShardRandom::fill_normal(double* out, size_t n) { fill(out, n); }
void RowShardRandom::fill_normal(float* out, size_t n) { fill(out, n); }

uint64_t RowShardRandom::uniform_index(uint64_t n) {
  if (index_pos_ == 0) {
    index_run_.resize(static_cast<size_t>(shard_.batch));
    for (auto& v : index_run_) v = base_.uniform_index(n);
    index_n_ = n;
  }
  CL_CHECK(n == index_n_, "RowShardRandom: a run of per-row uniform_index draws changed its range");
  const uint64_t v = index_run_[static_cast<size_t>(shard_.lo) + index_pos_];
  if (++index_pos_ == static_cast<size_t>(shard_.rows())) index_pos_ = 0;
  return v;
}

// ---- the loss of a step ------------------------------------------------------------

namespace {

bool has_counts(const LossTerms& lt) {
  return !lt.terms.empty() && lt.term_counts.size() == lt.terms.size() && lt.term_coefs.size() == lt.terms.size();
}

bool additive(const LossTerms& lt, size_t m) { return m < lt.metric_additive.size() && lt.metric_additive[m]; }

}  // namespace

std::vector<double> loss_contribution(const LossTerms& lt, const ShardRange& shard) {
  const double share = static_cast<double>(shard.rows()) / shard.batch;
  const size_t K = lt.terms.size();
  std::vector<double> v;
  if (has_counts(lt)) {
    const double total = lt.total.value()[0];
    double rebuilt = 0;
    for (size_t k = 0; k < K; ++k) rebuilt += lt.term_coefs[k] * lt.terms[k].second.value()[0];
    CL_CHECK(!std::isfinite(total) || std::abs(rebuilt - total) <= 1e-4 * std::max(1.0, std::abs(total)),
             "the task's term_coefs give ", rebuilt, ", its total is ", total);
    for (size_t k = 0; k < K; ++k) v.push_back(lt.term_counts[k]);
    for (size_t k = 0; k < K; ++k) v.push_back(lt.term_counts[k] * lt.terms[k].second.value()[0]);
  } else {
    v.push_back(share * lt.total.value()[0]);
    for (size_t k = 0; k < K; ++k) v.push_back(share * lt.terms[k].second.value()[0]);
  }
  for (size_t m = 0; m < lt.metrics.size(); ++m) v.push_back(additive(lt, m) ? lt.metrics[m].second : share * lt.metrics[m].second);
  return v;
}

ShardLoss finish_loss(const LossTerms& lt, const ShardRange& shard, const std::vector<double>& summed) {
  const size_t K = lt.terms.size();
  ShardLoss s;
  s.by_counts = has_counts(lt);
  size_t at = 0;
  if (s.by_counts) {
    CL_CHECK(summed.size() == 2 * K + lt.metrics.size(), "reduced loss of ", summed.size(), " values");
    for (size_t k = 0; k < K; ++k) {
      const double C = summed[k];
      const double term = C > 0 ? summed[K + k] / C : 0.0;
      s.terms.emplace_back(lt.terms[k].first, term);
      s.loss += lt.term_coefs[k] * term;
      s.weights.push_back(C > 0 ? lt.term_coefs[k] * lt.term_counts[k] / C : 0.0);
    }
    at = 2 * K;
  } else {
    CL_CHECK(summed.size() == 1 + K + lt.metrics.size(), "reduced loss of ", summed.size(), " values");
    s.loss = summed[0];
    for (size_t k = 0; k < K; ++k) s.terms.emplace_back(lt.terms[k].first, summed[1 + k]);
    s.weights.push_back(static_cast<double>(shard.rows()) / shard.batch);
    at = 1 + K;
  }
  for (size_t m = 0; m < lt.metrics.size(); ++m) s.metrics.emplace_back(lt.metrics[m].first, summed[at + m]);
  return s;
}

Var shard_objective(const LossTerms& lt, const ShardLoss& s) {
  Var out;
  auto accumulate = [&](const Var& x, double w) {
    if (!x.requires_grad() || w == 0.0) return;
    Var t = w == 1.0 ? x : scale(x, static_cast<float>(w));
    out = out.defined() ? add(out, t) : t;
  };
  if (s.by_counts) {
    for (size_t k = 0; k < lt.terms.size(); ++k) accumulate(lt.terms[k].second, s.weights[k]);
  } else {
    accumulate(lt.total, s.weights[0]);
  }
  return out;
}

Rng shard_rng(uint64_t seed, const ShardRange& shard) {
  Rng r(seed);
  return shard.lo == 0 ? r : r.split(static_cast<uint64_t>(shard.lo));
}

double buffer_hash(const float* v, size_t n) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the bit patterns
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, v + i, sizeof bits);
    h = (h ^ bits) * 1099511628211ull;
  }
  return static_cast<double>(h >> 12);  // 52 bits: exact in a double
}

}  // namespace caslayout::train
