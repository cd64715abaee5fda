#pragma once
// Graph-conditioned sampling, after the networks: two deterministic steps that
// turn the request graph's edges into geometry the extractor (docs/design/relations.md §3-§4)
// will read back.
//  - Symmetric ties (after S2): for every symmetry edge whose two objects both
//    have a generated size, the subject takes the reference's size and feature
//    codes. docs/design/relations.md §3.4 asks for equal sizes (< 0.05 m) and the same model;
//    S2 samples each object's size on its own, so without the tie a symmetric pair
//    is ~never symmetric, whatever S4 does.
//  - Relation refinement (after S4, metric room coordinates): the furniture's
//    ground position, yaw and, where an above/under or symmetry edge needs it,
//    height are moved to minimise a sum of squared hinges, one per edge, written on
//    the extractor's own quantities (relation/extract_geometry.h) with margins
//    inside each threshold, plus a pull back to the sampled pose and penalties on
//    new footprint overlaps and on corners leaving the floor polygon. Then moves
//    judged on the extractor's exact labels (one object, or a reference with the
//    objects referring to it) that never lower the number of edges met. The whole
//    run is repeated with other object orders and the best kept. Kept
//    positions / rotations (KeepBits) never move. The result is kept only if the
//    re-extracted graph meets more of the request's edges than the sampled layout.
#include <array>
#include <cstdint>
#include <vector>

#include "data/layout.h"
#include "infer/scene_request.h"
#include "relation/extract.h"
#include "relation/relations.h"

namespace caslayout::infer {

// For each request object k, the object whose size and feature codes it takes
// after S2, or -1 (it keeps its own). Objects joined by symmetry edges of g form
// groups (union-find over the edges in g's sorted order, the reference's root
// becoming the root of the subject's group, so a single pair takes the reference's
// property); every other member takes the root's. An edge is used only when both
// nodes are furniture of the same class and neither object keeps its size.
// Furniture node n stands for request object g.nodes[n].source.
std::vector<int> symmetry_tie_sources(const relation::RelationGraph& g,
                                      const std::vector<ObjectRequest>& objects);

// The member of a symmetric tie group whose size every member takes: the one
// nearest (squared distance) to the per-axis median of the sizes; the earliest on
// a tie, so of a pair the first. Requires at least one size.
int size_medoid(const std::vector<std::array<float, 3>>& sizes);

struct RefineOptions {
  int steps = 40;            // sweeps over the movable objects (0 = off)
  // Hinge targets sit this far inside each metric threshold (at most 40 % of the
  // edge-alignment and z_bot tolerances). 0.05 met the most edges of 0.01-0.08 on
  // sampled rooms: the other objects keep moving after an edge first holds.
  double margin_m = 0.05;
  double margin_deg = 1.5;   // ... and this far inside each angular one
  // Try the discrete moves (relation_refine.cpp, Problem::jump) every this many
  // sweeps (0 = never). 2 met 5-12 % more living/dining-room edges than 10, at ~1.2x
  // the time (docs/inference.md).
  int jump_every = 2;
  double proximity = 0.01;   // weight of the squared displacement from the sampled pose
  // Weight of footprint overlap (m, squared) beyond the sampled layout's, for pairs
  // not asked to stack. 0.1 after measuring 0, 0.1, 0.3, 1 on bedrooms
  // (docs/inference.md): at 1 it blocks most moves the edges need.
  double overlap = 0.1;
  // Weight of corners further outside the floor polygon than sampled. Off by
  // default: ~70 % of the sampled objects are already partly outside, and at 0.1
  // the term met 17 fewer of 241 bedroom edges for 2.3 points of R_out.
  double floor = 0.0;
  // After the sweeps, at most this many rounds of moves judged on the extractor's
  // own labels (Problem::polish; 0 = none): each object takes the candidate pose
  // meeting the most of its edges. 15 rounds leave nothing to move on 66 living
  // rooms; without them living-room compliance was 75.6 %, with them 86.2 %.
  int polish_rounds = 15;
  // Per polish move, the best this-many candidate poses are expanded once more,
  // so that one move can meet two edges (a side of the table, then the band to
  // the wall). 4: +1.6 points on living rooms at ~2x the polish time; 12: +0.5 more.
  int polish_branch = 4;
  // Polish also shifts each reference together with the objects referring to it
  // (a table with its chairs) towards the wall bands its members ask for.
  bool group_moves = true;
  bool group_turns = true;  // ... and turns the group by 90/180/270 degrees first
  // Polish also tries the whole layout turned and centred on the floor as one body.
  bool layout_moves = true;
  // Whole refinements from the sampled layout, each visiting the objects in another
  // (seeded) order; the one meeting the most edges is kept. Living rooms, 66 test
  // rooms: 1 run 88.4 %, 3: 91.7 %, 6: 92.6 %, 10: 93.2 % of the edges; on the 20
  // first dining rooms 10 runs lift wall distance from 85.2 to 87.2 % over 6. The
  // time grows about linearly (~0.6 s per living or dining room at 10).
  int restarts = 10;
};

struct RefineStats {
  int edges = 0;                             // request-graph edges scored
  int satisfied_before = 0, satisfied_after = 0;  // after = before when not applied
  int sweeps = 0;                            // sweeps run, summed over the restarts
  bool applied = false;                      // the refined poses were kept
  double seconds = 0;
};

// Refines `layout` in place towards graph g. Furniture node n of g stands for
// layout->objects[g.nodes[n].source] (as in relation::score_compliance); element
// nodes for the layout's walls / doors / windows. keep[k] holds the KeepBits of
// object k (missing entries = nothing kept). Objects whose position is kept keep
// cx, cy, cz; whose rotation is kept, theta; bit for bit. Sizes never change.
// A layout that already meets every edge is returned untouched.
// Throws InputError when g does not match the layout (score_compliance's checks).
RefineStats refine_layout(const relation::RelationGraph& g, const std::vector<uint8_t>& keep,
                          const relation::RelationExtractor& extractor, const RefineOptions& opt,
                          data::Room* layout);

// The refinement energy of a layout against g, for tests and diagnostics: the sum
// of the edge hinges only (no proximity, overlap or floor terms), with the margins
// of opt. Zero means every edge holds with its margin.
double relation_energy(const relation::RelationGraph& g, const data::Room& layout,
                       const relation::RelationExtractor& extractor, const RefineOptions& opt);

}  // namespace caslayout::infer
