#include "serve/http_server.h"

#include <filesystem>
#include <iostream>

#include <httplib.h>

#include "core/error.h"
#include "data/file_util.h"

namespace caslayout::serve {

namespace {

namespace fs = std::filesystem;

void send(httplib::Response& res, const Reply& r) {
  res.status = r.status;
  res.set_content(r.body, r.content_type.c_str());
  res.set_header("Cache-Control", "no-store");
  if (!r.filename.empty()) res.set_header("Content-Disposition", "attachment; filename=\"" + r.filename + "\"");
}

// Percent-escapes of '.', '/' and '\\' decoded (again): a path is judged by what it
// could come to mean, whatever httplib decoded already.
std::string decode_dots(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const std::string h = s.substr(i + 1, 2);
      char c = 0;
      if (h == "2e" || h == "2E") c = '.';
      if (h == "2f" || h == "2F") c = '/';
      if (h == "5c" || h == "5C") c = '\\';
      if (h == "00") c = '\\';
      if (c) {
        out += c;
        i += 2;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

// True when the path could name something outside a served folder.
bool escapes(const std::string& path_in) {
  const std::string path = decode_dots(path_in);
  if (path.find('\\') != std::string::npos || path.find('\0') != std::string::npos) return true;
  size_t start = 0;
  while (start <= path.size()) {
    size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    if (path.compare(start, end - start, "..") == 0 && end - start == 2) return true;
    start = end + 1;
  }
  return false;
}

bool within(const fs::path& root, const fs::path& p) {
  const std::string r = root.string(), s = p.string();
  return s.size() > r.size() && s.compare(0, r.size(), r) == 0 && s[r.size()] == '/';
}

}  // namespace

std::string mime_type(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".glb") return "model/gltf-binary";
  if (ext == ".txt" || ext == ".md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

struct HttpServer::Impl {
  Service& svc;
  HttpOptions opt;
  httplib::Server http;
  int port = -1;
  // Served folders: URL prefix -> folder (canonical). The page's own files, and the
  // two folders of the three.js package it imports.
  std::vector<std::pair<std::string, fs::path>> roots;

  Impl(Service& s, const HttpOptions& o) : svc(s), opt(o) {}

  void static_file(const httplib::Request& req, httplib::Response& res) {
    const std::string& p = req.path;
    for (const auto& [prefix, root] : roots) {
      if (p.compare(0, prefix.size(), prefix) != 0) continue;
      std::string rest = p.substr(prefix.size());
      if (rest.empty() || rest.back() == '/') rest += "index.html";
      // The page's folder holds the npm tree too; only the /vendor/ prefixes reach it.
      if (prefix == "/" && (rest.rfind("node_modules", 0) == 0 || rest.rfind("package", 0) == 0 || rest[0] == '.'))
        break;
      std::error_code ec;
      const fs::path full = fs::weakly_canonical(root / rest, ec);
      if (ec || !within(root, full)) {
        send(res, Service::error(400, "path \"" + p + "\" leaves the served folders"));
        return;
      }
      if (!fs::is_regular_file(full, ec)) break;
      try {
        send(res, Reply{200, data::read_text_file(full.string(), 64u << 20), mime_type(full.string()), ""});
        res.set_header("Cache-Control", "no-cache");
      } catch (const InputError& e) {
        send(res, Service::error(404, e.what()));
      }
      return;
    }
    send(res, Service::error(404, "no such file \"" + p + "\"" +
                                      (roots.empty() ? " (the server was started without a web folder)" : "")));
  }

  void routes() {
    http.new_task_queue = [n = opt.threads] { return new httplib::ThreadPool(static_cast<size_t>(n)); };
    http.set_payload_max_length(svc.max_upload_bytes());
    http.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
      if (escapes(req.path) || escapes(req.target.substr(0, req.target.find('?')))) {
        send(res, Service::error(400, "path \"" + req.path + "\" leaves the served folders"));
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    http.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;  // our own JSON error
      std::string msg;
      if (res.status == 413 && req.get_header_value("Content-Type") == "application/x-www-form-urlencoded")
        msg = "a form-encoded body is limited to 8192 bytes: send the JSON with Content-Type: application/json "
              "(curl -H 'Content-Type: application/json' ...)";
      else if (res.status == 413)
        msg = "request body larger than the limit of " + std::to_string(svc.max_upload_bytes()) +
              " bytes (serve --max-upload-mb)";
      else if (res.status == 404)
        msg = "no such endpoint or file \"" + req.path + "\" (docs/serve.md lists the endpoints)";
      else if (res.status == 405)
        msg = "method " + req.method + " not allowed on \"" + req.path + "\"";
      else
        msg = "HTTP " + std::to_string(res.status) + " on \"" + req.path + "\"";
      const int status = res.status;
      send(res, Service::error(status, msg));
    });
    http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
      std::string what = "unknown exception";
      try {
        std::rethrow_exception(ep);
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      send(res, Service::error(500, "internal error: " + what));
    });
    if (opt.log)
      http.set_logger([](const httplib::Request& req, const httplib::Response& res) {
        std::cerr << "serve: " << req.method << " " << req.path << " -> " << res.status << " (" << res.body.size()
                  << " bytes)\n";
      });

    http.Get("/api/health", [this](const httplib::Request&, httplib::Response& res) { send(res, svc.health()); });
    http.Get("/api/models", [this](const httplib::Request&, httplib::Response& res) { send(res, svc.models()); });
    http.Get("/api/progress", [this](const httplib::Request&, httplib::Response& res) { send(res, svc.progress()); });
    http.Get("/api/rooms", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.rooms(req.get_param_value("models")));
    });
    http.Get(R"(/api/rooms/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.room(req.matches[1]));
    });
    http.Post("/api/upload", [this](const httplib::Request& req, httplib::Response& res) {
      if (req.is_multipart_form_data()) {
        if (!req.has_file("file")) {
          send(res, Service::error(400, "multipart upload without a \"file\" field"));
          return;
        }
        const auto f = req.get_file_value("file");
        send(res, svc.upload(f.filename, req.get_param_value("models"), f.content));
      } else {
        send(res, svc.upload(req.get_param_value("name"), req.get_param_value("models"), req.body));
      }
    });
    http.Post("/api/sample", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.sample(req.body));
    });
    http.Post("/api/relations", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.relations(req.body));
    });
    http.Post("/api/graph/check", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.check_graph(req.body));
    });
    http.Post("/api/export", [this](const httplib::Request& req, httplib::Response& res) {
      send(res, svc.export_file(req.body));
    });
    http.Get(R"(/api/.*)", [](const httplib::Request& req, httplib::Response& res) {
      send(res, Service::error(404, "no such endpoint \"" + req.path + "\" (docs/serve.md lists the endpoints)"));
    });
    http.Get(R"(/.*)", [this](const httplib::Request& req, httplib::Response& res) { static_file(req, res); });
  }
};

