#pragma once
// The JSON API of `caslayout serve` (docs/serve.md), without HTTP: every call takes
// the request's body (and query values) and returns a status, a body and its type.
// serve/http_server.h puts it on a socket; tests may call it directly.
//  - Sampling (sample) runs the CLI's path: the model set's stages, infer::make_requests,
//    infer::run_pipeline, relation::score_compliance; one pipeline runs at a time and
//    up to queue_max further requests wait for it, beyond that the answer is 503 "busy".
//  - A request never names a file: floor plans are ids of the rooms loaded at start
//    (--rooms) or of uploads, model sets are names. Uploads are unpacked into a
//    folder of the service's own and read from there only.
//  - Bad input is status 400 with the InputError message the CLI prints (file or
//    request field, JSON pointer, what was expected); an oversized upload is 413.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace caslayout::serve {

struct ServiceOptions {
  std::vector<std::string> models;       // model-set folders, or folders of model sets (models/)
  std::vector<std::string> rooms;        // floor plans: trees, room folders, files, or folders of trees
  std::string split;                     // with trees: rooms of this split only ("" = all)
  int rooms_limit = 0;                   // at most this many rooms per source (0 = all)
  std::vector<std::string> config_dirs;  // where configs/relations/<type>.json are looked for
  std::string upload_dir;                // "" = a fresh folder under the system's temp folder
  uint64_t max_upload_bytes = 16u << 20;  // uploads and request bodies
  int queue_max = 4;                      // sampling requests that may wait behind the running one
  int max_samples = 64;                   // n x rooms per request
  int batch = 4;                          // scenes per network batch (progress is per batch)
};

struct Reply {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
  std::string filename;  // set: a download (Content-Disposition: attachment)
};

class Service {
 public:
  // Loads every model set and floor plan; throws InputError (as the CLI would) when
  // one cannot be read.
  explicit Service(const ServiceOptions& opt);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // One line per model set and floor-plan source, for the start-up message.
  std::vector<std::string> describe() const;

  Reply health() const;                                       // GET  /api/health
  Reply models() const;                                       // GET  /api/models
  Reply rooms(const std::string& models_name) const;          // GET  /api/rooms?models=NAME
  Reply room(const std::string& id) const;                    // GET  /api/rooms/ID
  Reply upload(const std::string& name, const std::string& models_name,
               const std::string& bytes);                     // POST /api/upload?name=F&models=NAME
  Reply sample(const std::string& body);                      // POST /api/sample
  Reply relations(const std::string& body) const;             // POST /api/relations
  Reply check_graph(const std::string& body) const;           // POST /api/graph/check
  Reply export_file(const std::string& body) const;           // POST /api/export
  Reply progress() const;                                     // GET  /api/progress

  // A JSON error reply: {"error": message} (+ "busy": true for 503).
  static Reply error(int status, const std::string& message);

  uint64_t max_upload_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace caslayout::serve
