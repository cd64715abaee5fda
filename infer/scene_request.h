#pragma once
// What one sample of the cascade is asked for: the room (floor plan and building
// elements, or none), the objects it must contain with the attributes that are kept
// exactly, whether more objects may be added, and optionally a relation graph.
// The tasks (infer/tasks.h) fill these; the pipeline (infer/pipeline.h) samples them.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "data/layout.h"
#include "relation/relations.h"

namespace caslayout::infer {

// Attributes of a given object that the sampler keeps (held clean, copied exactly).
enum KeepBits : uint8_t {
  kKeepType = 1,
  kKeepSize = 2,
  kKeepPosition = 4,
  kKeepRotation = 8,
  kKeepAll = 15,
};

struct ObjectRequest {
  data::Object object;  // label (required when the type is kept) and OBB (read where kept)
  uint8_t keep = 0;     // KeepBits
};

struct SceneRequest {
  std::string uid;  // the sample's uid, "<room uid>#<k>"
  // Floor polygon, ceiling and building elements (room.objects is ignored: see objects).
  data::Room room;
  bool floor_plan = true;  // false: no elements, an all-ones floor mask (the no-floor-plan variant)
  std::vector<ObjectRequest> objects;  // in output order; the first objects of the sample
  bool add_objects = true;             // S1 may place further objects in free slots
  // Completion: guide S3 with the relation-CE gradient towards the relations the
  // given objects (all attributes kept) have among themselves and with the elements.
  bool guide_relations = false;
  // Graph-conditioned: furniture node k stands for objects[k]; element nodes name the
  // room's k-th wall/door/window. Relation latents come from the VAE encoder.
  std::shared_ptr<const relation::RelationGraph> graph;
};

}  // namespace caslayout::infer
