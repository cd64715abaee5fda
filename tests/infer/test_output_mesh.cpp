// Box-mesh exports: the OBJ has 8 vertices and 12 triangles per object box
// with materials defined in the MTL; the GLB parses back with our own minimal
// reader (header, 4-byte aligned JSON and BIN chunks, views and accessors in
// range, POSITION min/max equal to the data); every box triangle faces out.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "data/render.h"
#include "data/vocab.h"
#include "infer/mesh_export.h"
#include "tests/infer/test_output_util.h"

using namespace caslayout;
using namespace caslayout::infer;

namespace {

uint32_t u32(const std::vector<uint8_t>& b, size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<uint32_t>(b[at + 3]) << 24);
}

struct Glb {
  nlohmann::json doc;
  std::vector<uint8_t> bin;
};

// Minimal GLB reader: checks the container structure and returns the JSON
// and BIN chunk. Any violation fails the test with a message.
Glb parse_glb(const std::vector<uint8_t>& b) {
  Glb g;
  REQUIRE(b.size() >= 20);
  REQUIRE(u32(b, 0) == 0x46546C67u);  // "glTF"
  REQUIRE(u32(b, 4) == 2u);
  REQUIRE(u32(b, 8) == b.size());
  const uint32_t json_len = u32(b, 12);
  REQUIRE(u32(b, 16) == 0x4E4F534Au);  // "JSON"
  REQUIRE(json_len % 4 == 0);
  REQUIRE(20 + json_len <= b.size());
  g.doc = nlohmann::json::parse(b.begin() + 20, b.begin() + 20 + json_len);
  size_t at = 20 + json_len;
  if (at < b.size()) {
    REQUIRE(at + 8 <= b.size());
    const uint32_t bin_len = u32(b, at);
    REQUIRE(u32(b, at + 4) == 0x004E4942u);  // "BIN\0"
    REQUIRE(bin_len % 4 == 0);
    REQUIRE(at + 8 + bin_len == b.size());
    g.bin.assign(b.begin() + at + 8, b.end());
  }
  return g;
}

// Reads accessor `i` as floats (VEC3 float or SCALAR uint32 widened), checking its extent.
std::vector<double> read_accessor(const Glb& g, size_t i) {
  const auto& acc = g.doc.at("accessors").at(i);
  const auto& view = g.doc.at("bufferViews").at(acc.at("bufferView").get<size_t>());
  REQUIRE(view.at("buffer").get<int>() == 0);
  const size_t buf_len = g.doc.at("buffers").at(0).at("byteLength").get<size_t>();
  REQUIRE(buf_len <= g.bin.size());
  const size_t v_off = view.value("byteOffset", 0), v_len = view.at("byteLength").get<size_t>();
  REQUIRE(v_off + v_len <= buf_len);
  // A vertex view shared by several accessors must declare its stride (the Khronos validator's rule).
  if (view.value("target", 0) == 34962) CHECK(view.value("byteStride", 0) == 12);
  const int ct = acc.at("componentType").get<int>();
  REQUIRE((ct == 5126 || ct == 5125));
  const size_t ncomp = acc.at("type") == "VEC3" ? 3 : 1;
  const size_t a_off = acc.value("byteOffset", 0), count = acc.at("count").get<size_t>();
  REQUIRE(a_off % 4 == 0);
  REQUIRE((v_off + a_off) % 4 == 0);
  REQUIRE(a_off + count * ncomp * 4 <= v_len);
  std::vector<double> out(count * ncomp);
  for (size_t k = 0; k < out.size(); ++k) {
    const uint8_t* p = &g.bin[v_off + a_off + 4 * k];
    if (ct == 5126) {
      float f;
      std::memcpy(&f, p, 4);
      out[k] = f;
    } else {
      uint32_t u;
      std::memcpy(&u, p, 4);
      out[k] = u;
    }
  }
  return out;
}

std::array<double, 3> sub(const std::array<float, 3>& a, const std::array<float, 3>& b) {
  return {double(a[0]) - b[0], double(a[1]) - b[1], double(a[2]) - b[2]};
}

}  // namespace

