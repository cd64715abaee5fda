// `caslayout vae fit | eval`: the relation VAE on its own. `fit` is a small,
// time-boxed loop for measuring reconstruction (the full recipe, with EMA,
// resume and co-training, is `caslayout train`); `eval` reports per-category
// edge-subcategory accuracy of a checkpoint (its own or a trainer's vae/cotrain
// model.ckpt) on a split.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "cli/json_out.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "data/augment.h"
#include "data/batch.h"
#include "data/data_config.h"
#include "data/room_loader.h"
#include "nn/adamw.h"
#include "nn/lr_schedule.h"
#include "nn/param_buffer.h"
#include "relation/extract.h"
#include "relation/vae_eval.h"
#include "relation/vae_loss.h"
#include "relation/vae_model.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;
using namespace caslayout::relation;

// Rooms of one split with their sparse graphs, fitted to the slots: rooms with
// more building elements than m_max are reduced (data::reduce_elements, as the
// stage networks' batches), rooms with more furniture than max_furniture or more
// graph nodes than n_max are dropped; both are counted and reported.
struct GraphSet {
  std::vector<data::Room> rooms;
  std::vector<RelationGraph> graphs;
  int reduced = 0, dropped = 0;
  std::vector<VaeRoom> view() const {
    std::vector<VaeRoom> v;
    for (size_t k = 0; k < rooms.size(); ++k) v.push_back({&rooms[k], &graphs[k], {}});
    return v;
  }
};

GraphSet load_graphs(const std::string& path, const std::string& room_type, const std::string& split,
                     const RelationExtractor& ex, int max_furniture, int m_max, int n_max) {
  data::LoadOptions lo;
  lo.room_type = room_type;
  lo.split = split;
  data::LoadReport rep;
  std::vector<data::Room> rooms = data::load_rooms(path, lo, &rep);
  for (const auto& s : rep.skipped) std::cerr << "warning: skipped " << s.source << ": " << s.reason << "\n";
  if (rooms.empty())
    throw InputError(SourceLoc{path, 0, 0, "--split"}, "expected " + room_type + " rooms of split " + split +
                                                           ", found none");
  GraphSet gs;
  for (auto& r : rooms) {
    if (int(r.objects.size()) > max_furniture) {
      gs.dropped++;
      continue;
    }
    if (int(r.elements.size()) > m_max) data::reduce_elements(r, m_max), gs.reduced++;
    RelationGraph g = ex.extract(r, GraphKind::Sparse);
    if (int(g.nodes.size()) > n_max) {
      gs.dropped++;
      continue;
    }
    gs.rooms.push_back(std::move(r));
    gs.graphs.push_back(std::move(g));
  }
  std::cerr << "vae: " << split << ": " << gs.rooms.size() << " rooms (" << gs.reduced
            << " with building elements merged down to " << m_max << ", " << gs.dropped
            << " dropped for more than " << max_furniture << " furniture or " << n_max << " nodes)\n";
  if (gs.rooms.empty())
    throw InputError(SourceLoc{path, 0, 0, "--split"}, "no " + split + " room fits the slots");
  return gs;
}

std::string pct(double x) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << 100.0 * x << "%";
  return os.str();
}

void print_accuracy(const VaeAccuracy& acc, std::ostream& os) {
  os << std::left << std::setw(16) << "category" << std::right << std::setw(9) << "pairs" << std::setw(11)
     << "pair acc" << std::setw(8) << "edges" << std::setw(11) << "edge acc" << std::setw(13) << "false edges"
     << "\n";
  for (Category c : all_categories()) {
    const size_t i = size_t(c);
    os << std::left << std::setw(16) << category_name(c) << std::right << std::setw(9) << acc.total[i]
       << std::setw(11) << pct(acc.accuracy(c)) << std::setw(8) << acc.edge_total[i] << std::setw(11)
       << pct(acc.edge_accuracy(c)) << std::setw(13) << acc.false_edges[i] << "\n";
  }
  int64_t pairs = 0, edges = 0, fe = 0;
  for (size_t i = 0; i < size_t(kNumCategories); ++i) pairs += acc.total[i], edges += acc.edge_total[i], fe += acc.false_edges[i];
  os << std::left << std::setw(16) << "all" << std::right << std::setw(9) << pairs << std::setw(11)
     << pct(acc.overall()) << std::setw(8) << edges << std::setw(11) << pct(acc.edge_overall()) << std::setw(13)
     << fe << "\n";
  os << "graphs reconstructed exactly: " << acc.graphs_exact << " / " << acc.graphs << " ("
     << pct(acc.graphs ? double(acc.graphs_exact) / double(acc.graphs) : 0.0) << ")\n";
}

