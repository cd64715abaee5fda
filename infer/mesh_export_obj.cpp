// Wavefront OBJ + MTL text for a SceneMesh (see mesh_export.h).
#include <cstdio>
#include <string>

#include "infer/mesh_export.h"

namespace caslayout::infer {

namespace {

// OBJ / MTL names end at whitespace; keep them single tokens.
std::string token(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
  return out.empty() ? "_" : out;
}

void append_float(std::string* out, float v) {
  char buf[32];
  // %.9g reads back as the same float.
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  *out += buf;
}

}  // namespace

std::string mesh_to_obj(const SceneMesh& m, const std::string& mtl_file) {
  std::string out = "# caslayout box mesh of room " + token(m.name) + " (metres, y up)\n";
  out += "mtllib " + mtl_file + "\n";
  size_t base = 1;  // OBJ indices are 1-based and global over the file
  for (const auto& p : m.parts) {
    out += "o " + token(p.name) + "\n";
    out += "usemtl " + token(m.materials[p.material].name) + "\n";
    for (const auto& v : p.positions) {
      out += "v ";
      append_float(&out, v[0]);
      out += ' ';
      append_float(&out, v[1]);
      out += ' ';
      append_float(&out, v[2]);
      out += '\n';
    }
    for (const auto& t : p.triangles)
      out += "f " + std::to_string(base + t[0]) + " " + std::to_string(base + t[1]) + " " +
             std::to_string(base + t[2]) + "\n";
    base += p.positions.size();
  }
  return out;
}

std::string mesh_to_mtl(const SceneMesh& m) {
  std::string out = "# caslayout materials: class palette (docs/design/metrics.md) and element colours\n";
  for (const auto& mat : m.materials) {
    char buf[160];
    double r = mat.rgb[0] / 255.0, g = mat.rgb[1] / 255.0, b = mat.rgb[2] / 255.0;
    std::snprintf(buf, sizeof buf, "newmtl %s\nKa %.4f %.4f %.4f\nKd %.4f %.4f %.4f\nKs 0 0 0\nd 1\nillum 1\n\n",
                  token(mat.name).c_str(), 0.2 * r, 0.2 * g, 0.2 * b, r, g, b);
    out += buf;
  }
  return out;
}

}  // namespace caslayout::infer
