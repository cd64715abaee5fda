// Timestep lists (docs/design/samplers.md §4.2-§4.4), level grids and config validation.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <vector>

#include "core/error.h"
#include "diffusion/gaussian_testbed.h"
#include "diffusion/sampler_grid.h"

using namespace caslayout;
using namespace caslayout::diffusion;

namespace {
std::vector<int> arith(int first, int step, int count) {
  std::vector<int> v;
  for (int k = 0; k < count; ++k) v.push_back(first - k * step);
  return v;
}
}  // namespace

TEST_CASE("DDPM/DDIM spacings of 4.2", "[sampler][timesteps]") {
  CHECK(single_step_timesteps(Spacing::Leading, 1000, 25) ==
        arith(960, 40, 25));  // [960, 920, ..., 40, 0]
  CHECK(single_step_timesteps(Spacing::Trailing, 1000, 10) ==
        arith(999, 100, 10));  // [999, 899, ..., 99]
  CHECK(single_step_timesteps(Spacing::Linspace, 1000, 10) ==
        std::vector<int>{999, 888, 777, 666, 555, 444, 333, 222, 111, 0});
  CHECK(single_step_timesteps(Spacing::Leading, 1000, 1000) == arith(999, 1, 1000));
  CHECK(single_step_timesteps(Spacing::Leading, 1000, 50, 1) ==
        arith(981, 20, 50));  // steps_offset
}

TEST_CASE("multistep spacings of 4.3 and the rounding pitfalls of 4.4", "[sampler][timesteps]") {
  CHECK(multistep_timesteps(Spacing::Linspace, 1000, 1000, 15) ==
        std::vector<int>{999, 932, 866, 799, 733, 666, 599, 533, 466, 400, 333, 266, 200, 133, 67});
  const std::vector<int> l25 = multistep_timesteps(Spacing::Linspace, 1000, 1000, 25);
  REQUIRE(l25.size() == 25);
  CHECK(l25[0] == 999);
  CHECK(l25[1] == 959);
  CHECK(l25[23] == 80);
  CHECK(l25[24] == 40);
  const std::vector<int> lead = multistep_timesteps(Spacing::Leading, 1000, 1000, 15);
  CHECK(lead == arith(930, 62, 15));  // [930, 868, ..., 124, 62]
  const std::vector<int> trail = multistep_timesteps(Spacing::Trailing, 1000, 1000, 15);
  REQUIRE(trail.size() == 15);
  CHECK(std::vector<int>(trail.begin(), trail.begin() + 5) ==
        std::vector<int>{999, 932, 866, 799, 732});
  CHECK(trail[13] == 132);
  CHECK(trail[14] == 66);
  // numpy rounds half to even: std::round would give 833 and 167.
  CHECK(multistep_timesteps(Spacing::Linspace, 1000, 1000, 6) ==
        std::vector<int>{999, 832, 666, 500, 333, 166});
}

TEST_CASE(
    "trailing spacing yields exactly N distinct entries where numpy's float arange yields N+1",
    "[sampler][timesteps]") {
  for (int n : {61, 103, 121, 122, 201, 15, 25, 1000}) {
    INFO("N = " << n);
    for (const auto& ts : {single_step_timesteps(Spacing::Trailing, 1000, n),
                           multistep_timesteps(Spacing::Trailing, 1000, 1000, n)}) {
      REQUIRE(int(ts.size()) == n);
      CHECK(ts.front() == 999);
      CHECK(ts.back() >= 0);
      CHECK(std::set<int>(ts.begin(), ts.end()).size() == ts.size());
      for (size_t k = 1; k < ts.size(); ++k) CHECK(ts[k] < ts[k - 1]);
    }
  }
}