struct FitFlags {
  std::string src, out, room_type = "bedroom", split = "train", eval_split = "val", rel_config;
  int steps = 3000, batch = 32, d_model = 128, heads = 4, enc_blocks = 4, dec_blocks = 4, seed = 1, threads = 0;
  int n_max = 0, log_every = 25, eval_every = 500, ffn_hidden = 0, head_hidden = 0, slot_code_dim = 32;
  double lr = 1e-3, weight_decay = 0.02, max_minutes = 0, kl_weight = 1e-3, none_weight = 1.0, dropout = 0.0;
  bool no_rotate = false, edge_mlp = false;
  int bilinear_rank = 0;
  std::string slot_code = "geometric";
};

void add_fit_flags(ArgParser& p, FitFlags& f) {
  p.positional("DATA", &f.src, "rooms: an ATISS tree (e.g. ssr3dfront/bedroom) or canonical room JSON");
  p.option("--out", &f.out, "FILE", "checkpoint to write (atomically) at the end");
  p.option("--room-type", &f.room_type, "TYPE", "bedroom, livingroom or diningroom");
  p.option("--split", &f.split, "SPLIT", "training split");
  p.option("--eval-split", &f.eval_split, "SPLIT", "split evaluated every --eval-every steps and at the end");
  p.option("--relations", &f.rel_config, "FILE", "relation config (default: configs/relations/<type>.json)");
  p.option("--steps", &f.steps, "N", "optimizer steps (the cosine schedule spans them)");
  p.option("--max-minutes", &f.max_minutes, "M", "stop earlier after M minutes of training (0 = no limit)");
  p.option("--batch", &f.batch, "B", "rooms per step");
  p.option("--lr", &f.lr, "LR", "peak learning rate (AdamW, cosine to 5% after 100 warm-up steps)");
  p.option("--weight-decay", &f.weight_decay, "W", "AdamW weight decay");
  p.option("--d-model", &f.d_model, "D", "width (paper: 512)");
  p.option("--heads", &f.heads, "H", "attention heads (paper: 8)");
  p.option("--enc-blocks", &f.enc_blocks, "K", "in-out blocks of the encoder");
  p.option("--dec-blocks", &f.dec_blocks, "K", "self-attention blocks of the decoder");
  p.option("--ffn-hidden", &f.ffn_hidden, "W", "GEGLU hidden width (0 = 4 d)");
  p.option("--head-hidden", &f.head_hidden, "W", "hidden width of each per-category pair MLP (0 = d)");
  p.option("--slot-code-dim", &f.slot_code_dim, "P", "width of the slot code");
  p.option("--n-max", &f.n_max, "N", "slots (slot-code period); 0 = max furniture + m_max of the data config");
  p.option("--dropout", &f.dropout, "P", "dropout on every residual sub-layer (training only)");
  p.option("--kl-weight", &f.kl_weight, "W", "weight of the KL term");
  p.option("--none-weight", &f.none_weight, "W", "class weight of None in the relation cross-entropy");
  p.flag("--edge-mlp", &f.edge_mlp, "embed each edge token with a small MLP before the in-out attentions");
  p.option("--pair-bilinear-rank", &f.bilinear_rank, "R", "rank of the bilinear term of the pair heads (0 = off)");
  p.option("--slot-code", &f.slot_code, "KIND", "slot-code frequencies: geometric (the stage networks') or harmonic");
  p.flag("--no-rotate", &f.no_rotate, "do not turn rooms by random quarter turns (element OBBs turn, relations do not)");
  p.option("--seed", &f.seed, "S", "seed of initialisation, data order and draws");
  p.option("--threads", &f.threads, "T", "worker threads (0 = the default)");
  p.option("--log-every", &f.log_every, "N", "progress line every N steps");
  p.option("--eval-every", &f.eval_every, "N", "evaluate every N steps (0 = only at the end)");
  p.epilog("Example:\n  caslayout vae fit data/bedroom --steps 2000 --max-minutes 10 --out vae_bedroom.ckpt");
}

