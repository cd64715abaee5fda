#include "relation/vae_eval.h"

#include <algorithm>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "core/train_checkpoint.h"
#include "data/json_cursor.h"

namespace caslayout::relation {

namespace {

constexpr const char* kFormat = "caslayout-relation-vae";

[[noreturn]] void meta_error(const std::string& path, const std::string& field, const std::string& what) {
  throw InputError(SourceLoc{path, 0, 0, field}, what);
}

}  // namespace

VaeAccuracy evaluate_vae(const RelationVae& vae, const std::vector<VaeRoom>& rooms, const VaeBatchSpec& spec,
                         const VaeEvalOptions& opt, std::vector<VaePairError>* errors, size_t max_errors) {
  CL_CHECK(opt.batch_size > 0, "evaluate_vae: batch size ", opt.batch_size);
  NoGradGuard no_grad;
  VaeBatchSpec s = spec;
  s.random_slots = opt.random_slots;
  Rng rng(opt.seed);
  VaeAccuracy acc;
  for (size_t begin = 0; begin < rooms.size(); begin += size_t(opt.batch_size)) {
    const size_t end = std::min(rooms.size(), begin + size_t(opt.batch_size));
    const std::vector<VaeRoom> part(rooms.begin() + long(begin), rooms.begin() + long(end));
    const VaeBatch vb = make_vae_batch(part, s, &rng);
    const VaeLogits logits = vae.decode(vae.encode(vb).mu, vb.nodes);
    acc.add(relation_accuracy(logits, vb));
    if (!errors) continue;
    const int64_t N = vb.N;
    for (int64_t b = 0; b < vb.B && errors->size() < max_errors; ++b)
      for (Category c : all_categories()) {
        const int K = num_values(c) + 1;
        const float* l = logits[size_t(c)].value().data();
        for (int64_t ij = 0; ij < N * N && errors->size() < max_errors; ++ij) {
          const int64_t r = b * N * N + ij;
          const int32_t t = vb.targets[size_t(c)][r];
          if (t == kIgnoreTarget) continue;
          const int pred = int(std::max_element(l + r * K, l + (r + 1) * K) - (l + r * K));
          if (pred != t) errors->push_back({begin + size_t(b), int(ij / N), int(ij % N), c, t, pred});
        }
      }
  }
  return acc;
}

nlohmann::json accuracy_to_json(const VaeAccuracy& acc) {
  nlohmann::json cats = nlohmann::json::object();
  for (Category c : all_categories()) {
    const size_t i = size_t(c);
    cats[category_name(c)] = {{"pair_accuracy", acc.accuracy(c)},
                              {"edge_accuracy", acc.edge_accuracy(c)},
                              {"pairs", acc.total[i]},
                              {"edges", acc.edge_total[i]},
                              {"edges_correct", acc.edge_correct[i]},
                              {"false_edges", acc.false_edges[i]}};
  }
  return {{"categories", cats},
          {"pair_accuracy", acc.overall()},
          {"edge_accuracy", acc.edge_overall()},
          {"graphs", acc.graphs},
          {"graphs_exact", acc.graphs_exact}};
}

void save_vae_checkpoint(const std::string& path, const RelationVae& vae, const VaeCheckpoint& meta) {
  CheckpointWriter w;
  w.meta()["format"] = kFormat;
  w.meta()["config"] = {{"vae", vae_config_to_json(vae.config())},
                        {"room_type", meta.room_type},
                        {"normalizer", data::normalizer_to_json(meta.normalizer)},
                        {"max_furniture", meta.max_furniture},
                        {"m_max", meta.m_max},
                        {"info", meta.info}};
  vae.save_state(w);
  w.write(path);
}

std::unique_ptr<RelationVae> load_vae_checkpoint(const std::string& path, VaeCheckpoint* out) {
  CheckpointReader r(path);
  const nlohmann::json& m = r.meta();
  VaeCheckpoint meta;
  std::string prefix;
  nlohmann::json data_block;
  if (m.value("format", "") == kFormat) {
    if (!m.contains("config") || !m["config"].is_object()) meta_error(path, "meta/config", "expected an object");
    const nlohmann::json& c = m["config"];
    for (const char* key : {"vae", "room_type", "normalizer", "max_furniture", "m_max"})
      if (!c.contains(key)) meta_error(path, std::string("meta/config/") + key, "expected this key, found none");
    meta.config = vae_config_from_json(c["vae"], path + " meta/config/vae");
    data_block = c;
    meta.info = c.value("info", nlohmann::json::object());
  } else if (m.contains("task_header") && m["task_header"].is_object()) {
    // A trainer checkpoint (train/trainer.h) of the "vae" or "cotrain" task.
    const nlohmann::json& th = m["task_header"];
    const nlohmann::json* vh = nullptr;
    if (th.value("task", "") == "vae") vh = &th;
    else if (th.value("task", "") == "cotrain" && th.contains("vae")) vh = &th["vae"];
    if (!vh || !vh->contains("vae_config"))
      meta_error(path, "meta/task_header", "expected the checkpoint of a vae or cotrain task, found task \"" +
                                               th.value("task", std::string("?")) + "\"");
    meta.config = vae_config_from_json((*vh)["vae_config"], path + " meta/task_header/vae_config");
    prefix = inference_weights_prefix(r) + "." + vh->value("network_prefix", std::string("vae"));
    if (!m.contains("data") || !m["data"].is_object()) meta_error(path, "meta/data", "expected the data block");
    const nlohmann::json& d = m["data"];
    if (!d.contains("normalizer") || !d.contains("slots") || !d.contains("vocab"))
      meta_error(path, "meta/data", "expected normalizer, slots and vocab");
    data_block = {{"room_type", d["vocab"].value("room_type", std::string())},
                  {"normalizer", d["normalizer"]},
                  {"max_furniture", d["slots"].value("max_furniture", 0)},
                  {"m_max", d["slots"].value("m_max", 0)}};
  } else {
    meta_error(path, "meta/format", std::string("expected a relation VAE checkpoint (format \"") + kFormat +
                                        "\" or a trainer checkpoint of the vae / cotrain task)");
  }
  if (!data_block["room_type"].is_string() || !data_block["max_furniture"].is_number_integer() ||
      !data_block["m_max"].is_number_integer())
    meta_error(path, "meta/config", "expected room_type (string), max_furniture and m_max (integers)");
  meta.room_type = data_block["room_type"].get<std::string>();
  meta.max_furniture = data_block["max_furniture"].get<int>();
  meta.m_max = data_block["m_max"].get<int>();
  meta.normalizer = data::normalizer_from_json(data::JsonCursor::parse(data_block["normalizer"].dump(), path));

  Rng init(0);  // every weight is overwritten by the load
  auto vae = std::make_unique<RelationVae>(meta.config, init);
  vae->load_state(r, prefix);
  vae->eval();
  if (out) *out = std::move(meta);
  return vae;
}

}  // namespace caslayout::relation
