#include "infer/sample_check.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <tuple>

#include "data/augment.h"

namespace caslayout::infer {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

bool finite_obb(const data::Obb& b) {
  for (double v : {b.cx, b.cy, b.cz, b.hx, b.hy, b.hz, b.theta})
    if (!std::isfinite(v)) return false;
  return true;
}

bool same_obb(const data::Obb& a, const data::Obb& b) {
  return a.cx == b.cx && a.cy == b.cy && a.cz == b.cz && a.hx == b.hx && a.hy == b.hy && a.hz == b.hz &&
         a.theta == b.theta;
}

std::string room_of(const std::string& uid) {
  const size_t hash = uid.rfind('#');
  return hash == std::string::npos ? uid : uid.substr(0, hash);
}

class Checker {
 public:
  Checker(const SampleCheckInput& in, SampleCheckReport* rep) : in_(in), rep_(rep) {}

  void fail(const std::string& uid, const std::string& what) { rep_->violations.push_back(uid + ": " + what); }

  // What every sample must satisfy, whatever the task.
  void common(const SceneRequest& q, const data::Room& s) {
    const int nodes = static_cast<int>(s.objects.size() + s.elements.size());
    if (static_cast<int>(s.objects.size()) > in_.n_max || nodes > in_.n_max)
      fail(q.uid, std::to_string(s.objects.size()) + " objects + " + std::to_string(s.elements.size()) +
                      " elements, more than the models' n_max = " + std::to_string(in_.n_max) + " slots");
    for (size_t i = 0; i < s.objects.size(); ++i) {
      const data::Object& o = s.objects[i];
      const std::string at = "object " + std::to_string(i) + " (" + o.label + ")";
      if (in_.vocab->class_index(o.label) < 0) fail(q.uid, at + ": not a class of the " + in_.vocab->room_type + " vocabulary");
      if (!finite_obb(o.obb)) fail(q.uid, at + ": a box value is NaN or infinite");
      if (!(o.obb.hx >= 0 && o.obb.hy >= 0 && o.obb.hz >= 0)) fail(q.uid, at + ": a negative half extent");
    }
    if (s.floor_polygon != q.room.floor_polygon && q.floor_plan) fail(q.uid, "the floor polygon changed");
    // The elements the pipeline sampled with: the request's, reduced to m_max as in training.
    data::Room want = q.room;
    if (!q.floor_plan) want.elements.clear();
    else if (in_.m_max > 0) data::reduce_elements(want, in_.m_max);
    bool same = want.elements.size() == s.elements.size();
    for (size_t i = 0; same && i < want.elements.size(); ++i)
      same = want.elements[i].kind == s.elements[i].kind && same_obb(want.elements[i].obb, s.elements[i].obb);
    if (!same)
      fail(q.uid, "the building elements changed (" + std::to_string(s.elements.size()) + " in the sample, " +
                      std::to_string(want.elements.size()) + " expected)");
  }