void check_fit_flags(FitFlags& f) {
  if (f.out.empty()) throw UsageError("caslayout vae fit: --out FILE is required");
  if (f.steps <= 0 || f.batch <= 0 || f.log_every <= 0 || f.eval_every < 0 || !(f.lr > 0) || f.max_minutes < 0)
    throw UsageError("caslayout vae fit: --steps, --batch, --log-every and --lr must be positive, "
                     "--eval-every and --max-minutes at least 0");
  if (f.threads > 0) set_num_threads(f.threads);
  f.room_type = data::canonical_room_type(f.room_type);
}

VaeConfig fit_vae_config(const FitFlags& f, const data::Vocab& vocab, int n_max) {
  VaeConfig cfg;
  cfg.vocab_size = vocab.num_node_types();
  cfg.n_max = n_max;
  cfg.d_model = f.d_model;
  cfg.heads = f.heads;
  cfg.enc_blocks = f.enc_blocks;
  cfg.dec_blocks = f.dec_blocks;
  cfg.ffn_hidden = f.ffn_hidden;
  cfg.head_hidden = f.head_hidden;
  cfg.slot_code_dim = f.slot_code_dim;
  cfg.kl_weight = f.kl_weight;
  cfg.dropout = f.dropout;
  cfg.none_weight = f.none_weight;
  cfg.edge_mlp = f.edge_mlp;
  cfg.slot_code = f.slot_code;
  cfg.pair_bilinear_rank = f.bilinear_rank;
  validate(cfg, "vae fit flags");
  return cfg;
}

// AdamW on a cosine schedule to 5% after (at most) 100 warm-up steps.
nn::LrSchedule fit_schedule(const FitFlags& f) {
  nn::LrSchedule sched;
  sched.shape = nn::LrShape::Cosine;
  sched.base_lr = f.lr;
  sched.warmup_steps = std::min<int64_t>(100, f.steps / 10);
  sched.total_steps = f.steps;
  sched.min_lr = 0.05 * f.lr;
  sched.validate();
  return sched;
}

// The rooms of one step, each turned by a random quarter turn unless --no-rotate, as a VAE batch.
VaeBatch fit_batch(const std::vector<size_t>& ids, const GraphSet& train, bool no_rotate, const VaeBatchSpec& train_spec,
                   Rng& rng) {
  std::vector<data::Room> turned;
  turned.reserve(ids.size());
  std::vector<VaeRoom> in;
  for (size_t id : ids) {
    const int k = no_rotate ? 0 : int(rng.randint(4));
    turned.push_back(k ? data::rotate_room(train.rooms[id], k) : train.rooms[id]);
  }
  for (size_t j = 0; j < ids.size(); ++j) in.push_back({&turned[j], &train.graphs[ids[j]], {}});
  return make_vae_batch(in, train_spec, &rng);
}

