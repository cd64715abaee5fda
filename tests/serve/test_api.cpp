// caslayout serve's JSON API over HTTP (docs/serve.md): a Service with the shipped
// bedroom models and four bundled test rooms behind an HttpServer on an ephemeral port
// of 127.0.0.1, driven with cpp-httplib's client. Every task, the exports, uploads,
// and bad input: malformed JSON, an unknown class, an oversized upload, paths that
// would leave the served folders, busy.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <catch2/catch.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "data/file_util.h"
#include "data/zip_archive.h"
#include "serve/http_server.h"
#include "serve/service.h"

namespace caslayout::serve {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSrc = CASLAYOUT_SOURCE_DIR;

// A fake page folder: the served files, a secret beside it that must never be served,
// and the npm tree's layout.
fs::path make_web_dir() {
  const fs::path root = fs::temp_directory_path() / ("caslayout-test-serve-" + std::to_string(::getpid()));
  fs::create_directories(root / "web" / "node_modules" / "three" / "build");
  fs::create_directories(root / "web" / "node_modules" / "three" / "examples" / "jsm" / "controls");
  std::ofstream(root / "web" / "index.html") << "<!doctype html><title>caslayout</title>\n";
  std::ofstream(root / "web" / "app.js") << "export const x = 1;\n";
  std::ofstream(root / "web" / "package.json") << "{}\n";
  std::ofstream(root / "web" / "node_modules" / "three" / "package.json") << "{\"name\": \"three\"}\n";
  std::ofstream(root / "web" / "node_modules" / "three" / "build" / "three.module.js") << "export const THREE = 1;\n";
  std::ofstream(root / "web" / "node_modules" / "three" / "examples" / "jsm" / "controls" / "OrbitControls.js")
      << "export class OrbitControls {}\n";
  std::ofstream(root / "secret.txt") << "SECRET-CONTENT\n";
  return root;
}

struct TestServer {
  std::unique_ptr<Service> svc;
  std::unique_ptr<HttpServer> http;
  std::thread thread;
  int port = 0;

