// The model set loader and the cascaded pipeline on the tiny shipped model set.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "core/checkpoint_io.h"
#include "core/error.h"
#include "data/polygon.h"
#include "infer/pipeline.h"
#include "infer/tasks.h"
#include "tests/infer/test_pipeline_util.h"
#include "tests/test_util.h"

using namespace caslayout;
using namespace caslayout::infer;
using diffusion::StageId;
namespace fs = std::filesystem;

namespace {

// Rewrites a checkpoint with an edited header and/or one tensor replaced.
void rewrite(const std::string& path, const std::function<void(nlohmann::json&)>& edit_meta,
             const std::string& reshape_tensor = "") {
  CheckpointWriter w;
  {
    CheckpointReader r(path);
    w.meta() = r.meta();
    for (const auto& e : r.entries()) {
      Tensor t = r.read(e.name);
      if (e.name == reshape_tensor) t = Tensor::zeros({t.numel() + 1});
      w.add(e.name, t);
    }
  }
  edit_meta(w.meta());
  w.write(path);
}

void expect_valid(const std::vector<data::Room>& rooms, const ModelSet& ms) {
  for (const auto& r : rooms) {
    REQUIRE(static_cast<int>(r.objects.size()) <= ms.n_max());
    for (const auto& o : r.objects) {
      REQUIRE(ms.vocab().class_index(o.label) >= 0);
      for (double v : {o.obb.cx, o.obb.cy, o.obb.cz, o.obb.hx, o.obb.hy, o.obb.hz, o.obb.theta})
        REQUIRE(std::isfinite(v));
      REQUIRE(o.obb.hx >= 0);
      REQUIRE(o.obb.hy >= 0);
      REQUIRE(o.obb.hz >= 0);
    }
  }
}

PipelineOptions fast_options(const std::string& sampler = "unipc", int steps = 6) {
  PipelineOptions opt;
  opt.sampler = diffusion::sampler_preset(sampler);
  opt.sampler.num_steps = steps;
  opt.seed = 3;
  opt.batch = 4;
  return opt;
}

}  // namespace

TEST_CASE("model set: the trainer's output folder rebuilds every network", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  for (StageId id : diffusion::all_stages()) REQUIRE(ms.has(id));
  REQUIRE(ms.has_vae());
  CHECK(ms.room_type() == "bedroom");
  CHECK(ms.vocab().num_node_types() == 25);
  CHECK(ms.n_max() == ms.max_furniture() + ms.m_max());
  CHECK(ms.latent_stats().std.size() == 32);
  CHECK(ms.stage(StageId::Box).path.find("cotrain") != std::string::npos);
}

