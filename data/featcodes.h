#pragma once
// Feature codes (docs/design/cascade.md §6, substitute tiers 1/2): a descriptor per 3D-FUTURE
// model from the model tables (canonical size, aspect, category), product-
// quantised into codes_per_object x code_size codes (4 x 64). Stage 2 learns the
// codes as ±1 one-hots; at inference they are decoded and used to retrieve a
// model of the predicted class (docs/featcodes.md).
//
// Why no network: without CAD meshes the descriptor has only a handful of
// informative dimensions, so PCA + per-chunk k-means (seeded k-means++) keeps
// the 4 x 64 interface, is deterministic, and gives identical codes to
// identical jids.
//
// Sizes here are half extents in our OBB convention (data/layout.h):
// (hx, hy, hz) = (width / 2, depth / 2, height / 2) in metres, i.e. the
// 3D-FUTURE model's (x, z, y) extents halved.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "data/front_io.h"
#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::data {

struct FeatModel {
  std::string jid;                    // 3D-FUTURE model id
  std::string label;                  // class in the table's room-type vocabulary
  std::string category;               // raw 3D-FUTURE category (ModelCategoryMapping.csv)
  std::array<double, 3> half_size{};  // canonical half extents (hx, hy, hz), metres
  std::vector<int> codes;             // codes_per_object indices in [0, code_size)
};

struct FeatCodeTable {
  std::string room_type;
  std::string source;  // file it was read from (messages)
  int codes_per_object = 4, code_size = 64;
  int chunk_dim = 4;  // d_s: dimensions per chunk; the embedding has codes_per_object * chunk_dim
  // Descriptor (featcode_descriptor): standardised log extents (3), log aspect
  // ratios (3), category one-hot over `categories` times category_weight.
  std::vector<std::string> categories;
  double category_weight = 1.0;
  std::array<double, 6> size_mean{}, size_std{};
  // Embedding e = P (f − f_mean): P is (codes_per_object·chunk_dim) x D row-major.
  // Chunk c holds embedding dimensions [c·chunk_dim, (c+1)·chunk_dim).
  std::vector<double> f_mean, projection;
  std::vector<std::vector<double>> centroids;  // per chunk: code_size x chunk_dim row-major
  std::vector<FeatModel> models;               // sorted by jid
  uint64_t seed = 0;
  // Derived by build_featcodes / load_featcodes (not stored): each model's
  // embedding and the models of each class (indices into `models`).
  std::vector<std::vector<double>> embeddings;
  std::map<std::string, std::vector<size_t>> by_label;

  int feat_dim() const { return codes_per_object * code_size; }
  int embed_dim() const { return codes_per_object * chunk_dim; }
  const FeatModel* find(const std::string& jid) const;  // nullptr if not in the table
  // jid -> codes, the form data::BatchSpec::feat_codes takes.
  std::map<std::string, std::vector<int>> code_map() const;

  // The descriptor f and its embedding e (before quantisation) of a model.
  std::vector<double> descriptor(const std::array<double, 3>& half_size, const std::string& category) const;
  std::vector<double> embed(const FeatModel& m) const;
  // Concatenation of the codes' centroids (the decoded embedding). Throws
  // InputError if a code is out of range or the count is wrong.
  std::vector<double> decode(const std::vector<int>& codes) const;
  // Fills `embeddings` and `by_label` from the stored fields.
  void index();
};

// Codes from a slot's feat channels (codes_per_object blocks of code_size
// values, ±1 one-hots or any scores): per-block argmax.
std::vector<int> codes_from_channels(const float* feat, int codes_per_object, int code_size);

struct FeatCodeOptions {
  int codes_per_object = 4, code_size = 64, chunk_dim = 4;
  uint64_t seed = 1;
  int kmeans_iters = 50;
  // Below 1 so k-means spends its centroids on the size directions; the class
  // (and with it mostly the category) is known at retrieval (docs/featcodes.md).
  double category_weight = 0.25;
  // Only the models that occur in `rooms` (the retrieval library of ATISS: the
  // furniture of the data set); false keeps every model whose category maps.
  bool only_room_models = true;
};

// Builds the table of the models of `tables` whose category maps to a class of
// `vocab` (labels taken from `rooms` where a jid occurs there, since the data's
// label wins over the category map). Models without a bounding box are skipped.
FeatCodeTable build_featcodes(const ModelTables& tables, const Vocab& vocab, const std::vector<Room>& rooms,
                              const FeatCodeOptions& opt);

// JSON: {"format": "caslayout-featcodes", "version": 1, ...}. save is atomic.
void save_featcodes(const FeatCodeTable& t, const std::string& path);
FeatCodeTable load_featcodes(const std::string& path);  // InputError names the file and field

struct Retrieval {
  const FeatModel* model = nullptr;  // nullptr only if the class has no model in the table
  double cosine = 0;                 // decoded-embedding cosine (0 when by_size)
  bool same_cell = false;            // the model has exactly the query's codes
  double size_mse = 0;               // mean squared half-size difference, m²
  bool by_size = false;              // no usable codes: nearest size of the class
};

// Nearest model of class `label`. The codes name a quantisation cell: if models
// of the class lie in it, they tie and the smallest size MSE wins. Otherwise the
// highest cosine between decode(codes) and the library embeddings, ties
// (within 1e-9) broken by size MSE. With `codes` empty: the smallest size MSE
// (ATISS's get_closest_furniture_to_box).
Retrieval retrieve_model(const FeatCodeTable& t, const std::string& label, const std::array<double, 3>& half_size,
                         const std::vector<int>& codes, bool match_cell = true);

// docs/design/cascade.md §6 checks over the table.
struct FeatCodeChecks {
  size_t models = 0;
  double self_retrieval_top1 = 0;    // retrieve_model(own label, own size, own codes) == own jid
  double self_retrieval_unique = 0;  // the same over models whose descriptor no other model shares
  // From the codes alone (no size): the expected top-1 when the models of a
  // class that share all codes tie, i.e. mean of 1 / |cell|.
  double codes_only_top1 = 0;
  double cosine_top1 = 0;            // the cosine rule alone (no cell match), own size as tie-break
  std::vector<double> perplexity;    // per chunk: exp(entropy of code usage), at most code_size
  double recon_mse = 0;              // mean over models and dims of (decode − embed)²
  double embed_var = 0;              // mean variance per embedding dim (scale for recon_mse)
};
FeatCodeChecks check_featcodes(const FeatCodeTable& t);

}  // namespace caslayout::data