TEST_CASE("grids: destinations, final levels and continuous spacings", "[sampler][timesteps]") {
  const Schedule s;
  SamplerConfig c = sampler_preset("unipc");
  SamplerGrid g = build_grid(s, c);
  REQUIRE(g.num_steps() == 15);
  CHECK(g.from.back().timestep == 67);
  CHECK(g.to.back().clean());  // final sigma zero
  for (int i = 0; i + 1 < 15; ++i) CHECK(g.to[i].timestep == g.from[i + 1].timestep);
  c.final_sigma = FinalSigma::SigmaMin;
  CHECK(build_grid(s, c).to.back().timestep == 0);

  // DDIM: set_alpha_to_one picks the clean level, else n = 0; the stride quirk of diffusers.
  SamplerConfig d = sampler_preset("ddim");
  d.num_steps = 10;
  d.spacing = Spacing::Linspace;
  CHECK(build_grid(s, d).to.back().clean());
  CHECK(build_grid(s, d).to[0].timestep == 888);
  d.set_alpha_to_one = false;
  CHECK(build_grid(s, d).to.back().timestep == 0);
  d.set_alpha_to_one = true;
  d.ddim_prev_by_stride = true;
  const SamplerGrid stride = build_grid(s, d);
  CHECK(stride.to[0].timestep == 899);  // prev = n - T/N, not the listed 888
  CHECK(stride.to[8].timestep == 11);   // 111 - 100
  CHECK(stride.to[9].clean());

  // The two DDIM readings differ visibly on the Gaussian test (docs/design/samplers.md §4.2: up to 0.165).
  Eigen::VectorXd mu(1);
  mu << 1;
  Eigen::MatrixXd cov(1, 1);
  cov << 0.25;
  const GaussianModel model(s, mu, cov);
  SamplerConfig list = d;
  list.ddim_prev_by_stride = false;
  const AffineResponse a = affine_response(sampler_pipeline(s, list, model));
  const AffineResponse b = affine_response(sampler_pipeline(s, d, model));
  double worst = 0;
  for (double x : {-1.5, 0.0, 0.8, 2.0})
    worst = std::max(worst, std::fabs((a.k - b.k) * x + a.c - b.c));
  CHECK(worst > 0.05);
  CHECK(worst < 0.3);

  // λ-uniform and Karras: N levels from n = 999 down to n = 0, network timestep rounded.
  for (Spacing sp : {Spacing::LambdaUniform, Spacing::Karras}) {
    SamplerConfig k = sampler_preset("dpm++2m");
    k.spacing = sp;
    const SamplerGrid kg = build_grid(s, k);
    REQUIRE(kg.num_steps() == 25);
    CHECK(kg.from.front().sigma == Approx(s.sigma(999)).epsilon(1e-12));
    CHECK(kg.from.back().sigma == Approx(s.sigma(0)).epsilon(1e-10));
    CHECK(kg.from.front().timestep == 999);
    CHECK(kg.from.back().timestep == 0);
    for (const Level& l : kg.from) CHECK(l.timestep == std::nearbyint(l.timestep));
    for (int i = 1; i < 25; ++i) CHECK(kg.from[i].lambda > kg.from[i - 1].lambda);
  }
  // logSNR: λ uniform, continuous timesteps, final level = n = 0 with sigma_min.
  SamplerConfig ls = sampler_preset("unipc");
  ls.num_steps = 10;
  ls.spacing = Spacing::LogSnr;
  ls.final_sigma = FinalSigma::SigmaMin;
  const SamplerGrid lg = build_grid(s, ls);
  const double h = (s.lambda(0) - s.lambda(999)) / 10;
  for (int i = 0; i < 10; ++i)
    CHECK(lg.to[i].lambda - lg.from[i].lambda == Approx(h).epsilon(1e-9));
  CHECK(lg.to.back().timestep == 0);
  CHECK(lg.from[3].timestep != std::nearbyint(lg.from[3].timestep));

  // lambda_min_clipped truncates the tail of the list.
  SamplerConfig clip = sampler_preset("dpm++2m");
  clip.lambda_min_clipped = s.lambda(499);
  CHECK(build_grid(s, clip).from.front().timestep == 499);
}

TEST_CASE("sampler configs: presets, descriptions and rejected combinations", "[sampler][config]") {
  const Schedule s;
  for (const std::string& name : sampler_preset_names()) {
    INFO(name);
    const SamplerConfig c = sampler_preset(name);
    CHECK_NOTHROW(validate(c, s));
    CHECK(!describe(c).empty());
  }
  CHECK(sampler_preset("unipc-3-bh1").order == 3);
  CHECK(sampler_preset("unipc-3-bh1").unipc_variant == UniPcVariant::Bh1);
  CHECK_THROWS_WITH(sampler_preset("unipc-4-bh2"), Catch::Contains("known: ddpm"));
  CHECK_THROWS_AS(parse_spacing("uniform"), InputError);
  CHECK(parse_spacing("karras") == Spacing::Karras);
  CHECK(parse_prediction_type("v_prediction") == PredictionType::V);
  CHECK(parse_final_sigma("sigma_min") == FinalSigma::SigmaMin);

  auto rejects = [&](SamplerConfig c, const std::string& field) {
    INFO(describe(c));
    CHECK_THROWS_WITH(validate(c, s), Catch::Contains(field));
  };
  SamplerConfig c = sampler_preset("unipc");
  c.order = 4;
  rejects(c, "sampler.order");
  c = sampler_preset("dpm++2m");
  c.resample_count = 3;
  rejects(c, "sampler.resample_count");
  c = sampler_preset("ddim");
  c.spacing = Spacing::Karras;
  rejects(c, "sampler.spacing");
  c = sampler_preset("ddim");
  c.eta = 1.5;
  rejects(c, "sampler.eta");
  c = sampler_preset("ddpm");
  c.num_steps = 1001;
  rejects(c, "sampler.num_steps");
  c = sampler_preset("dpm++2m");
  c.spacing = Spacing::LambdaUniform;
  c.final_sigma = FinalSigma::SigmaMin;
  rejects(c, "sampler.final_sigma");
  c = sampler_preset("unipc");
  c.disable_corrector = {15};
  rejects(c, "sampler.disable_corrector");
  c = sampler_preset("ddpm");
  c.num_steps = 1000;
  c.steps_offset = 1;
  CHECK_THROWS_WITH(build_grid(s, c), Catch::Contains("outside [0, 1000)"));
}