HttpServer::HttpServer(Service& service, const HttpOptions& opt) : impl_(std::make_unique<Impl>(service, opt)) {
  if (!opt.web_dir.empty()) {
    std::error_code ec;
    const fs::path web = fs::canonical(opt.web_dir, ec);
    if (ec || !fs::is_directory(web))
      throw InputError(SourceLoc{opt.web_dir, 0, 0, "--web"}, "no such folder (expected the page's folder, web/)");
    const fs::path three = web / "node_modules" / "three";
    // Longest prefixes first.
    if (fs::is_directory(three / "build")) impl_->roots.push_back({"/vendor/three/build/", fs::canonical(three / "build")});
    if (fs::is_directory(three / "examples" / "jsm"))
      impl_->roots.push_back({"/vendor/three/jsm/", fs::canonical(three / "examples" / "jsm")});
    impl_->roots.push_back({"/", web});
  }
  impl_->routes();
}

HttpServer::~HttpServer() = default;

int HttpServer::bind() {
  Impl& s = *impl_;
  if (s.opt.port == 0) {
    s.port = s.http.bind_to_any_port(s.opt.host);
  } else {
    s.port = s.http.bind_to_port(s.opt.host, s.opt.port) ? s.opt.port : -1;
  }
  if (s.port <= 0)
    throw InputError(SourceLoc{"", 0, 0, "--host/--port"},
                     "cannot listen on " + s.opt.host + ":" + std::to_string(s.opt.port) +
                         " (port in use, or not an address of this machine)");
  return s.port;
}

void HttpServer::run() { impl_->http.listen_after_bind(); }

void HttpServer::stop() { impl_->http.stop(); }

int HttpServer::port() const { return impl_->port; }

}  // namespace caslayout::serve