TEST_CASE("model set: bad folders and files are InputErrors naming the file", "[infer]") {
  SECTION("not a folder") {
    CHECK(error_of([] { ModelSet::load("/nonexistent/models"); }).find("/nonexistent/models") != std::string::npos);
  }
  SECTION("missing stage file") {
    std::string d = testing::tiny_set_copy("missing");
    fs::remove(d + "/type/model.ckpt");
    LoadModelsOptions lo;
    lo.required = {StageId::Type};
    std::string e = error_of([&] { ModelSet::load(d, lo); });
    CHECK(e.find("type/model.ckpt") != std::string::npos);
    CHECK(e.find("missing model file") != std::string::npos);
    // Not required: the other stages still load, and asking for it names the file.
    auto ms = ModelSet::load(d);
    CHECK(!ms->has(StageId::Type));
    CHECK(error_of([&] { ms->stage(StageId::Type); }).find("type/model.ckpt") != std::string::npos);
  }
  SECTION("checkpoint of the wrong stage") {
    std::string d = testing::tiny_set_copy("wrong_stage");
    fs::copy_file(d + "/property/model.ckpt", d + "/type/model.ckpt", fs::copy_options::overwrite_existing);
    std::string e = error_of([&] { ModelSet::load(d); });
    CHECK(e.find("type/model.ckpt") != std::string::npos);
    CHECK(e.find("\"property\"") != std::string::npos);
  }
  SECTION("another vocabulary") {
    std::string d = testing::tiny_set_copy("vocab");
    rewrite(d + "/property/model.ckpt", [](nlohmann::json& m) { m["data"]["vocab"]["classes"][0] = "throne"; });
    std::string e = error_of([&] { ModelSet::load(d); });
    CHECK(e.find("property/model.ckpt") != std::string::npos);
    CHECK(e.find("vocab") != std::string::npos);
  }
  SECTION("another room type") {
    std::string d = testing::tiny_set_copy("room_type");
    rewrite(d + "/relation_latent/model.ckpt", [](nlohmann::json& m) { m["data"]["vocab"]["room_type"] = "livingroom"; });
    CHECK(error_of([&] { ModelSet::load(d); }).find("relation_latent/model.ckpt") != std::string::npos);
  }
  SECTION("a tensor of the wrong shape") {
    std::string d = testing::tiny_set_copy("shape");
    rewrite(d + "/type/model.ckpt", [](nlohmann::json&) {}, "model.denoiser.project.weight");
    std::string e = error_of([&] { ModelSet::load(d); });
    CHECK(e.find("type/model.ckpt") != std::string::npos);
    CHECK(e.find("project.weight") != std::string::npos);
  }
  SECTION("a header field of the wrong type is bad input naming the file, the field and the type expected") {
    std::string d = testing::tiny_set_copy("field_type");
    rewrite(d + "/type/model.ckpt", [](nlohmann::json& m) { m["task_header"]["stage"] = 3; });
    std::string e = error_of([&] { ModelSet::load(d); });
    CHECK(e.find("type/model.ckpt") != std::string::npos);
    CHECK(e.find("/task_header/stage") != std::string::npos);
    CHECK(e.find("expected a string") != std::string::npos);
  }
  SECTION("not a training checkpoint") {
    std::string d = testing::tiny_set_copy("format");
    rewrite(d + "/cotrain/model.ckpt", [](nlohmann::json& m) { m["format"] = "something-else"; });
    CHECK(error_of([&] { ModelSet::load(d); }).find("cotrain/model.ckpt") != std::string::npos);
  }
}

TEST_CASE("pipeline: generate never exceeds the slots, emits known classes and finite boxes", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.task = Task::Generate;
  ti.rooms = testing::sample_bedrooms("test", 3);
  ti.samples_per_room = 2;
  auto req = make_requests(ti);
  PipelineResult res = run_pipeline(ms, req, fast_options());
  REQUIRE(res.rooms.size() == 6);
  expect_valid(res.rooms, ms);
  CHECK(res.rooms[0].uid == ti.rooms[0].uid + "#0");
  CHECK(res.rooms[1].uid == ti.rooms[0].uid + "#1");
  REQUIRE(res.timings.size() == 4);
  for (const auto& t : res.timings) CHECK(t.scenes == 6);
  // The building elements and the floor plan come through unchanged.
  CHECK(res.rooms[0].floor_polygon == ti.rooms[0].floor_polygon);
  CHECK(res.rooms[0].elements.size() == ti.rooms[0].elements.size());
}

TEST_CASE("pipeline: every sampler preset runs", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 1);
  auto req = make_requests(ti);
  for (const char* s : {"ddpm", "ddim", "dpm++2m", "dpm++3m", "unipc"}) {
    INFO(s);
    PipelineResult res = run_pipeline(ms, req, fast_options(s, 8));
    expect_valid(res.rooms, ms);
  }
}

