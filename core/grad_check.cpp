#include "core/grad_check.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace caslayout {

Tensor random_tensor(const Shape& shape, Rng& rng, float lo, float hi) {
  Tensor t(shape);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = lo + (hi - lo) * rng.uniform();
  return t;
}

double max_rel_diff(const Tensor& a, const Tensor& b) {
  CL_CHECK(a.numel() == b.numel(), "max_rel_diff: ", a.shape().str(), " vs ", b.shape().str());
  double scale = 1e-12, diff = 0;
  for (int64_t i = 0; i < b.numel(); ++i) scale = std::max(scale, std::fabs(double(b[i])));
  for (int64_t i = 0; i < a.numel(); ++i) diff = std::max(diff, std::fabs(double(a[i]) - double(b[i])));
  return diff / scale;
}

namespace {

double objective(const Tensor& out, const Tensor& r) {
  double s = 0;
  for (int64_t i = 0; i < out.numel(); ++i) s += double(out[i]) * double(r[i]);
  return s;
}

std::string multi_index(const Shape& s, int64_t flat) {
  std::vector<int64_t> idx(static_cast<size_t>(s.ndim()));
  for (int d = s.ndim() - 1; d >= 0; --d) {
    idx[static_cast<size_t>(d)] = flat % s[d];
    flat /= s[d];
  }
  std::ostringstream os;
  os << '(';
  for (size_t i = 0; i < idx.size(); ++i) os << (i ? "," : "") << idx[i];
  os << ')';
  return os.str();
}

}  // namespace

GradCheckReport grad_check(const std::string& name, const std::function<Var(std::vector<Var>&)>& fn,
                           std::vector<Var> inputs, const GradCheckOptions& opt) {
  GradCheckReport rep;
  std::ostringstream log;
  Rng rng(opt.seed);
  for (auto& v : inputs) v.set_requires_grad(true);

  // Analytic: backward of Σ out ⊙ R with grads pre-filled with 1.
  Var out = fn(inputs);
  CL_CHECK(out.requires_grad(), "grad_check(", name, "): output does not depend on the inputs");
  Tensor r = random_tensor(out.shape(), rng);
  for (auto& v : inputs) v.grad_buffer().fill(1.f);
  out.backward(r);
  std::vector<Tensor> analytic;
  for (auto& v : inputs) {
    Tensor g = v.grad().clone();
    g.vec() -= 1.f;  // remove the pre-fill: what remains is what backward added
    analytic.push_back(g);
  }

  double rel_sum = 0;
  for (size_t k = 0; k < inputs.size(); ++k) {
    Tensor& x = inputs[k].value();
    std::vector<int64_t> elems;
    if (x.numel() <= opt.max_elems) {
      for (int64_t i = 0; i < x.numel(); ++i) elems.push_back(i);
    } else {
      for (int i = 0; i < opt.max_elems; ++i) elems.push_back(rng.randint(x.numel()));
    }
    for (int64_t i : elems) {
      const float orig = x[i];
      const double eps = opt.eps_scale * std::max(1.0, std::fabs(double(orig)));
      double fp, fm;
      {
        NoGradGuard ng;
        x[i] = static_cast<float>(orig + eps);
        fp = objective(fn(inputs).value(), r);
        x[i] = static_cast<float>(orig - eps);
        fm = objective(fn(inputs).value(), r);
        x[i] = orig;
      }
      // The step actually taken in float, for an unbiased quotient.
      const double step = double(static_cast<float>(orig + eps)) - double(static_cast<float>(orig - eps));
      const double numeric = (fp - fm) / step;
      const double a = analytic[k][i];
      const double abs_err = std::fabs(a - numeric);
      const double rel = abs_err / std::max(1e-8, std::max(std::fabs(a), std::fabs(numeric)));
      rep.max_rel = std::max(rep.max_rel, rel);
      rel_sum += std::min(rel, abs_err / opt.abs_tol * opt.rel_tol);
      rep.checked++;
      if (!std::isfinite(a) || (rel > opt.rel_tol && abs_err > opt.abs_tol)) {
        if (rep.ok || log.tellp() < 4000)
          log << name << ": input " << k << " " << x.shape().str() << " elem " << i
              << multi_index(x.shape(), i) << ": analytic " << a << " numeric " << numeric
              << " (eps " << eps << ", seed " << opt.seed << ")\n";
        rep.ok = false;
      }
    }
  }
  rep.mean_rel = rep.checked ? rel_sum / rep.checked : 0;
  if (rep.mean_rel > opt.mean_rel_tol) {
    rep.ok = false;
    log << name << ": mean relative error " << rep.mean_rel << " > " << opt.mean_rel_tol << "\n";
  }
  std::ostringstream head;
  head << name << ": checked " << rep.checked << " elements, max rel " << rep.max_rel << ", mean rel "
       << rep.mean_rel << (rep.ok ? " — ok\n" : " — FAILED\n");
  rep.text = head.str() + log.str();
  return rep;
}

}  // namespace caslayout