VaeCheckpoint fit_checkpoint(const FitFlags& f, const VaeConfig& cfg, const data::Normalizer& norm, int max_furniture,
                             int m_max, size_t rooms, int step, double train_s, double ce_avg, double kl_avg,
                             const nlohmann::json& evals) {
  VaeCheckpoint meta;
  meta.config = cfg;
  meta.room_type = f.room_type;
  meta.normalizer = norm;
  meta.max_furniture = max_furniture;
  meta.m_max = m_max;
  meta.info = {{"data", f.src},
               {"split", f.split},
               {"rooms", rooms},
               {"steps", step},
               {"batch", f.batch},
               {"lr", f.lr},
               {"weight_decay", f.weight_decay},
               {"rotate", !f.no_rotate},
               {"seed", f.seed},
               {"threads", num_threads()},
               {"train_seconds", train_s},
               {"loss_rel_ce_ema", ce_avg},
               {"loss_kl_ema", kl_avg},
               {"evaluations", evals}};
  return meta;
}

// How far the loop got: the steps run and the running means of the two losses.
struct FitProgress {
  int step = 0;
  double ce_avg = 0, kl_avg = 0;
};

// The optimisation loop: full batches in seeded epoch order until --steps or
// --max-minutes, a progress line every --log-every steps, `evaluate` every --eval-every.
FitProgress fit_steps(const FitFlags& f, RelationVae& vae, nn::ParamBuffer& params, nn::AdamW& opt,
                      const nn::LrSchedule& sched, const GraphSet& train, const VaeBatchSpec& train_spec, Rng& rng,
                      const std::function<void(int)>& evaluate, const Stopwatch& clock) {
  FitProgress fp;
  double& ce_avg = fp.ce_avg;
  double& kl_avg = fp.kl_avg;
  int& step = fp.step;
  int epoch = 0;
  std::vector<std::vector<size_t>> order;
  size_t next = 0;
  while (step < f.steps && (f.max_minutes <= 0 || clock.seconds() < 60 * f.max_minutes)) {
    if (next == order.size()) {
      order = data::epoch_batches(train.rooms.size(), f.batch, uint64_t(f.seed), uint64_t(epoch++));
      if (order.size() > 1 && order.back().size() < size_t(f.batch)) order.pop_back();  // full batches only
      next = 0;
    }
    const auto& ids = order[next++];
    const VaeBatch vb = fit_batch(ids, train, f.no_rotate, train_spec, rng);
    params.zero_grad();
    VaeLossTerms t = vae_loss(vae, vb, rng, true);
    t.total.backward();
    const double gnorm = params.clip_grad_norm(10.0);
    if (!std::isfinite(gnorm) || !std::isfinite(t.total.value()[0]))
      throw InternalError("vae fit: non-finite loss or gradient at step " + std::to_string(step));
    opt.step(sched.lr(step));
    ++step;
    const double a = step == 1 ? 1.0 : 0.05;
    ce_avg += a * (t.rel_ce.value()[0] - ce_avg);
    kl_avg += a * (t.kl.value()[0] - kl_avg);
    if (step % f.log_every == 0 || step == f.steps) {
      const double s = clock.seconds();
      std::cerr << "vae: step " << step << "/" << f.steps << "  loss_rel_ce " << std::setprecision(4) << ce_avg
                << "  loss_kl " << kl_avg << "  lr " << sched.lr(step - 1) << "  " << std::setprecision(3)
                << step / s << " it/s  " << std::fixed << std::setprecision(0) << s << " s" << std::defaultfloat
                << "\n";
    }
    if (f.eval_every > 0 && step % f.eval_every == 0 && step < f.steps) evaluate(step);
  }
  return fp;
}

