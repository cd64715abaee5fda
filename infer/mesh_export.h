#pragma once
// Box-mesh export of a room for Blender / MeshLab / any glTF viewer: one
// coloured box per object (8 vertices, 12 triangles), walls as thin boxes
// behind each wall segment, doors and windows as slightly thicker boxes that
// poke through both faces of their wall, and the floor polygon as a flat
// surface. Colours: the class palette of docs/design/metrics.md §1 (data::palette_color),
// walls / doors / windows as in the top-down render (data/render.h).
//
// Frame: y up, metres, the ATISS convention of the room JSON: a vertex is
// (X, height, Y) for ground (X, Y) = 3D-FRONT (x, z). Triangles wind
// counter-clockwise seen from outside (outward normals), as OBJ and glTF expect.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::infer {

struct MeshMaterial {
  std::string name;            // "cls_double_bed", "wall", "door", "window", "floor"
  std::array<uint8_t, 3> rgb;  // sRGB 8-bit
};

struct MeshPart {
  std::string name;      // "obj03_double_bed", "wall02", "door00", "floor"
  int material = 0;      // index into SceneMesh::materials
  std::string label;     // object class ("" for walls, openings and the floor)
  std::string jid;       // 3D-FUTURE model id when known
  std::vector<std::array<float, 3>> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into positions
};

struct SceneMesh {
  std::string name;  // room uid
  std::vector<MeshMaterial> materials;
  std::vector<MeshPart> parts;
};

struct MeshOptions {
  bool floor = true;
  bool walls = true;              // walls, doors and windows
  double wall_thickness = 0.10;   // metres, laid outside the wall line so the inner face is the room edge
  double opening_overhang = 0.01; // doors / windows stick out this far on both wall faces
};

// Walls come from the room's wall elements, or from its floor polygon
// (ceiling height) when it has none. Objects whose class is not in `vocab`
// get magenta (as in the render).
SceneMesh room_box_mesh(const data::Room& room, const data::Vocab& vocab, const MeshOptions& opt = {});

// Wavefront OBJ text referring to `mtl_file` (a file name beside it), and the
// MTL text with one material per SceneMesh material (Kd = sRGB / 255).
std::string mesh_to_obj(const SceneMesh& m, const std::string& mtl_file);
std::string mesh_to_mtl(const SceneMesh& m);

// Binary glTF 2.0: one mesh and one node per part (node extras carry label and
// jid), one material per SceneMesh material (baseColorFactor in linear RGB),
// POSITION accessors with min/max, uint32 indices, a JSON chunk padded with
// spaces and a BIN chunk padded with zeros to 4 bytes.
std::vector<uint8_t> mesh_to_glb(const SceneMesh& m);

}  // namespace caslayout::infer