  explicit TestServer(int queue_max, const fs::path& web) {
    ServiceOptions so;
    so.models = {kSrc + "/models/bedroom"};
    so.rooms = {kSrc + "/samples/ssr3dfront/bedroom"};
    so.split = "test";
    so.rooms_limit = 4;
    so.config_dirs = {kSrc};
    so.max_upload_bytes = 256 * 1024;
    so.queue_max = queue_max;
    so.max_samples = 8;
    svc = std::make_unique<Service>(so);
    HttpOptions ho;
    ho.port = 0;
    ho.web_dir = web.empty() ? std::string() : (web / "web").string();
    http = std::make_unique<HttpServer>(*svc, ho);
    port = http->bind();
    thread = std::thread([this] { http->run(); });
  }
  ~TestServer() {
    http->stop();
    thread.join();
  }
};

// Removed at exit (after the server, which is made after it).
struct TempRoot {
  fs::path p = make_web_dir();
  ~TempRoot() {
    std::error_code ec;
    fs::remove_all(p, ec);
  }
};

const fs::path& web_root() {
  static TempRoot r;
  return r.p;
}

TestServer& server() {
  static TestServer s(2, web_root());
  return s;
}

httplib::Client client() {
  httplib::Client c("127.0.0.1", server().port);
  c.set_read_timeout(120, 0);
  return c;
}

json post_json(const std::string& path, const json& body, int* status) {
  auto c = client();
  auto r = c.Post(path.c_str(), body.dump(), "application/json");
  REQUIRE(r);
  *status = r->status;
  return json::parse(r->body);
}

json get_json(const std::string& path, int* status) {
  auto c = client();
  auto r = c.Get(path.c_str());
  REQUIRE(r);
  *status = r->status;
  return json::parse(r->body);
}

std::string first_room_id() {
  int st = 0;
  json j = get_json("/api/rooms?models=bedroom", &st);
  REQUIRE(st == 200);
  REQUIRE(!j["rooms"].empty());
  return j["rooms"][0]["id"];
}

json fast_request(const std::string& task) {
  return {{"task", task}, {"models", "bedroom"}, {"sampler", "ddim"}, {"steps", 4}, {"seed", 3}, {"n", 2}};
}

// A bundled room with its real furniture (the one with the most objects).
json generated_room() {
  int st = 0;
  json rooms = get_json("/api/rooms?models=bedroom", &st);
  REQUIRE(st == 200);
  std::string best;
  int most = -1;
  for (const auto& r : rooms["rooms"])
    if (r["objects"].get<int>() > most) most = r["objects"], best = r["id"];
  json j = get_json("/api/rooms/" + best, &st);
  REQUIRE(st == 200);
  return j["room"];
}

long rss_kib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

TEST_CASE("serve: models, floor plans and a floor plan by id", "[serve]") {
  int st = 0;
  json m = get_json("/api/models", &st);
  REQUIRE(st == 200);
  REQUIRE(m["models"].size() == 1);
  CHECK(m["models"][0]["name"] == "bedroom");
  CHECK(m["models"][0]["room_type"] == "bedroom");
  CHECK(m["models"][0]["classes"].size() == m["models"][0]["colors"].size());
  CHECK(m["samplers"].size() >= 5);
  json rooms = get_json("/api/rooms?models=bedroom", &st);
  REQUIRE(st == 200);
  CHECK(rooms["rooms"].size() == 4);
  for (const auto& r : rooms["rooms"]) CHECK(r["split"] == "test");
  const std::string id = rooms["rooms"][0]["id"];
  json one = get_json("/api/rooms/" + id, &st);
  REQUIRE(st == 200);
  CHECK(one["room"]["format"] == "caslayout-room");
  CHECK(one["room"]["floor_polygon_xz"].size() >= 3);
  json missing = get_json("/api/rooms/nope", &st);
  CHECK(st == 404);
  CHECK(missing["error"].get<std::string>().find("nope") != std::string::npos);
  json h = get_json("/api/health", &st);
  CHECK(st == 200);
  CHECK(h["ok"] == true);
}

TEST_CASE("serve: generate, the same seed twice, the pipeline's own time", "[serve]") {
  json req = fast_request("generate");
  req["room"] = first_room_id();
  int st = 0;
  json a = post_json("/api/sample", req, &st);
  REQUIRE(st == 200);
  REQUIRE(a["samples"].size() == 2);
  CHECK(a["task"] == "generate");
  for (const auto& s : a["samples"]) {
    CHECK(s["room"]["format"] == "caslayout-room");
    CHECK(s["room"]["objects"].size() >= 1);
  }
  CHECK(a["timing"]["pipeline_ms"].get<double>() > 0);
  CHECK(a["timing"]["handler_ms"].get<double>() >= a["timing"]["pipeline_ms"].get<double>());
  CHECK(a["timing"]["stages"].size() == 4);
  json b = post_json("/api/sample", req, &st);
  REQUIRE(st == 200);
  CHECK(a["samples"][0]["room"]["objects"] == b["samples"][0]["room"]["objects"]);
  // Without a floor plan.
  json free = fast_request("generate");
  free["no_floor_plan"] = true;
  free["n"] = 1;
  json c = post_json("/api/sample", free, &st);
  CHECK(st == 200);
}

TEST_CASE("serve: generate gives what `caslayout sample generate` writes for the same seed", "[serve]") {
  const std::string bin = std::string(CASLAYOUT_BINARY_DIR) + "/caslayout";
  if (!fs::exists(bin)) {
    WARN("no " << bin << " to compare with (build the caslayout target)");
    return;
  }
  const std::string id = first_room_id();
  // Each request key must reach the pipeline as its CLI flag does.
  struct Variant {
    std::string name;
    json keys;              // added to the request
    std::string flags;      // added to the command line
    std::string sampler;    // in the answer's "sampler" ("" = not checked)
  };
  const std::vector<Variant> variants = {
      {"plain", json::object(), "", ""},
      {"box_sampler", {{"box_sampler", "ddpm:3"}}, " --box-sampler ddpm:3", "box stage ddpm"},
      {"project_latents", {{"project_latents", true}}, " --project-latents", ""},
  };
  for (const Variant& v : variants) {
    INFO("variant " << v.name);
    json req = fast_request("generate");
    req["room"] = id;
    req.update(v.keys);
    int st = 0;
    json api = post_json("/api/sample", req, &st);
    REQUIRE(st == 200);
    if (!v.sampler.empty()) CHECK(api["sampler"].get<std::string>().find(v.sampler) != std::string::npos);
    const fs::path out = web_root() / ("cli_out_" + v.name);
    const std::string cmd = bin + " sample generate --models " + kSrc + "/models/bedroom --room " + kSrc +
                            "/samples/ssr3dfront/bedroom/" + id + " --n 2 --sampler ddim --steps 4 --seed 3" + v.flags +
                            // all cores, as the service runs: the VAE's reductions round by thread count
                            " --threads 0" +
                            " --no-png --no-contact-sheet --mesh none --quiet --out " + out.string() + " 2>/dev/null";
    REQUIRE(std::system(cmd.c_str()) == 0);
    for (int k = 0; k < 2; ++k) {
      const json cli = json::parse(data::read_text_file((out / (id + "_" + std::to_string(k) + ".json")).string()));
      INFO("sample " << k);
      CHECK(cli == api["samples"][k]["room"]);
    }
  }
}

TEST_CASE("serve: rearrange, complete and edit keep what they should", "[serve]") {
  const json room = generated_room();
  REQUIRE(room["objects"].size() >= 2);
  int st = 0;

  json rq = fast_request("rearrange");
  rq["room"] = room;
  json r = post_json("/api/sample", rq, &st);
  REQUIRE(st == 200);
  for (const auto& s : r["samples"]) {
    REQUIRE(s["room"]["objects"].size() == room["objects"].size());
    for (size_t i = 0; i < room["objects"].size(); ++i) {
      CHECK(s["room"]["objects"][i]["label"] == room["objects"][i]["label"]);
      CHECK(s["room"]["objects"][i]["half_size"] == room["objects"][i]["half_size"]);
    }
  }

  // Complete: the one given object is kept exactly, more may be added.
  json partial = room;
  partial["objects"] = json::array({room["objects"][0]});
  json cq = fast_request("complete");
  cq["room"] = partial;
  json c = post_json("/api/sample", cq, &st);
  REQUIRE(st == 200);
  for (const auto& s : c["samples"]) {
    REQUIRE(s["room"]["objects"].size() >= 1);
    CHECK(s["room"]["objects"][0]["label"] == room["objects"][0]["label"]);
    CHECK(s["room"]["objects"][0]["translation"] == room["objects"][0]["translation"]);
    CHECK(s["room"]["objects"][0]["angle"] == room["objects"][0]["angle"]);
  }

  // Edit: object 0 locked, the others' sizes kept.
  json eq = fast_request("edit");
  eq["room"] = room;
  eq["keep"] = {"0=all", "all=type,size"};
  json e = post_json("/api/sample", eq, &st);
  REQUIRE(st == 200);
  for (const auto& s : e["samples"]) {
    REQUIRE(s["room"]["objects"].size() == room["objects"].size());
    CHECK(s["room"]["objects"][0]["translation"] == room["objects"][0]["translation"]);
    CHECK(s["room"]["objects"][0]["angle"] == room["objects"][0]["angle"]);
    for (size_t i = 0; i < room["objects"].size(); ++i)
      CHECK(s["room"]["objects"][i]["label"] == room["objects"][i]["label"]);
  }
  eq["keep"] = json::array();
  json bad = post_json("/api/sample", eq, &st);
  CHECK(st == 400);
  CHECK(bad["error"].get<std::string>().find("/keep") != std::string::npos);
}

TEST_CASE("serve: graph generation reports each edge met or unmet; relations of a room", "[serve]") {
  int st = 0;
  const json graph = {{"object_list", {"double_bed_1", "nightstand_1", "nightstand_2", "wardrobe_1"}},
                      {"relationships",
                       {{"direction", {{"nightstand_1", "double_bed_1", "left"}, {"nightstand_2", "double_bed_1", "right"}}},
                        {"distance", {{"nightstand_1", "double_bed_1", "attach"}}},
                        {"symmetry", {{"nightstand_1", "nightstand_2", "symmetric"}}}}}};
  json chk = post_json("/api/graph/check", {{"models", "bedroom"}, {"graph", graph}}, &st);
  REQUIRE(st == 200);
  CHECK(chk["edges"].size() == 4);
  json gq = fast_request("graph");
  gq["room"] = first_room_id();
  gq["graph"] = graph;
  gq["refine_steps"] = 5;
  json g = post_json("/api/sample", gq, &st);
  REQUIRE(st == 200);
  REQUIRE(g["samples"].size() == 2);
  REQUIRE(g["compliance"]["samples"].size() == 2);
  for (const auto& s : g["compliance"]["samples"]) {
    REQUIRE(s["edges"].size() == 4);
    for (const auto& e : s["edges"]) CHECK(e["met"].is_boolean());
  }
  CHECK(g["compliance"]["overall"]["total"] == 8);
  for (const auto& s : g["samples"]) {
    REQUIRE(s["room"]["objects"].size() >= 4);
    CHECK(s["room"]["objects"][0]["label"] == "double_bed");
  }
  // The graph as pasted text works the same.
  gq["graph"] = graph.dump(2);
  post_json("/api/sample", gq, &st);
  CHECK(st == 200);

  json rel = post_json("/api/relations", {{"models", "bedroom"}, {"room", generated_room()}}, &st);
  REQUIRE(st == 200);
  CHECK(rel["nodes"].size() >= 1);
  CHECK(rel["graph"].contains("object_list"));
}

TEST_CASE("serve: exports JSON, GLB and PNG", "[serve]") {
  const json room = generated_room();
  auto c = client();
  for (const std::string fmt : {"json", "glb", "png"}) {
    auto r = c.Post("/api/export", json{{"models", "bedroom"}, {"room", room}, {"format", fmt}, {"px", 128}}.dump(),
                    "application/json");
    REQUIRE(r);
    REQUIRE(r->status == 200);
    CHECK(r->get_header_value("Content-Disposition").find("attachment") != std::string::npos);
    if (fmt == "json") CHECK(json::parse(r->body)["objects"] == room["objects"]);
    if (fmt == "glb") CHECK(r->body.compare(0, 4, "glTF") == 0);
    if (fmt == "png") CHECK(r->body.compare(1, 3, "PNG") == 0);
  }
  int st = 0;
  json bad = post_json("/api/export", {{"models", "bedroom"}, {"room", room}, {"format", "fbx"}}, &st);
  CHECK(st == 400);
  CHECK(bad["error"].get<std::string>().find("/format") != std::string::npos);
}

TEST_CASE("serve: uploads of a polygon JSON and of a zipped ATISS room folder", "[serve]") {
  auto c = client();
  const json poly = {{"format", "caslayout-floor-plan"},
                     {"uid", "studio"},
                     {"room_type", "bedroom"},
                     {"polygon", {{-2, -1.5}, {2, -1.5}, {2, 1.5}, {-2, 1.5}}},
                     {"doors", {{{"from", {-0.5, 1.5}}, {"to", {0.4, 1.5}}}}}};
  auto r = c.Post("/api/upload?name=studio.json&models=bedroom", poly.dump(), "application/json");
  REQUIRE(r);
  REQUIRE(r->status == 200);
  json up = json::parse(r->body);
  REQUIRE(up["rooms"].size() == 1);
  const std::string id = up["rooms"][0]["id"];
  json req = fast_request("generate");
  req["room"] = id;
  req["n"] = 1;
  int st = 0;
  post_json("/api/sample", req, &st);
  CHECK(st == 200);

  // A bad polygon: the CLI's message, naming the upload and the JSON pointer.
  json bad_poly = poly;
  bad_poly["polygon"] = {{0, 0}, {1, 0}};
  r = c.Post("/api/upload?name=bad.json&models=bedroom", bad_poly.dump(), "application/json");
  REQUIRE(r);
  CHECK(r->status == 400);
  const std::string msg = json::parse(r->body)["error"];
  CHECK(msg.find("upload:bad.json") != std::string::npos);
  CHECK(msg.find("/tmp") == std::string::npos);

  // Zip of one room folder.
  const std::string room_dir = kSrc + "/samples/ssr3dfront/bedroom/" + [] {
    for (const auto& n : data::list_directory(kSrc + "/samples/ssr3dfront/bedroom"))
      if (data::is_directory(kSrc + "/samples/ssr3dfront/bedroom/" + n)) return n;
    return std::string();
  }();
  std::vector<std::pair<std::string, std::vector<uint8_t>>> members;
  for (const auto& n : data::list_directory(room_dir))
    members.push_back({"MyRoom/" + n, data::read_binary_file(room_dir + "/" + n)});
  const auto zip = data::make_zip_stored(members);
  r = c.Post("/api/upload?name=room.zip&models=bedroom", std::string(zip.begin(), zip.end()), "application/zip");
  REQUIRE(r);
  CHECK(r->status == 200);
  if (r->status == 200) CHECK(json::parse(r->body)["rooms"].size() == 1);

  // A zip member that climbs out of the upload's folder is refused; nothing is written.
  const auto evil = data::make_zip_stored({{"../evil.json", std::vector<uint8_t>{'{', '}'}}});
  r = c.Post("/api/upload?name=evil.zip&models=bedroom", std::string(evil.begin(), evil.end()), "application/zip");
  REQUIRE(r);
  CHECK(r->status == 400);
  CHECK(json::parse(r->body)["error"].get<std::string>().find("leaves") != std::string::npos);
}

TEST_CASE("serve: bad requests get 400 with the CLI's messages, and the server keeps answering", "[serve]") {
  int st = 0;
  auto c = client();
  SECTION("malformed JSON") {
    auto r = c.Post("/api/sample", "{\"task\": \"generate\", ", "application/json");
    REQUIRE(r);
    CHECK(r->status == 400);
    const std::string e = json::parse(r->body)["error"];
    CHECK(e.find("request:1:") != std::string::npos);
  }
  SECTION("unknown class in a room") {
    json room = generated_room();
    room["objects"][0]["label"] = "spaceship";
    json req = fast_request("rearrange");
    req["room"] = room;
    json j = post_json("/api/sample", req, &st);
    CHECK(st == 400);
    const std::string e = j["error"];
    CHECK(e.find("spaceship") != std::string::npos);
    CHECK(e.find("/objects/0/label") != std::string::npos);
  }
  SECTION("unknown class in a graph") {
    json req = fast_request("graph");
    req["room"] = first_room_id();
    req["graph"] = {{"object_list", {"spaceship_1"}}, {"relationships", json::object()}};
    json j = post_json("/api/sample", req, &st);
    CHECK(st == 400);
    CHECK(j["error"].get<std::string>().find("spaceship") != std::string::npos);
  }
  SECTION("unknown key, task, sampler, model set; bad n") {
    json req = fast_request("generate");
    req["room"] = first_room_id();
    req["bogus"] = 1;
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("bogus") != std::string::npos);
    CHECK(st == 400);
    req.erase("bogus");
    req["task"] = "dream";
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("rearrange") != std::string::npos);
    CHECK(st == 400);
    req["task"] = "generate";
    req["sampler"] = "euler";
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("/sampler") != std::string::npos);
    CHECK(st == 400);
    req["sampler"] = "ddim";
    req["box_sampler"] = "ddpm:0";
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("/box_sampler") != std::string::npos);
    CHECK(st == 400);
    req.erase("box_sampler");
    req["models"] = "kitchen";
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("kitchen") != std::string::npos);
    CHECK(st == 400);
    req["models"] = "bedroom";
    req["n"] = 0;
    CHECK(post_json("/api/sample", req, &st)["error"].get<std::string>().find("/n") != std::string::npos);
    CHECK(st == 400);
  }
  SECTION("JSON nested too deep (the readers recurse): 400, in a request and in an upload") {
    const std::string deep = std::string(100000, '[') + std::string(100000, ']');
    json req = fast_request("graph");
    req["room"] = first_room_id();
    std::string body = req.dump();
    body.insert(body.size() - 1, ", \"graph\": " + deep);
    auto r = c.Post("/api/sample", body, "application/json");
    REQUIRE(r);
    CHECK(r->status == 400);
    CHECK(json::parse(r->body)["error"].get<std::string>().find("nested deeper") != std::string::npos);
    r = c.Post("/api/upload?name=deep.json&models=bedroom", "{\"a\": " + deep + "}", "application/json");
    REQUIRE(r);
    CHECK(r->status == 400);
    CHECK(json::parse(r->body)["error"].get<std::string>().find("upload:deep.json") != std::string::npos);
  }
  SECTION("a form-encoded body over 8 KiB says to send JSON") {
    auto r = c.Post("/api/sample", std::string(20000, 'x'), "application/x-www-form-urlencoded");
    REQUIRE(r);
    CHECK(r->status == 413);
    CHECK(json::parse(r->body)["error"].get<std::string>().find("application/json") != std::string::npos);
  }
  SECTION("an oversized upload is 413 with a JSON message") {
    auto r = c.Post("/api/upload?name=big.json&models=bedroom", std::string(300 * 1024, ' '), "application/json");
    REQUIRE(r);
    CHECK(r->status == 413);
    CHECK(json::parse(r->body)["error"].get<std::string>().find("limit") != std::string::npos);
  }
  SECTION("paths outside the served folders") {
    httplib::Client raw("127.0.0.1", server().port);
    raw.set_url_encode(false);
    for (const char* p : {"/../secret.txt", "/%2e%2e/secret.txt", "/vendor/three/build/../../../../../secret.txt",
                          "/vendor/three/build/%2e%2e/%2e%2e/%2e%2e/%2e%2e/secret.txt", "/..%2fsecret.txt",
                          "/api/rooms/..%2f..%2fsecret.txt"}) {
      auto r = raw.Get(p);
      REQUIRE(r);
      INFO(p);
      CHECK(r->status == 400);
      CHECK(r->body.find("SECRET") == std::string::npos);
      CHECK(json::parse(r->body).contains("error"));
    }
    for (const char* p : {"/node_modules/three/package.json", "/package.json", "/secret.txt"}) {
      auto r = raw.Get(p);
      REQUIRE(r);
      INFO(p);
      CHECK(r->status == 404);
    }
    // A room is an id, never a path.
    json req = fast_request("generate");
    req["room"] = "../../secret.txt";
    json j = post_json("/api/sample", req, &st);
    CHECK(st == 400);
    CHECK(j["error"].get<std::string>().find("never by path") != std::string::npos);
    // What is served.
    auto r = raw.Get("/");
    REQUIRE(r);
    CHECK(r->status == 200);
    CHECK(r->get_header_value("Content-Type").find("text/html") != std::string::npos);
    r = raw.Get("/vendor/three/build/three.module.js");
    REQUIRE(r);
    CHECK(r->status == 200);
    CHECK(r->get_header_value("Content-Type").find("javascript") != std::string::npos);
    r = raw.Get("/vendor/three/jsm/controls/OrbitControls.js");
    REQUIRE(r);
    CHECK(r->status == 200);
    r = raw.Get("/api/nothing");
    REQUIRE(r);
    CHECK(r->status == 404);
    CHECK(json::parse(r->body).contains("error"));
  }
  json h = get_json("/api/health", &st);
  CHECK(st == 200);
}

