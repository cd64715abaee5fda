// infer/sample_check.h on real pipeline output (the tiny model set): the samples
// pass, and each kind of broken sample is reported.
#include <catch2/catch.hpp>

#include <cmath>

#include "infer/pipeline.h"
#include "infer/sample_check.h"
#include "infer/tasks.h"
#include "relation/relation_config.h"
#include "tests/infer/test_pipeline_util.h"

using namespace caslayout;
using namespace caslayout::infer;

namespace {

SampleCheckInput sampled(Task task, int keep_objects = -1) {
  const ModelSet& ms = testing::tiny_models();
  TaskInput ti;
  ti.task = task;
  int skipped = 0;
  ti.rooms = rooms_that_fit(testing::sample_bedrooms("test", 3), ms.n_max(), ms.m_max(), true, &skipped);
  ti.samples_per_room = 2;
  ti.keep_objects = keep_objects;
  if (task == Task::Edit) ti.keeps = {parse_edit_keep("all=type,size"), parse_edit_keep("0=position")};
  SampleCheckInput in;
  in.task = task;
  in.vocab = &ms.vocab();
  in.n_max = ms.n_max();
  in.m_max = ms.m_max();
  in.keep_objects = keep_objects;
  in.requests = make_requests(ti);
  in.inputs = ti.rooms;
  PipelineOptions opt;
  opt.sampler = diffusion::sampler_preset("unipc");
  opt.sampler.num_steps = 4;
  opt.first = task_first_stage(task);
  const relation::RelationExtractor extractor(
      relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json"));
  opt.extractor = &extractor;
  in.samples = run_pipeline(ms, in.requests, opt).rooms;
  return in;
}

bool mentions(const SampleCheckReport& r, const std::string& what) {
  for (const auto& v : r.violations)
    if (v.find(what) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("sample check: pipeline samples keep what their task keeps", "[infer]") {
  for (Task t : {Task::Generate, Task::Rearrange, Task::Complete, Task::Edit}) {
    INFO(task_name(t));
    SampleCheckInput in = sampled(t, 1);
    SampleCheckReport r = check_samples(in);
    for (const auto& v : r.violations) UNSCOPED_INFO(v);
    CHECK(r.ok());
    CHECK(r.samples == static_cast<int>(in.requests.size()));
    if (t != Task::Generate) CHECK(r.kept_values > 0);
  }
}

TEST_CASE("sample check: broken samples are reported", "[infer]") {
  SECTION("rearrange: a changed size, a changed class, a lost object") {
    SampleCheckInput in = sampled(Task::Rearrange);
    REQUIRE(in.samples[0].objects.size() >= 2);
    in.samples[0].objects[0].obb.hx = std::nextafter(in.samples[0].objects[0].obb.hx, 10.0);
    in.samples[1].objects[1].label = in.samples[1].objects[0].label == "wardrobe" ? "nightstand" : "wardrobe";
    in.samples[2].objects.pop_back();
    SampleCheckReport r = check_samples(in);
    CHECK(mentions(r, in.samples[0].uid + ": object 0"));
    CHECK(mentions(r, "size kept"));
    CHECK(mentions(r, "multiset"));
    CHECK(mentions(r, in.samples[1].uid + ": object 1"));
    CHECK(mentions(r, "the request fixes"));
  }
  SECTION("complete: a given object moved") {
    SampleCheckInput in = sampled(Task::Complete, 1);
    in.samples[0].objects[0].obb.cx += 1e-9;
    SampleCheckReport r = check_samples(in);
    CHECK(mentions(r, "position kept"));
    CHECK(mentions(r, "given object 0"));
  }
  SECTION("generate: NaN, unknown class, too many objects, a missing or extra sample, changed elements") {
    SampleCheckInput in = sampled(Task::Generate);
    const ModelSet& ms = testing::tiny_models();
    in.samples[0].objects.at(0).obb.cy = std::nan("");
    in.samples[1].objects.at(0).label = "door";  // an element type, not a furniture class
    data::Object extra = in.samples[2].objects.at(0);
    in.samples[2].objects.assign(static_cast<size_t>(ms.n_max()) + 1, extra);
    in.samples[3].elements.pop_back();
    in.samples[4].uid = "someone_else#0";
    SampleCheckReport r = check_samples(in);
    CHECK(mentions(r, "NaN"));
    CHECK(mentions(r, "not a class"));
    CHECK(mentions(r, "n_max"));
    CHECK(mentions(r, "elements changed"));
    CHECK(mentions(r, "no sample written"));
    CHECK(mentions(r, "no request asked for"));
  }
}
