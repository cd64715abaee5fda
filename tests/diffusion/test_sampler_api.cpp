// Sampler interface contracts: hook call order and levels, no allocation inside run
// (all buffers come from the constructor), and reuse of one sampler across runs.
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <new>
#include <vector>

#include "core/error.h"
#include "diffusion/gaussian_testbed.h"
#include "diffusion/sampler.h"

using namespace caslayout::diffusion;

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define CASLAYOUT_COUNT_ALLOCATIONS 1
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace
// Counting replacement of the global allocator (only counts while g_counting is set).
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace {
GaussianModel scalar_model(const Schedule& s) {
  return GaussianModel(s, (Eigen::VectorXd(1) << 1.0).finished(),
                       (Eigen::MatrixXd(1, 1) << 0.25).finished());
}
}  // namespace

TEST_CASE("xt hook sees every state change in order, with its level", "[sampler][api]") {
  const Schedule s;
  const GaussianModel model = scalar_model(s);
  SamplerConfig c = sampler_preset("unipc");
  c.num_steps = 4;
  Sampler<double> sampler(s, c, 1);
  struct Event {
    XtEvent kind;
    int step;
    double timestep;
    bool final;
  };
  std::vector<Event> events;
  SamplerHooks<double> hooks;
  hooks.xt = [&](double*, const XtInfo& i) {
    events.push_back({i.event, i.step, i.level.timestep, i.is_final});
  };
  std::vector<int> x0_steps;
  hooks.x0 = [&](double*, const double*, const Level&, int step) { x0_steps.push_back(step); };
  double x = 0.1;
  sampler.run(&x, model.fn<double>(1), nullptr, hooks);
  const auto& g = sampler.grid();
  const std::vector<Event> expect = {
      {XtEvent::Initial, 0, g.from[0].timestep, false},
      {XtEvent::AfterStep, 1, g.from[1].timestep, false},
      {XtEvent::AfterCorrector, 1, g.from[1].timestep, false},
      {XtEvent::AfterStep, 2, g.from[2].timestep, false},
      {XtEvent::AfterCorrector, 2, g.from[2].timestep, false},
      {XtEvent::AfterStep, 3, g.from[3].timestep, false},
      {XtEvent::AfterCorrector, 3, g.from[3].timestep, false},
      {XtEvent::AfterStep, 4, -1, true},
  };
  REQUIRE(events.size() == expect.size());
  for (size_t k = 0; k < expect.size(); ++k) {
    INFO("event " << k);
    CHECK(events[k].kind == expect[k].kind);
    CHECK(events[k].step == expect[k].step);
    CHECK(events[k].timestep == expect[k].timestep);
    CHECK(events[k].final == expect[k].final);
  }
  CHECK(x0_steps == std::vector<int>{0, 1, 2, 3});

  // RePaint resampling: re-noise events return to the step's start level.
  SamplerConfig r = sampler_preset("ddpm");
  r.num_steps = 3;
  r.resample_count = 2;
  Sampler<double> rs(s, r, 1);
  events.clear();
  SeededRandom rng(1);
  SamplerHooks<double> only_xt;
  only_xt.xt = hooks.xt;
  rs.run(&x, model.fn<double>(1), &rng, only_xt);
  int renoise = 0;
  for (const Event& e : events)
    if (e.kind == XtEvent::AfterRenoise) {
      ++renoise;
      CHECK(e.timestep == rs.grid().from[e.step].timestep);
    }
  CHECK(renoise == 2);  // every step but the last
  CHECK(rs.evaluations_per_run() == 5);
}

TEST_CASE("run allocates nothing; a sampler is reusable and deterministic", "[sampler][api]") {
  const Schedule s;
  const size_t n = 64 * 8;
  const GaussianModel model = scalar_model(s);
  ModelFn<float> fast = [](const float* x, const Level& l, float* out) {
    for (size_t i = 0; i < 64 * 8; ++i) out[i] = float(l.sigma) * x[i];
  };
  for (const char* name :
       {"ddpm", "ddim", "dpm++2m", "dpm++3m", "unipc", "unipc-3-bh1", "unip-2"}) {
    INFO(name);
    SamplerConfig c = sampler_preset(name);
    if (c.kind == SamplerKind::Ddpm) c.num_steps = 50;
    Sampler<float> sampler(s, c, n);
    std::vector<float> x(n), y(n);
    SeededRandom r1(3), r2(3);
    r1.fill_normal(x.data(), n);
    r2.fill_normal(y.data(), n);
    sampler.run(x.data(), fast, &r1);  // first run
#ifdef CASLAYOUT_COUNT_ALLOCATIONS
    g_allocations = 0;
    g_counting = true;
#endif
    sampler.run(y.data(), fast, &r2);  // second run of the same sampler
#ifdef CASLAYOUT_COUNT_ALLOCATIONS
    g_counting = false;
    CHECK(g_allocations == 0);
#endif
    CHECK(x == y);
  }
}

TEST_CASE("sampler presets: dpmpp2m / dpmpp3m spell dpm++2m / dpm++3m; unknown names are named in the error") {
  for (const auto& [alias, name] : {std::pair<const char*, const char*>{"dpmpp2m", "dpm++2m"}, {"dpmpp3m", "dpm++3m"}}) {
    INFO(alias);
    const SamplerConfig a = sampler_preset(alias), b = sampler_preset(name);
    CHECK(describe(a) == describe(b));
  }
  try {
    sampler_preset("dpmpp9x");
    FAIL("no error");
  } catch (const caslayout::InputError& e) {
    CHECK(std::string(e.what()).find("\"dpmpp9x\"") != std::string::npos);
  }
}
