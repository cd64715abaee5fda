// Binary glTF 2.0 for a SceneMesh (see mesh_export.h). Layout of the file:
// 12-byte header (magic "glTF", version 2, total length), a JSON chunk padded
// with spaces to 4 bytes, a BIN chunk padded with zeros. The BIN buffer holds
// every part's positions (float32 VEC3), then every part's indices (uint32),
// in two buffer views; each part has its own pair of accessors.
#include <cmath>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "infer/mesh_export.h"

namespace caslayout::infer {

namespace {

using nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126, kUint32 = 5125, kArrayBuffer = 34962, kElementArrayBuffer = 34963, kTriangles = 4;

void put_u32(std::vector<uint8_t>* out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out->push_back(static_cast<uint8_t>(v >> (8 * k)));
}

template <typename T>
void put_raw(std::vector<uint8_t>* out, const T& v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // the host is little-endian (x86-64), as glTF requires
  out->insert(out->end(), b, b + sizeof(T));
}

// baseColorFactor is linear RGB; the palette is sRGB.
double srgb_to_linear(uint8_t c) {
  double x = c / 255.0;
  return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
}

}  // namespace

// Over 80 lines on purpose: the GLB container in file order (binary buffer, then the
// glTF JSON of accessors, buffer views, meshes and nodes that index it, then the header
// and the two chunks).
std::vector<uint8_t> mesh_to_glb(const SceneMesh& m) {
  std::vector<uint8_t> bin;
  for (const auto& p : m.parts)
    for (const auto& v : p.positions)
      for (float x : v) put_raw(&bin, x);
  const size_t pos_bytes = bin.size();
  for (const auto& p : m.parts)
    for (const auto& t : p.triangles)
      for (uint32_t i : t) put_raw(&bin, i);
  const size_t idx_bytes = bin.size() - pos_bytes;

  json doc = json::object();
  doc["asset"] = {{"version", "2.0"}, {"generator", "caslayout"}};
  doc["scene"] = 0;
  json materials = json::array();
  for (const auto& mat : m.materials)
    materials.push_back({{"name", mat.name},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor",
                            {srgb_to_linear(mat.rgb[0]), srgb_to_linear(mat.rgb[1]), srgb_to_linear(mat.rgb[2]), 1.0}},
                           {"metallicFactor", 0.0},
                           {"roughnessFactor", 0.9}}}});
  json accessors = json::array(), meshes = json::array(), nodes = json::array(), scene_nodes = json::array();
  size_t pos_off = 0, idx_off = 0;
  for (size_t i = 0; i < m.parts.size(); ++i) {
    const auto& p = m.parts[i];
    std::array<float, 3> lo, hi;
    lo.fill(std::numeric_limits<float>::infinity());
    hi.fill(-std::numeric_limits<float>::infinity());
    for (const auto& v : p.positions)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
    const int acc_pos = static_cast<int>(accessors.size());
    accessors.push_back({{"bufferView", 0},
                         {"byteOffset", pos_off},
                         {"componentType", kFloat},
                         {"count", p.positions.size()},
                         {"type", "VEC3"},
                         {"min", {lo[0], lo[1], lo[2]}},
                         {"max", {hi[0], hi[1], hi[2]}}});
    accessors.push_back({{"bufferView", 1},
                         {"byteOffset", idx_off},
                         {"componentType", kUint32},
                         {"count", 3 * p.triangles.size()},
                         {"type", "SCALAR"}});
    pos_off += p.positions.size() * 12;
    idx_off += p.triangles.size() * 12;
    meshes.push_back({{"name", p.name},
                      {"primitives",
                       {{{"attributes", {{"POSITION", acc_pos}}},
                         {"indices", acc_pos + 1},
                         {"material", p.material},
                         {"mode", kTriangles}}}}});
    json node = {{"name", p.name}, {"mesh", i}};
    if (!p.label.empty()) {
      node["extras"] = {{"label", p.label}};
      if (!p.jid.empty()) node["extras"]["jid"] = p.jid;
    }
    nodes.push_back(node);
    scene_nodes.push_back(i);
  }
  doc["scenes"] = {{{"name", m.name}, {"nodes", scene_nodes}}};
  doc["nodes"] = nodes;
  doc["meshes"] = meshes;
  doc["materials"] = materials;
  doc["accessors"] = accessors;
  doc["bufferViews"] = {
      // byteStride is required when several vertex accessors share one view (glTF 2.0 §3.6.2.4).
      {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", pos_bytes}, {"byteStride", 12}, {"target", kArrayBuffer}},
      {{"buffer", 0}, {"byteOffset", pos_bytes}, {"byteLength", idx_bytes}, {"target", kElementArrayBuffer}}};
  doc["buffers"] = {{{"byteLength", bin.size()}}};
  if (m.parts.empty()) {
    // glTF forbids zero-length buffers, views and accessors: an empty room is a scene without nodes.
    for (const char* k : {"nodes", "meshes", "accessors", "bufferViews", "buffers"}) doc.erase(k);
    doc["scenes"][0].erase("nodes");
    if (m.materials.empty()) doc.erase("materials");
  }

  std::string js = doc.dump();
  while (js.size() % 4) js += ' ';
  while (bin.size() % 4) bin.push_back(0);  // already aligned (4-byte elements); kept for safety
  const bool has_bin = !m.parts.empty();
  const uint32_t total = 12 + 8 + static_cast<uint32_t>(js.size()) + (has_bin ? 8 + static_cast<uint32_t>(bin.size()) : 0);
  std::vector<uint8_t> out;
  out.reserve(total);
  put_u32(&out, kGlbMagic);
  put_u32(&out, 2);
  put_u32(&out, total);
  put_u32(&out, static_cast<uint32_t>(js.size()));
  put_u32(&out, kChunkJson);
  out.insert(out.end(), js.begin(), js.end());
  if (has_bin) {
    put_u32(&out, static_cast<uint32_t>(bin.size()));
    put_u32(&out, kChunkBin);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

}  // namespace caslayout::infer