  // The request's kept attributes and object count.
  void kept(const SceneRequest& q, const data::Room& s) {
    const size_t want = q.objects.size();
    if (!q.add_objects && s.objects.size() != want)
      fail(q.uid, std::to_string(s.objects.size()) + " objects, the request fixes " + std::to_string(want));
    if (q.add_objects && s.objects.size() < want)
      fail(q.uid, std::to_string(s.objects.size()) + " objects, fewer than the " + std::to_string(want) + " requested");
    for (size_t i = 0; i < std::min(want, s.objects.size()); ++i) {
      const ObjectRequest& r = q.objects[i];
      const data::Object& o = s.objects[i];
      const std::string at = "object " + std::to_string(i) + " (" + r.object.label + ")";
      if (r.keep & kKeepType) {
        ++rep_->kept_values;
        if (o.label != r.object.label) fail(q.uid, at + ": class kept, but the sample has " + o.label);
      }
      if (r.keep & kKeepSize) {
        ++rep_->kept_values;
        if (o.obb.hx != r.object.obb.hx || o.obb.hy != r.object.obb.hy || o.obb.hz != r.object.obb.hz)
          fail(q.uid, at + ": size kept, but (" + num(o.obb.hx) + ", " + num(o.obb.hy) + ", " + num(o.obb.hz) +
                          ") != (" + num(r.object.obb.hx) + ", " + num(r.object.obb.hy) + ", " + num(r.object.obb.hz) +
                          ")");
      }
      if (r.keep & kKeepPosition) {
        ++rep_->kept_values;
        if (o.obb.cx != r.object.obb.cx || o.obb.cy != r.object.obb.cy || o.obb.cz != r.object.obb.cz)
          fail(q.uid, at + ": position kept, but it moved");
      }
      if (r.keep & kKeepRotation) {
        ++rep_->kept_values;
        if (o.obb.theta != r.object.obb.theta)
          fail(q.uid, at + ": rotation kept, but " + num(o.obb.theta) + " != " + num(r.object.obb.theta));
      }
    }
  }

  // The task's own promise, from the input room (not from the requests).
  void task(const SceneRequest& q, const data::Room& s, const data::Room& input) {
    if (in_.task == Task::Rearrange) {
      using Key = std::tuple<std::string, double, double, double>;
      auto keys = [](const data::Room& r) {
        std::vector<Key> k;
        for (const auto& o : r.objects) k.emplace_back(o.label, o.obb.hx, o.obb.hy, o.obb.hz);
        std::sort(k.begin(), k.end());
        return k;
      };
      if (keys(s) != keys(input)) fail(q.uid, "rearrange changed the room's multiset of (class, size)");
    } else if (in_.task == Task::Complete) {
      const size_t k = in_.keep_objects < 0 ? input.objects.size()
                                            : std::min(input.objects.size(), static_cast<size_t>(in_.keep_objects));
      if (s.objects.size() < k) {
        fail(q.uid, "complete lost given objects (" + std::to_string(s.objects.size()) + " < " + std::to_string(k) + ")");
        return;
      }
      for (size_t i = 0; i < k; ++i)
        if (s.objects[i].label != input.objects[i].label || !same_obb(s.objects[i].obb, input.objects[i].obb))
          fail(q.uid, "given object " + std::to_string(i) + " (" + input.objects[i].label + ") changed");
    }
  }

 private:
  const SampleCheckInput& in_;
  SampleCheckReport* rep_;
};

}  // namespace

SampleCheckReport check_samples(const SampleCheckInput& in) {
  SampleCheckReport rep;
  Checker c(in, &rep);
  std::map<std::string, const data::Room*> by_uid, input_by_uid;
  for (const auto& s : in.samples) {
    if (by_uid.count(s.uid)) rep.violations.push_back(s.uid + ": two samples with this uid");
    by_uid[s.uid] = &s;
  }
  for (const auto& r : in.inputs) input_by_uid[r.uid] = &r;
  std::map<std::string, bool> requested;
  for (const auto& q : in.requests) {
    requested[q.uid] = true;
    auto it = by_uid.find(q.uid);
    if (it == by_uid.end()) {
      c.fail(q.uid, "no sample written");
      continue;
    }
    const data::Room& s = *it->second;
    ++rep.samples;
    rep.objects += static_cast<int>(s.objects.size());
    c.common(q, s);
    c.kept(q, s);
    auto in_it = input_by_uid.find(room_of(q.uid));
    if (in_it != input_by_uid.end()) c.task(q, s, *in_it->second);
    else if (in.task == Task::Rearrange || in.task == Task::Complete) c.fail(q.uid, "no input room " + room_of(q.uid));
  }
  for (const auto& s : in.samples)
    if (!requested.count(s.uid)) rep.violations.push_back(s.uid + ": a sample no request asked for");
  return rep;
}

}  // namespace caslayout::infer
