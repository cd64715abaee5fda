// caslayout serve: the page and the JSON API over the sampling pipeline
// (serve/service.h, serve/http_server.h; docs/serve.md).
#include <pthread.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "cli/args.h"
#include "cli/command.h"
#include "cli/config_search.h"
#include "core/parallel.h"
#include "serve/http_server.h"
#include "serve/service.h"

namespace caslayout::cli {
namespace {

namespace fs = std::filesystem;

// web/index.html beside the working directory, the binary, or its parent (build/ sits
// in the source tree), as configs are found.
std::string find_web_dir() {
  for (const auto& d : config_search_dirs())
    if (fs::is_regular_file(fs::path(d) / "web" / "index.html")) return (fs::path(d) / "web").string();
  return "";
}

int run_serve(const std::vector<std::string>& args) {
  ArgParser p("serve",
              "Serve the layout page and its JSON API: generate, rearrange, complete, graph and edit with the "
              "model sets given, on the floor plans of --rooms or uploaded ones; exports JSON, GLB and PNG "
              "(docs/serve.md).");
  std::vector<std::string> models, rooms;
  std::string host = "127.0.0.1", web, split, port_file, upload_dir;
  int port = 8080, threads = 1, queue = 4, batch = 4, max_samples = 64, rooms_limit = 0;
  double max_upload_mb = 16;
  bool quiet = false;
  p.option("--models", &models, "DIR", "a model set (models/bedroom) or a folder of them (models/); repeatable");
  p.option("--rooms", &rooms, "PATH",
           "floor plans: an ATISS tree or room folder, a room or polygon JSON, or a folder of trees "
           "(samples/ssr3dfront); repeatable");
  p.option("--split", &split, "SPLIT", "with trees: rooms of this split only (train, val, test)");
  p.option("--rooms-limit", &rooms_limit, "N", "at most N rooms per source (0 = all)");
  p.option("--host", &host, "ADDR", "address to listen on (127.0.0.1: this machine only; 0.0.0.0: every interface)");
  p.option("--port", &port, "PORT", "TCP port (0 = any free port, printed at start)");
  p.option("--port-file", &port_file, "FILE", "write the port to FILE once listening (for scripts with --port 0)");
  p.option("--web", &web, "DIR", "the page's folder (default: web/ of the source tree)");
  p.option("--max-upload-mb", &max_upload_mb, "MB", "largest upload or request body");
  p.option("--upload-dir", &upload_dir, "DIR", "where uploads are unpacked (default: a temporary folder)");
  p.option("--queue", &queue, "N", "sampling requests that may wait behind the running one; more are answered busy");
  p.option("--max-samples", &max_samples, "N", "largest n of one request");
  p.option("--batch", &batch, "B", "scenes per network batch (progress is reported per batch)");
  p.option("--threads", &threads, "T", "worker threads of the pipeline (0 = all cores)");
  p.flag("--quiet", &quiet, "no line per request");
  p.epilog("Example:\n  caslayout serve --models models --rooms samples/ssr3dfront --split test\n"
           "then open http://127.0.0.1:8080/ . The page needs three.js: scripts/setup_web.sh installs it.");
  if (!p.parse(args)) return 0;
  if (models.empty()) throw UsageError("--models DIR is required (a model set, or a folder of model sets)");
  if (port < 0 || port > 65535) throw UsageError("--port expects 0..65535");
  if (!(max_upload_mb > 0) || max_upload_mb > 4096) throw UsageError("--max-upload-mb expects a size in MB, 0 < MB <= 4096");
  if (queue < 0) throw UsageError("--queue expects 0 or more");
  if (batch <= 0) throw UsageError("--batch expects a positive number");
  if (max_samples <= 0) throw UsageError("--max-samples expects a positive number");
  if (threads < 0) throw UsageError("--threads expects 0 (all cores) or a positive number");
  set_num_threads(threads);

  serve::ServiceOptions so;
  so.models = models;
  so.rooms = rooms;
  so.split = split;
  so.rooms_limit = rooms_limit;
  so.config_dirs = config_search_dirs();
  so.upload_dir = upload_dir;
  so.max_upload_bytes = static_cast<uint64_t>(max_upload_mb * 1024 * 1024);
  so.queue_max = queue;
  so.max_samples = max_samples;
  so.batch = batch;

  if (web.empty()) web = find_web_dir();
  if (web.empty())
    std::cerr << "serve: no web/ folder found (--web DIR); serving the API only\n";
  else if (!fs::is_regular_file(fs::path(web) / "node_modules" / "three" / "build" / "three.module.js"))
    std::cerr << "serve: " << web << "/node_modules/three is missing: run scripts/setup_web.sh, or the page "
              << "cannot draw\n";

  // SIGINT / SIGTERM end the server through a thread that waits for them (blocked in
  // every other thread, which inherit this mask).
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  serve::Service service(so);
  serve::HttpOptions ho;
  ho.host = host;
  ho.port = port;
  ho.web_dir = web;
  ho.log = !quiet;
  serve::HttpServer server(service, ho);
  const int bound = server.bind();
  for (const auto& line : service.describe()) std::cerr << "serve: " << line << "\n";
  if (host != "127.0.0.1" && host != "localhost" && host != "::1")
    std::cerr << "serve: listening on " << host << ": other machines can reach it, and it has no authentication\n";
  if (!port_file.empty()) {
    std::ofstream(port_file + ".tmp") << bound << "\n";
    fs::rename(port_file + ".tmp", port_file);
  }
  std::cout << "serving http://" << (host == "0.0.0.0" ? std::string("127.0.0.1") : host) << ":" << bound
            << "/ (Ctrl-C stops)" << std::endl;

  std::thread waiter([&] {
    int sig = 0;
    sigwait(&sigs, &sig);
    std::cerr << "serve: signal " << sig << ", stopping\n";
    server.stop();
  });
  server.run();
  // run() also returns if listening fails; wake the waiter either way.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  return 0;
}

}  // namespace

CL_COMMAND("serve", "the layout page and JSON API over the sampler (generate, edit, export in a browser)", run_serve);

}  // namespace caslayout::cli
