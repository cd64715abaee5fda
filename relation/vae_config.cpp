#include "relation/vae_config.h"

#include "core/error.h"
#include "data/json_cursor.h"
#include "relation/relations.h"

namespace caslayout::relation {

int VaeConfig::edge_feat_dim() const { return 2 * slot_code_dim + kNumCategories + kNumSubcategories; }

void validate(const VaeConfig& c, const std::string& source) {
  auto fail = [&](const char* field, const std::string& what) {
    throw InputError(SourceLoc{source, 0, 0, field}, what);
  };
  auto positive = [&](const char* field, int v) {
    if (v <= 0) fail(field, "expected a positive integer, found " + std::to_string(v));
  };
  positive("vocab_size", c.vocab_size);
  positive("n_max", c.n_max);
  positive("d_model", c.d_model);
  positive("heads", c.heads);
  positive("enc_blocks", c.enc_blocks);
  positive("latent_dim", c.latent_dim);
  positive("slot_code_dim", c.slot_code_dim);
  if (c.dec_blocks < 0) fail("dec_blocks", "expected 0 or more blocks, found " + std::to_string(c.dec_blocks));
  if (c.ffn_hidden < 0) fail("ffn_hidden", "expected 0 (= 4 d_model) or a width, found " + std::to_string(c.ffn_hidden));
  if (c.head_hidden < 0)
    fail("head_hidden", "expected 0 (= d_model) or a width, found " + std::to_string(c.head_hidden));
  if (c.d_model % c.heads != 0)
    fail("heads", "expected a divisor of d_model " + std::to_string(c.d_model) + ", found " + std::to_string(c.heads));
  if (c.slot_code_dim % 2 != 0)
    fail("slot_code_dim", "expected an even width (cos and sin halves), found " + std::to_string(c.slot_code_dim));
  if (!(c.dropout >= 0 && c.dropout < 1))
    fail("dropout", "expected a probability in [0, 1), found " + std::to_string(c.dropout));
  if (!(c.kl_weight >= 0)) fail("kl_weight", "expected a weight >= 0, found " + std::to_string(c.kl_weight));
  if (!(c.none_weight > 0)) fail("none_weight", "expected a weight > 0, found " + std::to_string(c.none_weight));
  if (c.slot_code != "geometric" && c.slot_code != "harmonic")
    fail("slot_code", "expected \"geometric\" or \"harmonic\", found \"" + c.slot_code + "\"");
  if (c.pair_bilinear_rank < 0)
    fail("pair_bilinear_rank", "expected 0 (off) or a rank, found " + std::to_string(c.pair_bilinear_rank));
}

nlohmann::json vae_config_to_json(const VaeConfig& c) {
  return {{"vocab_size", c.vocab_size},       {"n_max", c.n_max},
          {"d_model", c.d_model},             {"heads", c.heads},
          {"enc_blocks", c.enc_blocks},       {"dec_blocks", c.dec_blocks},
          {"ffn_hidden", c.ffn_hidden},       {"head_hidden", c.head_hidden},
          {"latent_dim", c.latent_dim},       {"slot_code_dim", c.slot_code_dim},
          {"use_slot_code", c.use_slot_code}, {"compact_edges", c.compact_edges},
          {"dropout", c.dropout},             {"kl_weight", c.kl_weight},
          {"none_weight", c.none_weight},     {"pair_bilinear_rank", c.pair_bilinear_rank},
          {"edge_mlp", c.edge_mlp},           {"slot_code", c.slot_code}};
}

VaeConfig vae_config_from_json(const nlohmann::json& j, const std::string& source) {
  const auto cur = data::JsonCursor::parse(j.dump(), source);
  if (!cur.is_object()) cur.fail("expected a JSON object with the relation VAE settings");
  cur.reject_unknown_keys({"vocab_size", "n_max", "d_model", "heads", "enc_blocks", "dec_blocks", "ffn_hidden",
                           "head_hidden", "latent_dim", "slot_code_dim", "use_slot_code", "compact_edges", "dropout", "kl_weight",
                           "none_weight", "pair_bilinear_rank", "edge_mlp", "slot_code"});
  VaeConfig c;
  auto get_int = [&](const char* key, int* out) {
    if (cur.has(key)) *out = static_cast<int>(cur.at(key).as_int());
  };
  get_int("vocab_size", &c.vocab_size);
  get_int("n_max", &c.n_max);
  get_int("d_model", &c.d_model);
  get_int("heads", &c.heads);
  get_int("enc_blocks", &c.enc_blocks);
  get_int("dec_blocks", &c.dec_blocks);
  get_int("ffn_hidden", &c.ffn_hidden);
  get_int("head_hidden", &c.head_hidden);
  get_int("latent_dim", &c.latent_dim);
  get_int("slot_code_dim", &c.slot_code_dim);
  get_int("pair_bilinear_rank", &c.pair_bilinear_rank);
  if (cur.has("use_slot_code")) c.use_slot_code = cur.at("use_slot_code").as_bool();
  if (cur.has("compact_edges")) c.compact_edges = cur.at("compact_edges").as_bool();
  if (cur.has("edge_mlp")) c.edge_mlp = cur.at("edge_mlp").as_bool();
  if (cur.has("slot_code")) c.slot_code = cur.at("slot_code").as_string();
  c.dropout = cur.get_double("dropout", c.dropout);
  c.kl_weight = cur.get_double("kl_weight", c.kl_weight);
  c.none_weight = cur.get_double("none_weight", c.none_weight);
  validate(c, source);
  return c;
}

}  // namespace caslayout::relation