TEST_CASE("pipeline: the same seed gives the same samples, another seed others", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 2);
  auto req = make_requests(ti);
  PipelineOptions a = fast_options();
  auto r1 = run_pipeline(ms, req, a), r2 = run_pipeline(ms, req, a);
  a.seed = 4;
  auto r3 = run_pipeline(ms, req, a);
  auto json = [](const std::vector<data::Room>& rs) {
    std::string s;
    for (const auto& r : rs)
      for (const auto& o : r.objects) s += o.label + std::to_string(o.obb.cx) + std::to_string(o.obb.hx) + ";";
    return s;
  };
  CHECK(json(r1.rooms) == json(r2.rooms));
  CHECK(json(r1.rooms) != json(r3.rooms));
}

TEST_CASE("pipeline: without a floor plan there are no elements and the mask is all floor", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  data::Room r;
  r.uid = "no_floor_plan";
  ti.rooms = {r};
  ti.floor_plan = false;
  ti.samples_per_room = 3;
  auto res = run_pipeline(ms, make_requests(ti), fast_options());
  REQUIRE(res.rooms.size() == 3);
  expect_valid(res.rooms, ms);
  for (const auto& s : res.rooms) {
    CHECK(s.elements.empty());
    CHECK(s.floor_polygon.empty());
  }
}

TEST_CASE("pipeline: a contiguous subset of stages", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 2);
  auto req = make_requests(ti);
  PipelineOptions opt = fast_options();
  opt.last = StageId::Property;  // types and sizes only
  auto res = run_pipeline(ms, req, opt);
  REQUIRE(res.timings.size() == 2);
  for (const auto& r : res.rooms)
    for (const auto& o : r.objects) {
      CHECK(o.obb.cx == 0.0);
      CHECK(o.obb.hx > 0.0);
    }
  // Starting after S2 needs every object's class and size.
  SceneRequest r;
  r.uid = "y#0";
  r.room = ti.rooms[0];
  data::Object o;
  o.label = "double_bed";
  r.objects.push_back({o, kKeepType});
  opt.first = StageId::RelationLatent;
  opt.last = StageId::Box;
  CHECK(error_of([&] { run_pipeline(ms, {r}, opt); }).find("needs its size") != std::string::npos);
  r.objects[0].keep = 0;
  CHECK(error_of([&] { run_pipeline(ms, {r}, opt); }).find("needs its class") != std::string::npos);
}

TEST_CASE("pipeline: requests that do not fit are InputErrors before sampling", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  SceneRequest r;
  r.uid = "x#0";
  r.room = testing::sample_bedrooms("test", 1)[0];
  SECTION("a polygon with fewer than 3 points") {
    r.room.floor_polygon.resize(2);
    CHECK(error_of([&] { run_pipeline(ms, {r}, fast_options()); }).find("polygon") != std::string::npos);
  }
  SECTION("an unknown class") {
    data::Object o;
    o.label = "throne";
    r.objects.push_back({o, kKeepType});
    std::string e = error_of([&] { run_pipeline(ms, {r}, fast_options()); });
    CHECK(e.find("throne") != std::string::npos);
    CHECK(e.find("x#0") != std::string::npos);
  }
  SECTION("more objects than slots") {
    data::Object o;
    o.label = "nightstand";
    o.obb.hx = o.obb.hy = o.obb.hz = 0.2;
    for (int k = 0; k < ms.n_max(); ++k) r.objects.push_back({o, kKeepAll});
    CHECK(error_of([&] { run_pipeline(ms, {r}, fast_options()); }).find("slots") != std::string::npos);
  }
  SECTION("a room of another type") {
    r.room.room_type = "livingroom";
    CHECK(error_of([&] { run_pipeline(ms, {r}, fast_options()); }).find("livingroom") != std::string::npos);
  }
}

