#pragma once
// Invariants of sampled rooms, checked on what `caslayout sample` wrote (issue #8):
//  - every sample: at most n_max nodes (objects + elements) and so at most n_max
//    objects, every object of a furniture class of the vocabulary, every box value
//    finite with non-negative half extents, the floor polygon and the elements of its
//    request unchanged;
//  - per the task's requests (infer/tasks.h, make_requests): every kept attribute of a
//    requested object equal bit for bit (type = label, size = half extents, position =
//    centre, rotation = angle), the object count equal when no objects may be added and
//    at least the requested count otherwise;
//  - and, independently of the requests, from the input rooms: rearrange keeps the
//    room's multiset of (class, size) exactly; complete keeps its first K objects (class
//    and box) exactly.
// `caslayout sample check` runs this on an output folder.
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/vocab.h"
#include "infer/scene_request.h"
#include "infer/tasks.h"

namespace caslayout::infer {

struct SampleCheckInput {
  Task task = Task::Generate;
  const data::Vocab* vocab = nullptr;
  int n_max = 0;
  int m_max = 0;  // elements are reduced to this as the sampler did (0 = not reduced)
  std::vector<SceneRequest> requests;  // what the run asked for (make_requests)
  std::vector<data::Room> inputs;      // the rooms the requests came from (after the fit filter)
  int keep_objects = -1;               // complete: K (-1 = all)
  // The samples by uid; a request without a sample is a violation.
  std::vector<data::Room> samples;
};

struct SampleCheckReport {
  int samples = 0, objects = 0;
  int kept_values = 0;  // kept attributes compared (each of label / size / position / rotation counts once)
  std::vector<std::string> violations;  // "<uid>: what", in request order
  bool ok() const { return violations.empty(); }
};

SampleCheckReport check_samples(const SampleCheckInput& in);

}  // namespace caslayout::infer
