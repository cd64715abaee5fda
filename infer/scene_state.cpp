#include "infer/scene_state.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/var.h"
#include "data/augment.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "relation/sparse.h"
#include "relation/vae_model.h"

namespace caslayout::infer {

using diffusion::StageId;
using relation::Node;
using relation::NodeKind;

namespace {

[[noreturn]] void fail(const std::string& uid, const std::string& what) {
  throw InputError(SourceLoc{"", 0, 0, "sample " + uid}, what);
}

NodeKind node_kind(data::ElementKind k) {
  switch (k) {
    case data::ElementKind::Wall: return NodeKind::Wall;
    case data::ElementKind::Door: return NodeKind::Door;
    case data::ElementKind::Window: return NodeKind::Window;
  }
  return NodeKind::Wall;
}

void scale_into(const data::Bounds& b, const data::Obb& o, Slot* s) {
  s->size = b.scale_size(o);
  s->trans = b.scale_translation(o);
  s->rot = {static_cast<float>(std::cos(o.theta)), static_cast<float>(std::sin(o.theta))};
}

std::string class_list(const data::Vocab& v) {
  std::string s;
  for (size_t i = 0; i < v.classes.size(); ++i) s += (i ? ", " : "") + v.classes[i];
  return s;
}

int kind_index(NodeKind k) { return k == NodeKind::Wall ? 0 : k == NodeKind::Door ? 1 : 2; }

}  // namespace

ElementNodes element_nodes(const SceneState& sc) {
  std::vector<int> slot_of(sc.room.elements.size(), -1);
  for (size_t n = 0; n < sc.slots.size(); ++n)
    if (sc.slots[n].kind == SlotKind::Element) slot_of[static_cast<size_t>(sc.slots[n].elem)] = static_cast<int>(n);
  ElementNodes en;
  for (data::ElementKind k : {data::ElementKind::Wall, data::ElementKind::Door, data::ElementKind::Window}) {
    int count = 0;
    for (size_t e = 0; e < sc.room.elements.size(); ++e) {
      if (sc.room.elements[e].kind != k) continue;
      Node nd;
      nd.kind = node_kind(k);
      nd.label = data::element_kind_name(k);
      nd.id = nd.label + "_" + std::to_string(++count);
      nd.source = count - 1;
      en.by_kind[static_cast<size_t>(k)].push_back(static_cast<int>(en.nodes.size()));
      en.nodes.push_back(nd);
      en.slots.push_back(slot_of[e]);
    }
  }
  return en;
}

relation::VaeBatchSpec vae_spec(const ModelSet& ms) {
  return relation::vae_batch_spec(ms.vae().config(), ms.vocab(), ms.normalizer().elements);
}

namespace {

// The request's room without its objects: no floor plan, or its polygon checked and
// its walls (from the polygon when it lists none) and elements reduced to the slots.
data::Room scene_room(const ModelSet& ms, const SceneRequest& req) {
  if (!req.room.room_type.empty() && req.room.room_type != ms.room_type())
    fail(req.uid, "a " + req.room.room_type + " cannot be sampled with " + ms.room_type() + " models (" + ms.dir() + ")");
  data::Room room = req.room;
  room.objects.clear();
  room.room_type = ms.room_type();
  if (!req.floor_plan) {
    room.elements.clear();
    room.floor_polygon.clear();
    return room;
  }
  const std::string problem = data::polygon_problem(room.floor_polygon);
  if (!problem.empty()) fail(req.uid, "bad floor polygon: " + problem + " (or sample with --no-floor-plan)");
  bool walls = false;
  for (const auto& e : room.elements) walls |= e.kind == data::ElementKind::Wall;
  if (!walls) {
    // The training rooms list their walls (one per merged polygon edge).
    auto w = data::walls_from_polygon(data::merge_collinear(room.floor_polygon), room.ceiling);
    room.elements.insert(room.elements.begin(), w.begin(), w.end());
  }
  data::reduce_elements(room, ms.m_max());
  return room;
}

// Slot m + k for request object k: its class and the kept attributes, scaled.
void fill_object_slot(const ModelSet& ms, const SceneRequest& req, const PipelineOptions& opt, int k, Slot* slot) {
  const data::Vocab& vocab = ms.vocab();
  const bool s1 = opt.runs(StageId::Type), s2 = opt.runs(StageId::Property);
  const bool later_than_s2 = opt.runs(StageId::RelationLatent) || opt.runs(StageId::Box);
  const ObjectRequest& o = req.objects[static_cast<size_t>(k)];
  Slot& s = *slot;
  s.kind = SlotKind::Furniture;
  s.obj = k;
  s.keep = o.keep;
  const std::string where = "object " + std::to_string(k) + " (\"" + o.object.label + "\")";
  if (o.keep & kKeepType) {
    s.type = vocab.class_index(o.object.label);
    if (s.type < 0)
      fail(req.uid, where + ": unknown class for " + ms.room_type() + " models (classes: " + class_list(vocab) + ")");
  } else if (!s1) {
    fail(req.uid, where + ": the type stage is not run, so every object needs its class");
  }
  if (!(o.keep & kKeepSize) && !s2 && later_than_s2)
    fail(req.uid, where + ": the property stage is not run, so every object needs its size");
  const data::Obb& b = o.object.obb;
  for (double v : {b.cx, b.cy, b.cz, b.hx, b.hy, b.hz, b.theta})
    if (!std::isfinite(v)) fail(req.uid, where + ": non-finite box value");
  scale_into(ms.normalizer().furniture, b, &s);
  if (!(o.keep & kKeepSize)) s.size = {0, 0, 0};
  if (!(o.keep & kKeepPosition)) s.trans = {0, 0, 0};
  if (!(o.keep & kKeepRotation)) s.rot = {0, 0};
}

// The floor mask at the networks' resolution (all floor without a floor plan).
std::vector<float> floor_mask(const ModelSet& ms, const SceneRequest& req, const data::Room& room) {
  const int M = ms.mask_size();
  std::vector<float> floor(static_cast<size_t>(M) * M, 1.f);
  if (!req.floor_plan) return floor;
  data::Mask big = data::rasterize_floor(room.floor_polygon, ms.render_size(), ms.mask_extent());
  data::Mask small = ms.render_size() == M ? big : data::downsample_mask(big, M);
  for (size_t p = 0; p < floor.size(); ++p) floor[p] = small.pixels[p] ? 1.f : 0.f;
  return floor;
}

// A graph request's graph lists exactly the request's objects, and elements only with a floor plan.
void check_request_graph(const SceneRequest& req) {
  const relation::RelationGraph& g = *req.graph;
  const int n_obj = static_cast<int>(req.objects.size());
  if (g.num_furniture() != n_obj)
    fail(req.uid, "the graph lists " + std::to_string(g.num_furniture()) + " objects, the request " +
                      std::to_string(n_obj));
  for (const Node& nd : g.nodes) {
    if (nd.kind == NodeKind::Furniture) {
      if (nd.source < 0 || nd.source >= n_obj || req.objects[static_cast<size_t>(nd.source)].object.label != nd.label)
        fail(req.uid, "graph node " + nd.id + " does not match the request's objects");
      continue;
    }
    if (!req.floor_plan) fail(req.uid, "graph node " + nd.id + " names a building element, but there is no floor plan");
  }
}

}  // namespace

SceneState make_scene_state(const ModelSet& ms, const SceneRequest& req, const PipelineOptions& opt, uint64_t seed) {
  SceneState sc;
  sc.uid = req.uid;
  sc.req = &req;
  sc.seed = seed;
  const data::Vocab& vocab = ms.vocab();
  sc.room = scene_room(ms, req);
  const int N = ms.n_max(), m = static_cast<int>(sc.room.elements.size());
  const int n_obj = static_cast<int>(req.objects.size());
  if (m + n_obj > N)
    fail(req.uid, std::to_string(n_obj) + " objects and " + std::to_string(m) + " building elements exceed the " +
                      std::to_string(N) + " slots of the models");
  sc.slots.assign(static_cast<size_t>(N), Slot{});
  for (int e = 0; e < m; ++e) {
    Slot& s = sc.slots[static_cast<size_t>(e)];
    s.kind = SlotKind::Element;
    s.elem = e;
    s.type = vocab.element_type(sc.room.elements[static_cast<size_t>(e)].kind);
    scale_into(ms.normalizer().elements, sc.room.elements[static_cast<size_t>(e)].obb, &s);
  }
  for (int k = 0; k < n_obj; ++k) fill_object_slot(ms, req, opt, k, &sc.slots[static_cast<size_t>(m + k)]);
  const bool s1 = opt.runs(StageId::Type);
  for (int n = m + n_obj; n < N; ++n) {
    Slot& s = sc.slots[static_cast<size_t>(n)];
    s.kind = (s1 && req.add_objects) ? SlotKind::Free : SlotKind::Empty;
    s.type = vocab.none_type();
  }
  sc.floor = floor_mask(ms, req, sc.room);
  if (req.graph) check_request_graph(req);
  return sc;
}

void repack(SceneState& sc) {
  std::vector<Slot> el, listed, added;
  for (Slot& s : sc.slots) {
    if (s.kind == SlotKind::Element) el.push_back(s);
    else if (s.kind == SlotKind::Furniture) (s.obj >= 0 ? listed : added).push_back(s);
  }
  std::stable_sort(listed.begin(), listed.end(), [](const Slot& a, const Slot& b) { return a.obj < b.obj; });
  const size_t N = sc.slots.size();
  sc.slots.clear();
  for (auto* v : {&el, &listed, &added}) sc.slots.insert(sc.slots.end(), v->begin(), v->end());
  sc.slots.resize(N, Slot{});  // Free slots left over are padding now

}

namespace {

// A scene's graph as the VAE encodes it: the graph's objects (request objects
// 0..k-1), then the added ones, then every element of the room (as in training),
// the graph's element nodes mapped onto them. slots: each node's slot; from_graph:
// whether the node comes from the request's graph.
relation::RelationGraph vae_graph(const ModelSet& ms, const SceneState& sc, std::vector<int>* slots,
                                  std::vector<bool>* from_graph) {
  const relation::RelationGraph& g = *sc.req->graph;
  relation::RelationGraph out;
  out.room_uid = sc.uid;
  out.room_type = ms.room_type();
  std::vector<int> slot_of_obj(sc.req->objects.size(), -1);
  std::vector<int> added;
  for (size_t n = 0; n < sc.slots.size(); ++n) {
    const Slot& s = sc.slots[n];
    if (s.kind != SlotKind::Furniture) continue;
    if (s.obj >= 0) slot_of_obj[static_cast<size_t>(s.obj)] = static_cast<int>(n);
    else added.push_back(static_cast<int>(n));
  }
  std::vector<int> remap(g.nodes.size(), -1);
  for (size_t k = 0; k < g.nodes.size(); ++k) {
    const Node& nd = g.nodes[k];
    if (nd.kind != NodeKind::Furniture) continue;
    remap[k] = static_cast<int>(out.nodes.size());
    Node c = nd;
    c.source = static_cast<int>(out.nodes.size());
    out.nodes.push_back(c);
    slots->push_back(slot_of_obj[static_cast<size_t>(nd.source)]);
    from_graph->push_back(true);
  }
  for (int n : added) {
    Node c;
    c.kind = NodeKind::Furniture;
    c.label = ms.vocab().classes[static_cast<size_t>(sc.slots[static_cast<size_t>(n)].type)];
    c.id = c.label + "_added_" + std::to_string(out.nodes.size());
    c.source = static_cast<int>(out.nodes.size());
    out.nodes.push_back(c);
    slots->push_back(n);
    from_graph->push_back(false);
  }
  ElementNodes en = element_nodes(sc);
  const int base = static_cast<int>(out.nodes.size());
  for (size_t e = 0; e < en.nodes.size(); ++e) {
    out.nodes.push_back(en.nodes[e]);
    slots->push_back(en.slots[e]);
    from_graph->push_back(true);
  }
  for (size_t k = 0; k < g.nodes.size(); ++k) {
    const Node& nd = g.nodes[k];
    if (nd.kind == NodeKind::Furniture) continue;
    const auto& list = en.by_kind[static_cast<size_t>(kind_index(nd.kind))];
    if (nd.source < 0 || nd.source >= static_cast<int>(list.size()))
      fail(sc.uid, "the graph names " + nd.id + " but the room has " + std::to_string(list.size()) + " " +
                       relation::node_kind_name(nd.kind) + (list.size() == 1 ? "" : "s"));
    remap[k] = base + list[static_cast<size_t>(nd.source)];
  }
  for (const relation::RelationEdge& e : g.edges) {
    relation::RelationEdge c = e;
    c.subj = remap[static_cast<size_t>(e.subj)];
    c.ref = remap[static_cast<size_t>(e.ref)];
    out.edges.push_back(c);
  }
  out.sort_edges();
  return out;
}

}  // namespace

void encode_graph_latents(const ModelSet& ms, const std::vector<SceneState*>& batch, bool s3_runs) {
  std::vector<SceneState*> todo;
  for (SceneState* sc : batch)
    if (sc->req->graph && !sc->graph_encoded) todo.push_back(sc);
  if (todo.empty()) return;
  std::vector<relation::RelationGraph> graphs(todo.size());
  std::vector<std::vector<int>> slots(todo.size());
  std::vector<std::vector<bool>> from_graph(todo.size());
  for (size_t i = 0; i < todo.size(); ++i) graphs[i] = vae_graph(ms, *todo[i], &slots[i], &from_graph[i]);
  std::vector<relation::VaeRoom> rooms;
  for (size_t i = 0; i < todo.size(); ++i) rooms.push_back({&todo[i]->room, &graphs[i], slots[i]});
  NoGradGuard ng;
  relation::VaeBatch vb = relation::make_vae_batch(rooms, vae_spec(ms));
  relation::VaePosterior post = ms.vae().encode(vb);
  const Tensor& mu = post.mu.value();
  const int L = diffusion::kRelLatentDims;
  for (size_t i = 0; i < todo.size(); ++i) {
    SceneState& sc = *todo[i];
    for (size_t k = 0; k < slots[i].size(); ++k) {
      Slot& s = sc.slots[static_cast<size_t>(slots[i][k])];
      if (!from_graph[i][k] && s3_runs) continue;  // S3 generates the added objects' latents
      for (int l = 0; l < L; ++l)
        s.latent[static_cast<size_t>(l)] = mu[(static_cast<int64_t>(i) * vb.N + static_cast<int64_t>(k)) * L + l];
      s.latent_known = true;
    }
    sc.graph_encoded = true;
  }
}

relation::VaeBatch guidance_target(const ModelSet& ms, const std::vector<SceneState*>& batch,
                                   const relation::RelationExtractor* extractor, bool* any) {
  *any = false;
  for (SceneState* sc : batch) *any |= sc->req->guide_relations && !sc->req->graph;
  if (!*any) return {};
  CL_CHECK(extractor != nullptr, "completion guidance needs a relation extractor");
  const data::Vocab& vocab = ms.vocab();
  std::vector<relation::RelationGraph> graphs(batch.size());
  std::vector<std::vector<int>> slots(batch.size());
  std::vector<std::vector<float>> known(batch.size());
  for (size_t i = 0; i < batch.size(); ++i) {
    SceneState& sc = *batch[i];
    const bool guided = sc.req->guide_relations && !sc.req->graph;
    // The kept objects alone, with their exact boxes, give the relations to keep.
    data::Room partial = sc.room;
    std::vector<int> kept_slots, other_slots;
    for (size_t n = 0; n < sc.slots.size(); ++n) {
      const Slot& s = sc.slots[n];
      if (s.kind != SlotKind::Furniture) continue;
      if (guided && s.obj >= 0 && (s.keep & kKeepAll) == kKeepAll) {
        data::Object o = sc.req->objects[static_cast<size_t>(s.obj)].object;
        o.label = vocab.classes[static_cast<size_t>(s.type)];
        partial.objects.push_back(o);
        kept_slots.push_back(static_cast<int>(n));
      } else {
        other_slots.push_back(static_cast<int>(n));
      }
    }
    relation::RelationGraph& out = graphs[i];
    out.room_uid = sc.uid;
    out.room_type = ms.room_type();
    relation::RelationGraph g;
    if (guided) g = extractor->extract(partial, relation::GraphKind::Sparse);
    const int nf = static_cast<int>(kept_slots.size());
    for (int k = 0; k < nf; ++k) {
      Node nd = g.nodes[static_cast<size_t>(k)];
      out.nodes.push_back(nd);
      slots[i].push_back(kept_slots[static_cast<size_t>(k)]);
      known[i].push_back(1.f);
    }
    for (int n : other_slots) {
      Node c;
      c.kind = NodeKind::Furniture;
      c.label = vocab.classes[static_cast<size_t>(sc.slots[static_cast<size_t>(n)].type)];
      c.id = c.label + "_new_" + std::to_string(out.nodes.size());
      c.source = static_cast<int>(out.nodes.size());
      out.nodes.push_back(c);
      slots[i].push_back(n);
      known[i].push_back(0.f);
    }
    ElementNodes en = element_nodes(sc);
    const int shift = static_cast<int>(other_slots.size());
    for (size_t e = 0; e < en.nodes.size(); ++e) {
      out.nodes.push_back(en.nodes[e]);
      slots[i].push_back(en.slots[e]);
      known[i].push_back(guided ? 1.f : 0.f);
    }
    if (guided) {
      CL_CHECK(static_cast<int>(g.nodes.size()) == nf + static_cast<int>(en.nodes.size()), "guidance graph of ",
               sc.uid, ": ", g.nodes.size(), " nodes, expected ", nf + static_cast<int>(en.nodes.size()));
      for (const relation::RelationEdge& e : g.edges) {
        relation::RelationEdge c = e;
        if (c.subj >= nf) c.subj += shift;
        if (c.ref >= nf) c.ref += shift;
        out.edges.push_back(c);
      }
      out.sort_edges();
    }
  }
  std::vector<relation::VaeRoom> rooms;
  for (size_t i = 0; i < batch.size(); ++i) rooms.push_back({&batch[i]->room, &graphs[i], slots[i]});
  relation::VaeBatch vb = relation::make_vae_batch(rooms, vae_spec(ms));
  Tensor k = Tensor::zeros({vb.B, vb.N});
  for (size_t i = 0; i < batch.size(); ++i)
    for (size_t n = 0; n < known[i].size(); ++n) k[static_cast<int64_t>(i) * vb.N + static_cast<int64_t>(n)] = known[i][n];
  return relation::restrict_targets(vb, k);
}

data::Room decode_scene(const ModelSet& ms, const SceneState& sc) {
  data::Room out;
  out.uid = sc.uid;
  out.room_type = ms.room_type();
  out.floor_polygon = sc.room.floor_polygon;
  out.ceiling = sc.room.ceiling;
  out.elements = sc.room.elements;
  out.scene_type = sc.req->room.scene_type;
  const data::Vocab& vocab = ms.vocab();
  for (const Slot& s : sc.slots) {
    if (s.kind != SlotKind::Furniture) continue;
    data::Object o;
    const data::Object* given = s.obj >= 0 ? &sc.req->objects[static_cast<size_t>(s.obj)].object : nullptr;
    o.label = vocab.classes[static_cast<size_t>(s.type)];
    data::Obb gen;
    ms.normalizer().furniture.unscale(s.trans, s.size, &gen);
    data::Obb& b = o.obb;
    if (s.keep & kKeepSize) b.hx = given->obb.hx, b.hy = given->obb.hy, b.hz = given->obb.hz;
    else if (s.sized) b.hx = gen.hx, b.hy = gen.hy, b.hz = gen.hz;
    if (s.keep & kKeepPosition) b.cx = given->obb.cx, b.cy = given->obb.cy, b.cz = given->obb.cz;
    else if (s.placed) b.cx = gen.cx, b.cy = gen.cy, b.cz = gen.cz;
    if (s.keep & kKeepRotation) b.theta = given->obb.theta;
    else if (s.placed) b.theta = std::atan2(static_cast<double>(s.rot[1]), static_cast<double>(s.rot[0]));
    if (given && (s.keep & (kKeepType | kKeepSize)) == (kKeepType | kKeepSize)) o.jid = given->jid;
    out.objects.push_back(o);
  }
  return out;
}

}  // namespace caslayout::infer