namespace {

// Σ over objects of how far their footprint corners lie outside the floor (metres).
double outside_total(const std::vector<data::Room>& rooms) {
  double total = 0;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) {
      const auto u = o.obb.axis_x(), v = o.obb.axis_y();
      for (int k = 0; k < 4; ++k) {
        const double sx = (k == 1 || k == 2) ? 1 : -1, sy = k >= 2 ? 1 : -1;
        const double x = o.obb.cx + sx * o.obb.hx * u[0] + sy * o.obb.hy * v[0];
        const double y = o.obb.cy + sx * o.obb.hx * u[1] + sy * o.obb.hy * v[1];
        if (data::point_in_polygon(r.floor_polygon, x, y)) continue;
        double best = INFINITY;
        const auto& p = r.floor_polygon;
        for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
          const double ex = p[i][0] - p[j][0], ey = p[i][1] - p[j][1];
          const double t = std::clamp(((x - p[j][0]) * ex + (y - p[j][1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
          best = std::min(best, std::hypot(x - p[j][0] - t * ex, y - p[j][1] - t * ey));
        }
        total += best;
      }
    }
  return total;
}

}  // namespace

TEST_CASE("pipeline: layout guidance moves S4's boxes towards the floor and changes nothing before S4", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 4);
  ti.samples_per_room = 2;
  auto req = make_requests(ti);
  PipelineOptions plain = fast_options("unipc", 10), guided = plain;
  guided.layout_guidance = 20;
  const auto a = run_pipeline(ms, req, plain), b = run_pipeline(ms, req, guided);
  REQUIRE(a.rooms.size() == b.rooms.size());
  for (size_t i = 0; i < a.rooms.size(); ++i) {
    REQUIRE(a.rooms[i].objects.size() == b.rooms[i].objects.size());
    for (size_t k = 0; k < a.rooms[i].objects.size(); ++k) {
      CHECK(a.rooms[i].objects[k].label == b.rooms[i].objects[k].label);
      CHECK(a.rooms[i].objects[k].obb.hx == b.rooms[i].objects[k].obb.hx);  // sizes come from S2
    }
  }
  const double before = outside_total(a.rooms), after = outside_total(b.rooms);
  INFO("outside distance summed over corners: " << before << " m plain, " << after << " m guided");
  // The tiny set's networks (30 steps of training) saturate at the room's corners, so
  // this checks the direction of the push, not its size (docs/inference.md has the
  // bedroom set's figures).
  REQUIRE(before > 0.5);
  CHECK(after < 0.95 * before);
}

TEST_CASE("pipeline: a bad batch size is bad input naming the option, not a CLI flag", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  PipelineOptions opt = fast_options();
  opt.batch = 0;
  const std::string e = error_of([&] { run_pipeline(ms, {}, opt); });
  CHECK(e.find("batch") != std::string::npos);
  CHECK(e.find("--batch") == std::string::npos);
}

TEST_CASE("pipeline: the box stage's own sampler changes S4's poses only", "[infer]") {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.rooms = testing::sample_bedrooms("test", 3);
  auto req = make_requests(ti);
  PipelineOptions plain = fast_options("unipc", 6), same = plain, ddpm = plain;
  same.box_sampler = diffusion::sampler_preset("unipc");
  same.box_sampler->num_steps = 6;
  ddpm.box_sampler = diffusion::sampler_preset("ddpm");
  ddpm.box_sampler->num_steps = 6;
  const auto a = run_pipeline(ms, req, plain), b = run_pipeline(ms, req, same), c = run_pipeline(ms, req, ddpm);
  REQUIRE(a.rooms.size() == c.rooms.size());
  int moved = 0;
  for (size_t i = 0; i < a.rooms.size(); ++i) {
    REQUIRE(a.rooms[i].objects.size() == c.rooms[i].objects.size());
    for (size_t k = 0; k < a.rooms[i].objects.size(); ++k) {
      const auto &oa = a.rooms[i].objects[k], &ob = b.rooms[i].objects[k], &oc = c.rooms[i].objects[k];
      CHECK(oa.obb.cx == ob.obb.cx);  // the same sampler given twice: the same bits
      CHECK(oa.label == oc.label);    // classes and sizes come from S1 and S2
      CHECK(oa.obb.hx == oc.obb.hx);
      moved += oa.obb.cx != oc.obb.cx;
    }
  }
  CHECK(moved > 0);
}
