#pragma once
// The HTTP side of `caslayout serve` (docs/serve.md), on cpp-httplib (Debian's
// libcpp-httplib-dev): routes /api/... to a Service and serves the page's static files
// from the web folder (web/ of the source tree: index.html, the ES modules, and
// three.js from web/node_modules/three as /vendor/three/build/ and /vendor/three/jsm/).
//  - Any path with a ".." segment (after URL decoding), a backslash or a NUL is refused
//    with 400; a static path is resolved and must stay inside its served folder.
//  - Request bodies over the service's upload limit get 413 before they are read.
//  - Every error is JSON {"error": "..."}; the server keeps answering after any of them.
#include <memory>
#include <string>

#include "serve/service.h"

namespace caslayout::serve {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;       // 0 = any free port (see bind())
  std::string web_dir;   // "" = API only (static paths answer 404)
  bool log = false;      // one line per request on stderr
  int threads = 12;      // connection threads (a sampling request holds one while it waits)
};

class HttpServer {
 public:
  HttpServer(Service& service, const HttpOptions& opt);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds the socket; returns the port. Throws InputError when it cannot bind.
  int bind();
  // Serves until stop() (call bind() first). Returns when stopped.
  void run();
  // From any thread; run() returns soon after.
  void stop();
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Content type of a static file by its extension.
std::string mime_type(const std::string& path);

}  // namespace caslayout::serve