int run_fit(const std::vector<std::string>& args) {
  ArgParser p("vae fit", "Train the relation VAE alone on the sparse graphs of a split (a small, time-boxed loop).");
  FitFlags f;
  add_fit_flags(p, f);
  if (!p.parse(args)) return 0;
  check_fit_flags(f);
  const data::DataConfig& dc = data::builtin_data_config(f.room_type);
  const data::Vocab& vocab = data::builtin_vocab(f.room_type);
  const RelationExtractor ex(resolve_relation_config(f.room_type, f.rel_config, config_search_dirs()));

  // Slots as the stage networks: m_max from the data config or its percentile of the training rooms.
  data::LoadOptions lo;
  lo.room_type = f.room_type;
  lo.split = f.split;
  const std::vector<data::Room> raw_train = data::load_rooms(f.src, lo);
  int m_max = dc.max_elements > 0 ? dc.max_elements : data::derive_m_max(raw_train, dc.max_elements_percentile);
  const int n_max = f.n_max > 0 ? f.n_max : dc.max_furniture + m_max;
  m_max = std::min(m_max, n_max);
  const data::Normalizer norm = data::fit_normalizer(raw_train, f.room_type + " " + f.split);
  const GraphSet train = load_graphs(f.src, f.room_type, f.split, ex, dc.max_furniture, m_max, n_max);
  const GraphSet held = load_graphs(f.src, f.room_type, f.eval_split, ex, dc.max_furniture, m_max, n_max);

  const VaeConfig cfg = fit_vae_config(f, vocab, n_max);
  Rng rng(static_cast<uint64_t>(f.seed));
  RelationVae vae(cfg, rng);
  VaeBatchSpec spec = vae_batch_spec(cfg, vocab, norm.elements);
  spec.random_slots = true;
  // Few distinct shapes (full batches, N rounded up to a multiple of 4), so the
  // tensor pool soon reuses its blocks instead of touching fresh pages every
  // step (docs/design/performance.md §1); padding every batch to n_max would waste half the work.
  VaeBatchSpec train_spec = spec;
  train_spec.pad_multiple = 4;

  nn::ParamBuffer params(vae.named_parameters());
  nn::AdamWConfig oc;
  oc.lr = f.lr;
  oc.weight_decay = f.weight_decay;
  nn::AdamW opt(params, oc);
  const nn::LrSchedule sched = fit_schedule(f);
  std::cerr << "vae: " << vae.num_parameters() << " parameters (d " << f.d_model << ", " << f.heads << " heads, "
            << f.enc_blocks << " in-out + " << f.dec_blocks << " decoder blocks), n_max " << n_max << ", batch "
            << f.batch << ", " << num_threads() << " threads\n";

  nlohmann::json evals = nlohmann::json::array();
  auto evaluate = [&](int step) {
    vae.eval();
    const VaeAccuracy acc = evaluate_vae(vae, held.view(), spec, VaeEvalOptions{64, true, 1});
    vae.train();
    std::cerr << "vae: step " << step << ": " << f.eval_split << " pair accuracy " << pct(acc.overall())
              << ", edge accuracy " << pct(acc.edge_overall()) << "\n";
    evals.push_back({{"step", step}, {"accuracy", accuracy_to_json(acc)}});
    return acc;
  };

  const Stopwatch clock;
  const FitProgress fp = fit_steps(f, vae, params, opt, sched, train, train_spec, rng, evaluate, clock);
  const int step = fp.step;
  const double ce_avg = fp.ce_avg, kl_avg = fp.kl_avg;
  const double train_s = clock.seconds();
  const VaeAccuracy acc = evaluate(step);
  print_accuracy(acc, std::cout);

  const VaeCheckpoint meta = fit_checkpoint(f, cfg, norm, dc.max_furniture, m_max, train.rooms.size(), step, train_s,
                                            ce_avg, kl_avg, evals);
  save_vae_checkpoint(f.out, vae, meta);
  std::cout << "trained " << step << " steps in " << std::fixed << std::setprecision(0) << train_s << " s -> "
            << f.out << "\n";
  return 0;
}

