// An independent double-precision reference of the CRBM and FCRBM energies written with plain
// loops, for the model tests. Statistics are -dE/dtheta by central differences, which are exact
// here: E is at most quadratic in any single parameter element.
#pragma once

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "crbm/model.hpp"

namespace crbm::test {

using Vec = std::vector<double>;

struct Mat {
  std::int64_t rows = 0, cols = 0;
  Vec v;
  double& at(std::int64_t r, std::int64_t c) { return v[static_cast<std::size_t>(r * cols + c)]; }
  double at(std::int64_t r, std::int64_t c) const {
    return v[static_cast<std::size_t>(r * cols + c)];
  }
  Vec row(std::int64_t r) const { return Vec(v.begin() + r * cols, v.begin() + (r + 1) * cols); }
};

inline Vec times(const Vec& x, const Mat& m) {  // x M
  Vec out(static_cast<std::size_t>(m.cols), 0.0);
  for (std::int64_t i = 0; i < m.rows; ++i)
    for (std::int64_t j = 0; j < m.cols; ++j) out[j] += x[i] * m.at(i, j);
  return out;
}
inline Vec times_t(const Vec& x, const Mat& m) {  // x M^T
  Vec out(static_cast<std::size_t>(m.rows), 0.0);
  for (std::int64_t i = 0; i < m.rows; ++i)
    for (std::int64_t j = 0; j < m.cols; ++j) out[i] += x[j] * m.at(i, j);
  return out;
}
inline Vec mul(const Vec& a, const Vec& b) {
  Vec o(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) o[i] = a[i] * b[i];
  return o;
}
inline Vec add(const Vec& a, const Vec& b) {
  Vec o(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) o[i] = a[i] + b[i];
  return o;
}
inline double dot(const Vec& a, const Vec& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}
inline double softplus(double x) {
  return x > 0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x));
}
inline double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

/// The reference model: parameters by their stored names, logical names resolved through sharing.
struct RefModel {
  std::string type;  // "crbm" / "rbm" / "style-crbm" / "gated-crbm" / "fcrbm" / "factored-crbm"
  bool binary = false;
  std::map<std::string, Mat> params;

  const Mat& p(const std::string& logical) const {
    static const std::map<std::string, std::vector<std::string>> fallbacks = {
        {"Av", {"Wv"}}, {"Az", {"Wz"}}, {"Bz", {"Wz"}}, {"Bp", {"Ap"}}, {"Bh", {"Wh"}}};
    if (auto it = params.find(logical); it != params.end()) return it->second;
    for (const auto& f : fallbacks.at(logical)) return params.at(f);
    throw std::logic_error("no parameter " + logical);
  }
  const Vec& bias(const char* name) const { return p(name).v; }

