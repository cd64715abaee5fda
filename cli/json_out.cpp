#include "cli/json_out.h"

#include <cstdio>
#include <fstream>

#include "core/error.h"

namespace caslayout::cli {

void write_json_atomic(const std::string& path, const nlohmann::json& j) {
  write_text_atomic(path, j.dump(2) + "\n");
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw InputError(SourceLoc{path, 0, 0, ""}, "cannot open for writing");
    os << text;
    os.flush();
    if (!os) throw InputError(SourceLoc{path, 0, 0, ""}, "write failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(SourceLoc{path, 0, 0, ""}, "cannot rename the temporary file into place");
  }
}

}  // namespace caslayout::cli