TEST_CASE("room_box_mesh: one outward box per object, walls, openings and a floor", "[infer][output][mesh]") {
  data::Room r = test::l_bedroom();
  const data::Vocab& v = data::builtin_vocab("bedroom");
  SceneMesh m = room_box_mesh(r, v);
  // floor + 4 objects + 6 walls + door + window
  REQUIRE(m.parts.size() == 1 + 4 + 6 + 2);
  CHECK(m.parts[0].name == "floor");
  CHECK(m.parts[0].triangles.size() == 4);  // 6 corners
  std::set<std::string> names;
  for (const auto& p : m.parts) {
    names.insert(p.name);
    REQUIRE(p.material >= 0);
    REQUIRE(p.material < static_cast<int>(m.materials.size()));
    if (p.name == "floor") {
      for (const auto& t : p.triangles) {  // faces up (+y)
        auto n0 = sub(p.positions[t[1]], p.positions[t[0]]), n1 = sub(p.positions[t[2]], p.positions[t[0]]);
        CHECK(n0[2] * n1[0] - n0[0] * n1[2] > 0);
      }
      continue;
    }
    REQUIRE(p.positions.size() == 8);
    REQUIRE(p.triangles.size() == 12);
    std::array<double, 3> c = {0, 0, 0};
    for (const auto& q : p.positions)
      for (int k = 0; k < 3; ++k) c[k] += q[k] / 8.0;
    for (const auto& t : p.triangles) {
      auto e0 = sub(p.positions[t[1]], p.positions[t[0]]), e1 = sub(p.positions[t[2]], p.positions[t[0]]);
      std::array<double, 3> n = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2],
                                 e0[0] * e1[1] - e0[1] * e1[0]};
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += n[k] * ((p.positions[t[0]][k] + p.positions[t[1]][k] + p.positions[t[2]][k]) / 3.0 - c[k]);
      CHECK(dot > 0);
    }
  }
  CHECK(names.count("obj00_double_bed"));
  CHECK(names.count("door00"));
  CHECK(names.count("window00"));
  CHECK(names.count("wall05"));
  // The bed box: centre (X, height, Y) = (-0.9, 0.45, 0.4), extents 2 hx, 2 hz, 2 hy at yaw 0.
  const MeshPart* bed = nullptr;
  for (const auto& p : m.parts)
    if (p.name == "obj00_double_bed") bed = &p;
  REQUIRE(bed);
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (const auto& q : bed->positions)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], q[k]), hi[k] = std::max(hi[k], q[k]);
  CHECK(lo[0] == Approx(-1.85));
  CHECK(hi[0] == Approx(0.05));
  CHECK(lo[1] == Approx(0.0).margin(1e-6));
  CHECK(hi[1] == Approx(0.9));
  CHECK(lo[2] == Approx(-0.65));
  CHECK(hi[2] == Approx(1.45));
  // Walls lie outside the room edge (inner face on it); doors stick out 1 cm on both faces.
  // wall00 and door00 are on the edge Y = -1.5 whose inside is +Y; export z = Y.
  auto z_range = [&](const std::string& name) {
    for (const auto& p : m.parts)
      if (p.name == name) {
        float zlo = 1e9f, zhi = -1e9f;
        for (const auto& q : p.positions) zlo = std::min(zlo, q[2]), zhi = std::max(zhi, q[2]);
        return std::pair<float, float>{zlo, zhi};
      }
    FAIL("no part " << name);
    return std::pair<float, float>{0, 0};
  };
  CHECK(z_range("wall00").first == Approx(-1.6));
  CHECK(z_range("wall00").second == Approx(-1.5));
  CHECK(z_range("door00").first == Approx(-1.61));
  CHECK(z_range("door00").second == Approx(-1.49));
  // The bed's colour is its docs/design/metrics.md palette entry.
  CHECK(m.materials[bed->material].rgb == data::palette_color(v.class_index("double_bed"), v.num_classes()));
  // Without walls or floor only the boxes are left.
  MeshOptions bare;
  bare.floor = false;
  bare.walls = false;
  CHECK(room_box_mesh(r, v, bare).parts.size() == 4);
}

