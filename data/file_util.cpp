#include "data/file_util.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace caslayout::data {

namespace fs = std::filesystem;

namespace {
template <typename Buf>
Buf read_all(const std::string& path, uint64_t max_bytes) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(SourceLoc{path, 0, 0, ""}, "expected a file, found a directory");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(SourceLoc{path, 0, 0, ""}, std::string("cannot open: ") + std::strerror(errno));
  Buf out;
  char chunk[1 << 16];
  size_t n;
  while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) {
    if (out.size() + n > max_bytes) {
      std::fclose(f);
      throw InputError(SourceLoc{path, 0, 0, ""},
                       detail::cat("file is larger than the limit of ", max_bytes, " bytes"));
    }
    out.insert(out.end(), chunk, chunk + n);
  }
  bool err = std::ferror(f);
  std::fclose(f);
  if (err) throw InputError(SourceLoc{path, 0, 0, ""}, "read error");
  return out;
}

void write_bytes_atomic(const std::string& path, const char* data, size_t size) {
  std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f)
    throw InputError(SourceLoc{path, 0, 0, ""},
                     std::string("cannot write (") + std::strerror(errno) + ")");
  bool ok = std::fwrite(data, 1, size, f) == size;
  ok = (std::fflush(f) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    throw InputError(SourceLoc{path, 0, 0, ""}, "write failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(SourceLoc{path, 0, 0, ""}, "cannot rename the temporary file: " + ec.message());
  }
}
}  // namespace

std::string read_text_file(const std::string& path, uint64_t max_bytes) {
  return read_all<std::string>(path, max_bytes);
}

std::vector<uint8_t> read_binary_file(const std::string& path, uint64_t max_bytes) {
  return read_all<std::vector<uint8_t>>(path, max_bytes);
}

void write_file_atomic(const std::string& path, const std::string& content) {
  write_bytes_atomic(path, content.data(), content.size());
}

void write_file_atomic(const std::string& path, const std::vector<uint8_t>& content) {
  write_bytes_atomic(path, reinterpret_cast<const char*>(content.data()), content.size());
}

bool path_exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

bool is_directory(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

std::string base_name(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

std::string join_path(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return dir + "/" + name;
}

std::vector<std::string> list_directory(const std::string& dir) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw InputError(SourceLoc{dir, 0, 0, ""}, "cannot list directory: " + ec.message());
  std::vector<std::string> names;
  for (const auto& e : it) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace caslayout::data