  // hidden input and visible "extra bias" (dynamic part) given p, y
  bool factored() const { return type == "fcrbm" || type == "factored-crbm"; }
  bool gated() const { return type == "gated-crbm"; }
  // The factored CRBM has no labels: one constant input of 1 in their place.
  Vec labels(const Vec& y) const { return type == "factored-crbm" ? Vec{1.0} : y; }
  static Vec outer(const Vec& v, const Vec& y) {  // v (x) y, index i * L + l
    Vec o;
    for (double vi : v)
      for (double yl : y) o.push_back(vi * yl);
    return o;
  }
  void dynamic(const Vec& past, const Vec& y_in, Vec& a_dyn, Vec& b_dyn, Vec& yz) const {
    const Vec y = labels(y_in);
    if (factored()) {
      const Vec z = times(y, p("R"));
      yz = times(z, p("Wz"));
      a_dyn = times_t(mul(times(past, p("Ap")), times(z, p("Az"))), p("Av"));
      b_dyn = times_t(mul(times(past, p("Bp")), times(z, p("Bz"))), p("Bh"));
      if (params.count("A")) a_dyn = add(a_dyn, times(past, p("A")));  // the unfactored term
    } else if (type == "crbm") {
      a_dyn = times(past, p("A"));
      b_dyn = times(past, p("B"));
    } else if (type == "style-crbm" || gated()) {
      a_dyn = add(times(past, p("A")), times(y, p("Lv")));
      b_dyn = add(times(past, p("B")), times(y, p("Lh")));
    } else {
      a_dyn.assign(p("a").v.size(), 0.0);
      b_dyn.assign(p("b").v.size(), 0.0);
    }
  }
  Vec hidden_input(const Vec& v, const Vec& past, const Vec& y) const {
    Vec a_dyn, b_dyn, yz;
    dynamic(past, y, a_dyn, b_dyn, yz);
    const Vec vw = factored() ? times_t(mul(times(v, p("Wv")), yz), p("Wh"))
                   : gated()  ? times(outer(v, y), p("W"))
                              : times(v, p("W"));
    return add(add(bias("b"), b_dyn), vw);
  }
  Vec up(const Vec& v, const Vec& past, const Vec& y) const {
    Vec x = hidden_input(v, past, y);
    for (auto& e : x) e = sigmoid(e);
    return x;
  }
  Vec down(const Vec& h, const Vec& past, const Vec& y) const {
    Vec a_dyn, b_dyn, yz;
    dynamic(past, y, a_dyn, b_dyn, yz);
    Vec hw;
    if (factored()) {
      hw = times_t(mul(times(h, p("Wh")), yz), p("Wv"));
    } else if (gated()) {  // sum_jl W(iL + l, j) h_j y_l
      const Vec t = times_t(h, p("W"));
      hw.assign(t.size() / y.size(), 0.0);
      for (std::size_t i = 0; i < hw.size(); ++i)
        for (std::size_t l = 0; l < y.size(); ++l) hw[i] += t[i * y.size() + l] * y[l];
    } else {
      hw = times_t(h, p("W"));
    }
    Vec m = add(add(bias("a"), a_dyn), hw);
    if (binary)
      for (auto& e : m) e = sigmoid(e);
    return m;
  }
  double visible_term(const Vec& v, const Vec& a_dyn) const {
    const Vec& a = bias("a");
    if (binary) return -dot(v, add(a, a_dyn));
    double q = 0;
    for (std::size_t i = 0; i < v.size(); ++i) q += 0.5 * (v[i] - a[i]) * (v[i] - a[i]);
    return q - dot(v, a_dyn);
  }
  double energy(const Vec& v, const Vec& h, const Vec& past, const Vec& y) const {
    Vec a_dyn, b_dyn, yz;
    dynamic(past, y, a_dyn, b_dyn, yz);
    const double inter = factored() ? dot(mul(times(v, p("Wv")), yz), times(h, p("Wh")))
                         : gated()  ? dot(times(outer(v, y), p("W")), h)
                                    : dot(times(v, p("W")), h);
    return visible_term(v, a_dyn) - dot(h, add(bias("b"), b_dyn)) - inter;
  }
  double free_energy(const Vec& v, const Vec& past, const Vec& y) const {
    Vec a_dyn, b_dyn, yz;
    dynamic(past, y, a_dyn, b_dyn, yz);
    double s = 0;
    for (double x : hidden_input(v, past, y)) s += softplus(x);
    return visible_term(v, a_dyn) - s;
  }
  /// -d f / d theta for every parameter element by central differences.
  std::map<std::string, Vec> minus_gradient(const std::function<double(const RefModel&)>& f) const {
    std::map<std::string, Vec> out;
    RefModel m = *this;
    for (auto& [name, mat] : m.params) {
      Vec g(mat.v.size());
      for (std::size_t i = 0; i < mat.v.size(); ++i) {
        const double keep = mat.v[i], eps = 1e-4;
        mat.v[i] = keep + eps;
        const double up = f(m);
        mat.v[i] = keep - eps;
        const double dn = f(m);
        mat.v[i] = keep;
        g[i] = -(up - dn) / (2 * eps);
      }
      out[name] = g;
    }
    return out;
  }
};

/// Downloads a model's parameters into a reference.
inline RefModel reference_of(Model& model) {
  RefModel r;
  r.type = model.type();
  r.binary = model.visible_type() == VisibleType::kBinary;
  for (auto& prm : model.parameters()) {
    Mat m;
    m.rows = prm.value.rows();
    m.cols = prm.value.cols();
    const auto host = model.backend().download(prm.value);
    m.v.assign(host.begin(), host.end());
    r.params[prm.name] = m;
  }
  return r;
}

}  // namespace crbm::test