TEST_CASE("OBJ: 8 vertices and 12 triangles per box, materials from the MTL", "[infer][output][mesh]") {
  data::Room r = test::l_bedroom();
  SceneMesh m = room_box_mesh(r, data::builtin_vocab("bedroom"));
  std::string obj = mesh_to_obj(m, "room.mtl"), mtl = mesh_to_mtl(m);
  std::set<std::string> defined;
  {
    std::istringstream is(mtl);
    for (std::string line; std::getline(is, line);)
      if (line.rfind("newmtl ", 0) == 0) defined.insert(line.substr(7));
  }
  CHECK(defined.size() == m.materials.size());
  std::map<std::string, std::pair<int, int>> counts;  // object -> (vertices, faces)
  std::string cur;
  int total_v = 0;
  std::vector<long> face_idx;
  std::istringstream is(obj);
  bool has_mtllib = false;
  for (std::string line; std::getline(is, line);) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "mtllib") has_mtllib = (line == "mtllib room.mtl");
    if (tag == "o") ls >> cur;
    if (tag == "usemtl") {
      std::string name;
      ls >> name;
      CHECK(defined.count(name));
    }
    if (tag == "v") {
      double x, y, z;
      REQUIRE(static_cast<bool>(ls >> x >> y >> z));
      ++counts[cur].first, ++total_v;
    }
    if (tag == "f") {
      long a, b, c;
      REQUIRE(static_cast<bool>(ls >> a >> b >> c));
      face_idx.insert(face_idx.end(), {a, b, c});
      ++counts[cur].second;
    }
  }
  CHECK(has_mtllib);
  for (long i : face_idx) CHECK((i >= 1 && i <= total_v));
  int boxes = 0;
  for (const auto& [name, vf] : counts) {
    if (name == "floor") continue;
    INFO(name);
    CHECK(vf.first == 8);
    CHECK(vf.second == 12);
    ++boxes;
  }
  CHECK(boxes == 4 + 6 + 2);
}

TEST_CASE("GLB: valid container, accessors in range with exact min/max", "[infer][output][mesh]") {
  data::Room r = test::l_bedroom();
  r.objects[0].jid = "jid-of-the-bed";
  SceneMesh m = room_box_mesh(r, data::builtin_vocab("bedroom"));
  Glb g = parse_glb(mesh_to_glb(m));
  CHECK(g.doc.at("asset").at("version") == "2.0");
  const auto& nodes = g.doc.at("nodes");
  const auto& meshes = g.doc.at("meshes");
  REQUIRE(meshes.size() == m.parts.size());
  REQUIRE(nodes.size() == m.parts.size());
  CHECK(g.doc.at("scenes").at(0).at("nodes").size() == m.parts.size());
  CHECK(g.doc.at("materials").size() == m.materials.size());
  for (size_t i = 0; i < meshes.size(); ++i) {
    INFO(m.parts[i].name);
    const auto& prim = meshes[i].at("primitives").at(0);
    CHECK(prim.at("material").get<size_t>() == static_cast<size_t>(m.parts[i].material));
    size_t pa = prim.at("attributes").at("POSITION").get<size_t>(), ia = prim.at("indices").get<size_t>();
    auto pos = read_accessor(g, pa);
    auto idx = read_accessor(g, ia);
    const auto& acc = g.doc.at("accessors").at(pa);
    REQUIRE(pos.size() == 3 * m.parts[i].positions.size());
    REQUIRE(idx.size() == 3 * m.parts[i].triangles.size());
    for (size_t k = 0; k < 3; ++k) {
      double lo = 1e30, hi = -1e30;
      for (size_t q = k; q < pos.size(); q += 3) lo = std::min(lo, pos[q]), hi = std::max(hi, pos[q]);
      CHECK(acc.at("min").at(k).get<double>() == lo);
      CHECK(acc.at("max").at(k).get<double>() == hi);
    }
    for (size_t q = 0; q < pos.size(); ++q) CHECK(pos[q] == m.parts[i].positions[q / 3][q % 3]);
    for (double j : idx) CHECK(j < m.parts[i].positions.size());
    if (m.parts[i].name.rfind("obj", 0) == 0) {
      CHECK(pos.size() == 24);
      CHECK(idx.size() == 36);
    }
  }
  CHECK(nodes.at(1).at("extras").at("label") == "double_bed");
  CHECK(nodes.at(1).at("extras").at("jid") == "jid-of-the-bed");
  // An empty room is still a valid file (no zero-length buffers).
  data::Room empty;
  empty.uid = "empty";
  empty.room_type = "bedroom";
  const auto empty_bytes = mesh_to_glb(room_box_mesh(empty, data::builtin_vocab("bedroom")));
  data::write_file_atomic(test::scratch_dir("mesh_empty") + "/empty.glb", empty_bytes);  // for external validators
  Glb e = parse_glb(empty_bytes);
  CHECK(e.bin.empty());
  CHECK_FALSE(e.doc.contains("buffers"));
}
