// `caslayout data featcodes`: the feature-code table of one room type
// (docs/design/cascade.md §6, docs/featcodes.md) from the 3D-FUTURE model tables, with the
// §6 checks (self-retrieval, code-usage perplexity, reconstruction MSE).
#include <chrono>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/command.h"
#include "data/featcodes.h"
#include "data/file_util.h"
#include "data/room_loader.h"
#include "data/vocab.h"

namespace caslayout::cli {
namespace {

using namespace caslayout::data;

// The table's checks (docs/featcodes.md): self-retrieval, code usage, reconstruction.
void print_checks(const FeatCodeTable& t) {
  FeatCodeChecks ck = check_featcodes(t);
  std::printf("models %zu, %d x %d codes, embedding %d dims\n", ck.models, t.codes_per_object, t.code_size,
              t.embed_dim());
  std::printf("self-retrieval top-1 %.2f%% (models with a unique descriptor: %.2f%%)\n", 100 * ck.self_retrieval_top1,
              100 * ck.self_retrieval_unique);
  std::printf("from the codes alone (cell ties) %.2f%%; cosine rule without the cell match %.2f%%\n",
              100 * ck.codes_only_top1, 100 * ck.cosine_top1);
  std::printf("code-usage perplexity per chunk:");
  for (double x : ck.perplexity) std::printf(" %.1f", x);
  std::printf(" (of %d)\n", t.code_size);
  std::printf("reconstruction MSE %.5f (embedding variance per dim %.5f, %.2f%% unexplained)\n", ck.recon_mse,
              ck.embed_var, ck.embed_var > 0 ? 100 * ck.recon_mse / ck.embed_var : 0.0);
}

int run_featcodes(const std::vector<std::string>& args) {
  ArgParser p("data featcodes",
              "Compute the feature codes of every 3D-FUTURE model of a room type: a descriptor from the model\n"
              "tables (canonical size, aspect, category), PCA, then k-means per chunk (seeded k-means++).");
  std::string tables_dir, models_csv, cats_csv, rooms_path, room_type = "bedroom", out, check;
  int codes = 4, size = 64, chunk_dim = 4, iters = 50;
  int seed = 1;
  double category_weight = 0.25;
  bool all_models = false;
  p.option("--tables", &tables_dir, "DIR", "folder holding Models.csv and ModelCategoryMapping.csv");
  p.option("--models-csv", &models_csv, "FILE", "Models.csv (overrides --tables)");
  p.option("--categories-csv", &cats_csv, "FILE", "ModelCategoryMapping.csv (overrides --tables)");
  p.option("--rooms", &rooms_path, "DATA", "rooms whose labels win over the category map (e.g. an ATISS tree)");
  p.option("--room-type", &room_type, "TYPE", "bedroom, livingroom or diningroom");
  p.option("--out", &out, "FILE", "table to write (JSON, atomically)");
  p.option("--check", &check, "FILE", "only load this table and print the checks");
  p.option("--codes", &codes, "L", "codes per model");
  p.option("--code-size", &size, "K", "centroids per chunk");
  p.option("--chunk-dim", &chunk_dim, "D", "embedding dimensions per chunk");
  p.option("--category-weight", &category_weight, "W", "weight of the category one-hot in the descriptor");
  p.option("--iters", &iters, "N", "k-means iterations at most");
  p.option("--seed", &seed, "S", "k-means++ seed");
  p.flag("--all-models", &all_models, "keep every model whose category maps to a class, not only those in --rooms");
  p.epilog(
      "Example:\n"
      "  caslayout data featcodes --tables samples/3dfront_raw --rooms samples/ssr3dfront/bedroom \\\n"
      "      --room-type bedroom --out bedroom_codes.json\n"
      "(samples/featcodes/ was built from the full 3D-FUTURE tables the same way: docs/featcodes.md)");
  if (!p.parse(args)) return 0;

  FeatCodeTable t;
  if (!check.empty()) {
    t = load_featcodes(check);
  } else {
    if (out.empty()) throw UsageError("caslayout data featcodes: --out FILE is required (or --check FILE)");
    if (models_csv.empty() && tables_dir.empty())
      throw UsageError("caslayout data featcodes: give --tables DIR or --models-csv and --categories-csv");
    if (models_csv.empty()) models_csv = join_path(tables_dir, "Models.csv");
    if (cats_csv.empty()) cats_csv = join_path(tables_dir, "ModelCategoryMapping.csv");
    if (codes < 1 || codes > 16) throw UsageError("caslayout data featcodes: --codes expects 1..16");
    if (size < 2 || size > 4096) throw UsageError("caslayout data featcodes: --code-size expects 2..4096");
    if (chunk_dim < 1 || chunk_dim > 64) throw UsageError("caslayout data featcodes: --chunk-dim expects 1..64");
    if (iters < 0 || seed < 0 || !(category_weight >= 0))
      throw UsageError("caslayout data featcodes: --iters, --seed and --category-weight must not be negative");
    room_type = canonical_room_type(room_type);
    const auto t0 = std::chrono::steady_clock::now();
    ModelTables tables = read_model_tables(models_csv, cats_csv);
    std::vector<Room> rooms;
    if (!rooms_path.empty()) {
      LoadOptions o;
      o.room_type = room_type;
      LoadReport rep;
      rooms = load_rooms(rooms_path, o, &rep);
      std::cerr << "featcodes: " << rooms.size() << " rooms from " << rooms_path << "\n";
    }
    FeatCodeOptions fo;
    fo.codes_per_object = codes;
    fo.code_size = size;
    fo.chunk_dim = chunk_dim;
    fo.seed = static_cast<uint64_t>(seed);
    fo.kmeans_iters = iters;
    fo.category_weight = category_weight;
    fo.only_room_models = !all_models;
    t = build_featcodes(tables, builtin_vocab(room_type), rooms, fo);
    save_featcodes(t, out);
    t.source = out;
    // Jids of the rooms that got a code (the rest cannot carry feat loss).
    size_t objs = 0, coded = 0;
    for (const auto& r : rooms)
      for (const auto& o : r.objects) ++objs, coded += t.find(o.jid) != nullptr;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "featcodes: " << t.models.size() << " " << room_type << " models of " << tables.models.size()
              << " in the tables, " << t.categories.size() << " categories";
    if (objs) std::cerr << "; " << coded << " of " << objs << " room objects have a code";
    std::cerr << " (" << secs << " s) -> " << out << "\n";
  }
  print_checks(t);
  return 0;
}

}  // namespace

CL_COMMAND("data featcodes", "feature codes of the 3D-FUTURE models of a room type (docs/design/cascade.md §6)", run_featcodes);

}  // namespace caslayout::cli
