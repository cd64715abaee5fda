#pragma once
// Diversity IoU (docs/design/metrics.md §10): how much whole layouts resemble each other.
// The scene IoU of layouts A and B matches objects of the same class greedily by
// nearest centre, then averages the box IoU over the matched pairs and the
// unmatched objects of both (which count 0): Σ IoU / (n_A + n_B − matched).
// Both box variants of §5 use the same matching.
//  - nearest reference: each generated layout against the reference layout with
//    the closest object list (L1 distance of class counts); among equally close
//    lists the most similar layout (highest AABB scene IoU) is taken, so the
//    number flags memorisation;
//  - within groups: mean over the pairs inside each group, then over groups
//    (e.g. samples of one room, or rooms with one object list).
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"

namespace caslayout::eval {

struct LayoutIou {
  double aabb = 0, obb = 0;
};
LayoutIou layout_iou(const data::Room& a, const data::Room& b);

struct DiversityTally {
  double aabb = 0, obb = 0;
  long items = 0;  // generated rooms (nearest) or groups (within)
  long pairs = 0;  // layout pairs scored
};

DiversityTally nearest_reference_iou(const std::vector<data::Room>& gen, const std::vector<data::Room>& ref,
                                     const data::Vocab& vocab);

using Groups = std::vector<std::vector<size_t>>;
DiversityTally within_group_iou(const std::vector<data::Room>& rooms, const Groups& groups);

// Rooms whose uids agree up to the last `sep` ("<source uid>#<k>"): groups of two
// or more only. Rooms without `sep` in their uid form no group.
Groups groups_by_source(const std::vector<data::Room>& rooms, const std::string& sep);
// Rooms with identical class counts: groups of two or more only.
Groups groups_by_object_list(const std::vector<data::Room>& rooms, const data::Vocab& vocab);

// The source uid of a generated room: the uid up to its last `sep`, or the uid.
std::string source_uid(const std::string& uid, const std::string& sep);

}  // namespace caslayout::eval
