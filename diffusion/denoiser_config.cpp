#include "diffusion/denoiser_config.h"

#include "data/json_cursor.h"

namespace caslayout::diffusion {

namespace {

int64_t positive_int(const data::JsonCursor& obj, const char* key, int64_t dflt) {
  if (!obj.has(key)) return dflt;
  data::JsonCursor c = obj.at(key);
  int64_t v = c.as_int();
  if (v <= 0) c.fail("expected a positive integer, got " + std::to_string(v));
  return v;
}

}  // namespace

// The config at root; root.file() names it (ModelConfig::source).
static ModelConfig model_config_from_cursor(const data::JsonCursor& root) {
  root.reject_unknown_keys({"format", "version", "room_type", "size_name", "vocab_size", "n_max", "d_model",
                            "heads", "blocks", "ffn_hidden", "t_dim", "dropout", "encoders", "floor_plan",
                            "stages", "comment"});
  if (root.get_string("format", "caslayout-model") != "caslayout-model")
    root.at("format").fail("expected \"caslayout-model\"");
  if (root.has("version") && root.at("version").as_int() != 1)
    root.at("version").fail("this build reads model config version 1");
  ModelConfig mc;
  mc.source = root.file();
  mc.room_type = root.at("room_type").as_string();
  if (mc.room_type != "bedroom" && mc.room_type != "livingroom" && mc.room_type != "diningroom")
    root.at("room_type").fail("expected \"bedroom\", \"livingroom\" or \"diningroom\", got \"" + mc.room_type + "\"");
  mc.size_name = root.get_string("size_name", "");
  DenoiserConfig& d = mc.denoiser;
  d.vocab_size = static_cast<int>(positive_int(root, "vocab_size", d.vocab_size));
  d.n_max = positive_int(root, "n_max", d.n_max);
  d.d_model = positive_int(root, "d_model", d.d_model);
  d.heads = static_cast<int>(positive_int(root, "heads", d.heads));
  d.blocks = static_cast<int>(positive_int(root, "blocks", d.blocks));
  d.ffn_hidden = positive_int(root, "ffn_hidden", 4 * d.d_model);
  d.t_dim = positive_int(root, "t_dim", d.t_dim);
  if (d.d_model % d.heads != 0) root.at("heads").fail("must divide d_model = " + std::to_string(d.d_model));
  if (d.t_dim % 2 != 0) root.at("t_dim").fail("must be even (cos and sin halves)");
  if (root.has("dropout")) {
    d.dropout = root.at("dropout").as_double();
    if (d.dropout < 0 || d.dropout >= 1) root.at("dropout").fail("expected a probability in [0, 1)");
  }
  if (root.has("encoders")) {
    data::JsonCursor e = root.at("encoders");
    e.reject_unknown_keys({"category", "box", "feat", "rel_latent"});
    d.enc_category = positive_int(e, "category", d.enc_category);
    d.enc_box = positive_int(e, "box", d.enc_box);
    d.enc_feat = positive_int(e, "feat", d.enc_feat);
    d.enc_rel = positive_int(e, "rel_latent", d.enc_rel);
  }
  if (root.has("floor_plan")) {
    data::JsonCursor f = root.at("floor_plan");
    f.reject_unknown_keys({"resolution", "patch"});
    d.floor_resolution = positive_int(f, "resolution", d.floor_resolution);
    d.floor_patch = positive_int(f, "patch", d.floor_patch);
    if (d.floor_resolution % d.floor_patch != 0) f.at("patch").fail("must divide the resolution");
  }
  if (root.has("stages")) {
    data::JsonCursor s = root.at("stages");
    for (size_t i = 0; i < s.size(); ++i) {
      std::string name = s.at(i).as_string();
      try {
        mc.stages.push_back(stage_spec_by_name(name).id);
      } catch (const InputError& e) {
        s.at(i).fail(std::string("unknown stage \"") + name + "\" (expected type, property, relation_latent or box)");
      }
    }
  } else {
    mc.stages = all_stages();
  }
  return mc;
}

ModelConfig load_model_config(const std::string& path) {
  return model_config_from_cursor(data::JsonCursor::parse_file(path));
}

ModelConfig model_config_from_json(const nlohmann::json& j, const std::string& source) {
  return model_config_from_cursor(data::JsonCursor::parse(j.dump(), source));
}

}  // namespace caslayout::diffusion
