// The docs/design/samplers.md §9.3 tables (A, B, C, D and the s = 1 / cosine variants), computed by
// the same code `caslayout bench samplers --gaussian` prints, against the doc's values.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "diffusion/sampler_bench.h"

using namespace caslayout::diffusion;

namespace {

const std::vector<BenchTable>& tables() {
  static const std::vector<BenchTable> t = gaussian_error_tables();
  return t;
}

const BenchTable& table(const std::string& id) {
  for (const BenchTable& t : tables())
    if (t.id == id) return t;
  FAIL("no table " << id);
  return tables().front();
}

}  // namespace

TEST_CASE("Tables A-D reproduce docs/design/samplers.md to their printed digits", "[sampler][tables]") {
  for (const BenchTable& t : tables()) {
    int checked = 0;
    for (const BenchRow& row : t.rows)
      for (const BenchCell& cell : row.cells) {
        if (!cell.has_reference) continue;
        INFO("table " << t.id << ", " << row.sampler << ", " << cell.column << ": measured "
                      << cell.measured << ", reference " << cell.reference);
        // 2 % slack over half a unit of the last printed digit, for the doc's own rounding.
        CHECK(std::fabs(cell.measured - cell.reference) <= 1.02 * cell.half_ulp);
        ++checked;
      }
    CHECK(checked >= 9);
  }
}

TEST_CASE("Done-when: Tables A and B within 2e-3 absolute", "[sampler][tables]") {
  CHECK(table("A").max_abs_diff() < 2e-3);
  CHECK(table("B").max_abs_diff() < 2e-3);
  CHECK(table("C").max_abs_diff() < 2e-3);
  CHECK(table("D").max_abs_diff() < 2e-3);
}

TEST_CASE("Table C: observed orders of convergence", "[sampler][tables]") {
  std::map<std::string, double> order;
  for (const BenchRow& r : table("C").rows) {
    REQUIRE(r.has_order);
    INFO(r.sampler << ": order " << r.order << ", doc " << r.order_reference);
    CHECK(std::fabs(r.order - r.order_reference) < 0.03);
    order[r.sampler] = r.order;
  }
  // docs/design/samplers.md §9.4.5: >= 0.9, 1.9, 1.9, 2.9 for DDIM, 2M, 3M (parity), UniPC-2.
  CHECK(order.at("DDIM (= DPM++1 = UniP-1)") >= 0.9);
  CHECK(order.at("DPM++2M midpoint") >= 1.9);
  CHECK(order.at("DPM++3M (diffusers/original)") >= 1.9);
  CHECK(order.at("UniPC-2 bh2") >= 2.9);
  CHECK(order.at("UniPC-2 bh1") >= 2.9);
  CHECK(order.at("DPM++3M with D2 doubled") >= 3.8);
  CHECK(order.at("UniPC-1 (DDIM + UniC-1)") >= 1.9);  // UniC raises the order by one
}

TEST_CASE("Table A: UniP-2 without corrector coincides with DPM++2M", "[sampler][tables]") {
  const BenchTable& a = table("A");
  const BenchRow* unip = nullptr;
  const BenchRow* dpm = nullptr;
  for (const BenchRow& r : a.rows) {
    if (r.sampler == "UniP-2 (no corrector)") unip = &r;
    if (r.sampler == "DPM++2M midpoint") dpm = &r;
  }
  REQUIRE(unip != nullptr);
  REQUIRE(dpm != nullptr);
  for (size_t k = 0; k < dpm->cells.size(); ++k)
    CHECK(unip->cells[k].measured == Approx(dpm->cells[k].measured).margin(1e-12));
}