TEST_CASE("serve: 200 malformed requests in a row leave it answering, its memory flat", "[serve]") {
  auto c = client();
  // Warm up the paths once, then measure.
  for (int i = 0; i < 20; ++i) c.Post("/api/sample", "{\"task\": [1, 2", "application/json");
  const long before = rss_kib();
  const char* bodies[] = {"{\"task\": [1, 2", "not json", "[]", "{\"task\": \"generate\", \"room\": 5}",
                          "{\"task\": \"graph\", \"room\": \"x\", \"graph\": \"{oops\"}"};
  int bad = 0;
  for (int i = 0; i < 200; ++i) {
    auto r = c.Post("/api/sample", bodies[i % 5], "application/json");
    REQUIRE(r);
    bad += r->status == 400;
  }
  const long after = rss_kib();
  CHECK(bad == 200);
  int st = 0;
  get_json("/api/health", &st);
  CHECK(st == 200);
  WARN("RSS of the test process around 200 malformed requests: " << before << " KiB -> " << after << " KiB");
  CHECK(after - before < 16 * 1024);
}

TEST_CASE("serve: a sampling request while one runs is answered busy when the queue is full", "[serve]") {
  TestServer s(0, fs::path());
  httplib::Client c("127.0.0.1", s.port);
  c.set_read_timeout(300, 0);
  const std::string room = [&] {
    auto r = c.Get("/api/rooms");
    return json::parse(r->body)["rooms"][0]["id"].get<std::string>();
  }();
  json slow = {{"task", "generate"}, {"models", "bedroom"}, {"room", room}, {"sampler", "ddpm"},
               {"steps", 150}, {"n", 2}, {"batch", 1}};
  std::atomic<int> slow_status{0};
  std::thread t([&] {
    httplib::Client c2("127.0.0.1", s.port);
    c2.set_read_timeout(300, 0);
    auto r = c2.Post("/api/sample", slow.dump(), "application/json");
    slow_status = r ? r->status : -1;
  });
  bool seen_busy = false;
  json prog;
  for (int i = 0; i < 2000 && !seen_busy && slow_status == 0; ++i) {
    auto r = c.Get("/api/progress");
    prog = json::parse(r->body);
    seen_busy = prog["busy"] == true;
    if (!seen_busy) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (seen_busy) {
    CHECK(prog["running"]["task"] == "generate");
    json fast = {{"task", "generate"}, {"models", "bedroom"}, {"room", room}, {"sampler", "ddim"}, {"steps", 2}};
    auto r = c.Post("/api/sample", fast.dump(), "application/json");
    REQUIRE(r);
    if (slow_status == 0) {  // still running when the second arrived
      CHECK(r->status == 503);
      json j = json::parse(r->body);
      CHECK(j["busy"] == true);
      CHECK(j["error"].get<std::string>().find("busy") != std::string::npos);
    }
    // Requests that do not sample are answered meanwhile.
    auto h = c.Get("/api/health");
    REQUIRE(h);
    CHECK(h->status == 200);
  } else {
    WARN("the slow request finished before /api/progress saw it running");
  }
  t.join();
  CHECK(slow_status == 200);
}

}  // namespace
}  // namespace caslayout::serve