int run_eval(const std::vector<std::string>& args) {
  ArgParser p("vae eval", "Per-category edge-subcategory accuracy of a relation VAE on the sparse graphs of a split.");
  std::string ckpt, src, split = "test", json_out, rel_config;
  int batch = 64, seed = 1, threads = 0, show_errors = 0;
  bool positions = false;
  p.positional("DATA", &src, "rooms: an ATISS tree or canonical room JSON");
  p.option("--checkpoint", &ckpt, "FILE", "from `vae fit`, or a trainer model.ckpt of the vae / cotrain task");
  p.option("--split", &split, "SPLIT", "split to reconstruct");
  p.option("--relations", &rel_config, "FILE", "relation config (default: configs/relations/<type>.json)");
  p.option("--batch", &batch, "B", "rooms per batch");
  p.option("--seed", &seed, "S", "seed of the slot-id draws");
  p.flag("--positions", &positions, "use slot ids 0..n-1 instead of random draws from [0, n_max)");
  p.option("--json", &json_out, "FILE", "also write the figures as JSON (atomically)");
  p.option("--errors", &show_errors, "N", "list the first N mispredicted pairs");
  p.option("--threads", &threads, "T", "worker threads (0 = the default)");
  p.epilog(
      "pair acc counts every valid ordered pair (None targets included); edge acc only the pairs\n"
      "that carry a relation; false edges are None pairs predicted as a relation.\n"
      "Example:\n  caslayout vae eval data/bedroom --checkpoint vae_bedroom.ckpt --split test");
  if (!p.parse(args)) return 0;
  if (ckpt.empty()) throw UsageError("caslayout vae eval: --checkpoint FILE is required");
  if (batch <= 0 || show_errors < 0)
    throw UsageError("caslayout vae eval: --batch must be positive and --errors at least 0");
  if (threads > 0) set_num_threads(threads);
  VaeCheckpoint meta;
  const std::unique_ptr<RelationVae> vae = load_vae_checkpoint(ckpt, &meta);
  const data::Vocab& vocab = data::builtin_vocab(meta.room_type);
  if (vocab.num_node_types() != meta.config.vocab_size)
    throw InputError(SourceLoc{ckpt, 0, 0, "vocab_size"},
                     "expected the " + meta.room_type + " vocabulary's " + std::to_string(vocab.num_node_types()) +
                         " node types, found " + std::to_string(meta.config.vocab_size));
  const RelationExtractor ex(resolve_relation_config(meta.room_type, rel_config, config_search_dirs()));
  const GraphSet gs =
      load_graphs(src, meta.room_type, split, ex, meta.max_furniture, meta.m_max, meta.config.n_max);
  const VaeBatchSpec spec = vae_batch_spec(meta.config, vocab, meta.normalizer.elements);
  const Stopwatch clock;
  std::vector<VaePairError> errors;
  const VaeAccuracy acc = evaluate_vae(*vae, gs.view(), spec, VaeEvalOptions{batch, !positions, uint64_t(seed)},
                                       &errors, size_t(show_errors));
  std::cout << "relation VAE " << ckpt << " on " << gs.rooms.size() << " " << meta.room_type << " " << split
            << " rooms (" << std::fixed << std::setprecision(2) << clock.seconds() << " s)\n"
            << std::defaultfloat;
  print_accuracy(acc, std::cout);
  auto value = [](Category c, int v) { return v == 0 ? std::string("none") : std::string(value_name(c, v)); };
  for (const VaePairError& e : errors) {
    const RelationGraph& g = gs.graphs[e.room];
    std::cout << "error: " << g.room_uid << ": " << g.nodes[size_t(e.subj)].id << " -> "
              << g.nodes[size_t(e.ref)].id << " " << category_name(e.cat) << ": expected " << value(e.cat, e.target)
              << ", predicted " << value(e.cat, e.predicted) << "\n";
  }
  if (!json_out.empty()) {
    nlohmann::json j = accuracy_to_json(acc);
    j["checkpoint"] = ckpt;
    j["data"] = src;
    j["split"] = split;
    j["rooms"] = gs.rooms.size();
    j["rooms_dropped"] = gs.dropped;
    j["rooms_reduced"] = gs.reduced;
    write_json_atomic(json_out, j);
  }
  return 0;
}

}  // namespace

CL_COMMAND("vae fit", "train the relation VAE alone on one split (small time-boxed loop)", run_fit);
CL_COMMAND("vae eval", "per-category edge-subcategory accuracy of a relation VAE on a split", run_eval);

}  // namespace caslayout::cli
