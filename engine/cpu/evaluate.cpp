#include "cpu/evaluate.h"

#include <cmath>
#include <limits>
#include <vector>

namespace beamcast {

Interval eval_interval(const Expr& e, Interval x, Interval y, Interval z) {
  // Per-thread scratch, reused: the renderer evaluates millions of times,
  // and an allocation per call would be a visible part of its time.
  thread_local std::vector<Interval> v;
  v.resize(e.nodes.size());
  iv::RoundUpward up;
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& nd = e.nodes[i];
    Interval a = nd.a >= 0 ? v[nd.a] : Interval{};
    Interval b = nd.b >= 0 ? v[nd.b] : Interval{};
    switch (nd.op) {
      case Op::Const: v[i] = {nd.lo, nd.hi}; break;
      case Op::Param: v[i] = {e.param_values[nd.n], e.param_values[nd.n]}; break;
      case Op::VarX: v[i] = x; break;
      case Op::VarY: v[i] = y; break;
      case Op::VarZ: v[i] = z; break;
      default: v[i] = iv::apply_upward(nd.op, a, b, nd.n); break;
    }
    // An empty subexpression makes F undefined on the whole box.
    if (v[i].is_empty()) return Interval::empty();
  }
  return v[e.root];
}

double eval_point(const Expr& e, double x, double y, double z) {
  thread_local std::vector<double> v;  // per-thread scratch, as in eval_interval
  v.resize(e.nodes.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& nd = e.nodes[i];
    double a = nd.a >= 0 ? v[nd.a] : 0.0, b = nd.b >= 0 ? v[nd.b] : 0.0;
    double r = 0.0;
    switch (nd.op) {
      case Op::Const: r = 0.5 * (nd.lo + nd.hi); break;
      case Op::Param: r = e.param_values[nd.n]; break;
      case Op::VarX: r = x; break;
      case Op::VarY: r = y; break;
      case Op::VarZ: r = z; break;
      case Op::Neg: r = -a; break;
      case Op::Add: r = a + b; break;
      case Op::Sub: r = a - b; break;
      case Op::Mul: r = a * b; break;
      case Op::Div: r = b == 0.0 ? nan : a / b; break;
      case Op::PowI: r = std::isnan(a) ? nan : std::pow(a, nd.n); break;  // pow(NaN, 0) would be 1
      case Op::Pow: r = a > 0.0 ? std::pow(a, b) : nan; break;
      case Op::Sqrt: r = a >= 0.0 ? std::sqrt(a) : nan; break;
      case Op::Exp: r = std::exp(a); break;
      case Op::Log: r = a > 0.0 ? std::log(a) : nan; break;
      case Op::Sin: r = std::sin(a); break;
      case Op::Cos: r = std::cos(a); break;
      case Op::Tan: r = std::tan(a); break;
      case Op::Atan: r = std::atan(a); break;
      case Op::Abs: r = std::fabs(a); break;
      // fmin/fmax drop a NaN; an undefined argument must make F undefined.
      case Op::Min: r = std::isnan(a) || std::isnan(b) ? nan : std::fmin(a, b); break;
      case Op::Max: r = std::isnan(a) || std::isnan(b) ? nan : std::fmax(a, b); break;
    }
    v[i] = r;
  }
  return v[e.root];
}

Gradient eval_gradient(const Expr& e, double x, double y, double z) {
  struct D { double v, dx, dy, dz; };
  std::vector<D> v(e.nodes.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto scale = [](const D& a, double v0, double s) { return D{v0, a.dx * s, a.dy * s, a.dz * s}; };
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& nd = e.nodes[i];
    D a = nd.a >= 0 ? v[nd.a] : D{}, b = nd.b >= 0 ? v[nd.b] : D{};
    D r{};
    switch (nd.op) {
      case Op::Const: r = {0.5 * (nd.lo + nd.hi), 0, 0, 0}; break;
      case Op::Param: r = {e.param_values[nd.n], 0, 0, 0}; break;
      case Op::VarX: r = {x, 1, 0, 0}; break;
      case Op::VarY: r = {y, 0, 1, 0}; break;
      case Op::VarZ: r = {z, 0, 0, 1}; break;
      case Op::Neg: r = scale(a, -a.v, -1.0); break;
      case Op::Add: r = {a.v + b.v, a.dx + b.dx, a.dy + b.dy, a.dz + b.dz}; break;
      case Op::Sub: r = {a.v - b.v, a.dx - b.dx, a.dy - b.dy, a.dz - b.dz}; break;
      case Op::Mul:
        r = {a.v * b.v, a.dx * b.v + a.v * b.dx, a.dy * b.v + a.v * b.dy, a.dz * b.v + a.v * b.dz};
        break;
      case Op::Div: {
        double q = b.v == 0.0 ? nan : a.v / b.v;
        r = {q, (a.dx - q * b.dx) / b.v, (a.dy - q * b.dy) / b.v, (a.dz - q * b.dz) / b.v};
        break;
      }
      case Op::PowI:
        r = std::isnan(a.v) ? D{nan, nan, nan, nan} : scale(a, std::pow(a.v, nd.n), nd.n * std::pow(a.v, nd.n - 1));
        break;
      case Op::Pow: {
        double p = a.v > 0.0 ? std::pow(a.v, b.v) : nan, l = a.v > 0.0 ? std::log(a.v) : nan;
        // d(a^b) = a^b (b' log a + b a'/a)
        r = {p, p * (b.dx * l + b.v * a.dx / a.v), p * (b.dy * l + b.v * a.dy / a.v),
             p * (b.dz * l + b.v * a.dz / a.v)};
        break;
      }
      case Op::Sqrt: {
        double s = a.v >= 0.0 ? std::sqrt(a.v) : nan;
        r = scale(a, s, 0.5 / s);
        break;
      }
      case Op::Exp: r = scale(a, std::exp(a.v), std::exp(a.v)); break;
      case Op::Log: r = scale(a, a.v > 0.0 ? std::log(a.v) : nan, 1.0 / a.v); break;
      case Op::Sin: r = scale(a, std::sin(a.v), std::cos(a.v)); break;
      case Op::Cos: r = scale(a, std::cos(a.v), -std::sin(a.v)); break;
      case Op::Tan: {
        double t = std::tan(a.v);
        r = scale(a, t, 1.0 + t * t);
        break;
      }
      case Op::Atan: r = scale(a, std::atan(a.v), 1.0 / (1.0 + a.v * a.v)); break;
      case Op::Abs: r = scale(a, std::fabs(a.v), a.v < 0.0 ? -1.0 : 1.0); break;
      case Op::Min: r = std::isnan(a.v) || std::isnan(b.v) ? D{nan, nan, nan, nan} : a.v <= b.v ? a : b; break;
      case Op::Max: r = std::isnan(a.v) || std::isnan(b.v) ? D{nan, nan, nan, nan} : a.v >= b.v ? a : b; break;
    }
    v[i] = r;
  }
  const D& g = v[e.root];
  return {g.v, g.dx, g.dy, g.dz};
}

}  // namespace beamcast
