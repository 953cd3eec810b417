// CPU reference interval arithmetic (double, directed rounding with
// fesetround; see rnd() for why -frounding-math alone is not enough).
#include "interval/interval.h"

#include <cfenv>
#include <cmath>
#include <vector>

namespace beamcast {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// Evaluation runs with the rounding mode set upward once (RoundUpward, at
// each entry point), and a lower bound is the negated upper bound of the
// negated operation: down(a + b) = -((-a) + (-b)), down(a * b) = -((-a) * b),
// down(a / b) = -((-a) / b). One mode switch per evaluation instead of two
// per operation keeps the reference fast enough for the renderer.
struct RoundUpward {
  RoundUpward() {
    std::fesetround(FE_UPWARD);
    asm volatile("" ::: "memory");
  }
  ~RoundUpward() {
    asm volatile("" ::: "memory");
    std::fesetround(FE_TONEAREST);
  }
};

// One IEEE operation (+ - * / and 's' = sqrt) rounded up, or down (kDown).
// The empty asm statements pin operands and result in place: GCC does not
// order floating point against fesetround even with -frounding-math (GCC
// bug 34678); without them it merged rounded-down and rounded-up results.
constexpr int kDown = 0, kUp = 1;
template <char Opc>
double rnd(int dir, double a, double b = 0.0) {
  if (dir == kDown && Opc != 's') {
    if constexpr (Opc == '+') a = -a, b = -b;      // -((-a) + (-b))
    else if constexpr (Opc == '-') std::swap(a, b);  // -(b - a)
    else a = -a;                                     // -((-a) * b), -((-a) / b)
  }
  asm volatile("" : "+x"(a), "+x"(b));
  double r;
  if constexpr (Opc == '+') r = a + b;
  else if constexpr (Opc == '-') r = a - b;
  else if constexpr (Opc == '*') r = a * b;
  else if constexpr (Opc == '/') r = a / b;
  else r = std::sqrt(a);
  asm volatile("" : "+x"(r));
  if (dir == kDown) return Opc == 's' ? std::nextafter(r, 0.0) : -r;  // sqrt: one step below the upward root
  return r;
}

// Widen a libm result by 2 ulps outward (glibc is within 1 ulp in round-to-nearest).
double down2(double v) { return std::nextafter(std::nextafter(v, -kInf), -kInf); }
double up2(double v) { return std::nextafter(std::nextafter(v, kInf), kInf); }

// A libm function evaluated in round-to-nearest, where its accuracy is documented.
template <class F>
double nearest(F f, double x) {
  std::fesetround(FE_TONEAREST);
  asm volatile("" : "+x"(x));
  double r = f(x);
  asm volatile("" : "+x"(r));
  std::fesetround(FE_UPWARD);
  return r;
}
double exp_n(double x) { return nearest([](double v) { return std::exp(v); }, x); }
double log_n(double x) { return nearest([](double v) { return std::log(v); }, x); }
double sin_n(double x) { return nearest([](double v) { return std::sin(v); }, x); }
double cos_n(double x) { return nearest([](double v) { return std::cos(v); }, x); }
double tan_n(double x) { return nearest([](double v) { return std::tan(v); }, x); }
double atan_n(double x) { return nearest([](double v) { return std::atan(v); }, x); }

// An end-point product rounded in `mode`; 0 * inf is 0 for interval end
// points ([0,1] * [1,inf] = [0,inf]).
double prod(int mode, double a, double b) {
  double p = rnd<'*'>(mode, a, b);
  return std::isnan(p) ? 0.0 : p;
}

Interval add(Interval a, Interval b) { return {rnd<'+'>(kDown, a.lo, b.lo), rnd<'+'>(kUp, a.hi, b.hi)}; }
Interval sub(Interval a, Interval b) { return {rnd<'-'>(kDown, a.lo, b.hi), rnd<'-'>(kUp, a.hi, b.lo)}; }
Interval mul(Interval a, Interval b) {
  double lo = std::fmin(std::fmin(prod(kDown, a.lo, b.lo), prod(kDown, a.lo, b.hi)),
                        std::fmin(prod(kDown, a.hi, b.lo), prod(kDown, a.hi, b.hi)));
  double hi = std::fmax(std::fmax(prod(kUp, a.lo, b.lo), prod(kUp, a.lo, b.hi)),
                        std::fmax(prod(kUp, a.hi, b.lo), prod(kUp, a.hi, b.hi)));
  return {lo, hi};
}
Interval div(Interval a, Interval b) {
  if (b.lo == 0.0 && b.hi == 0.0) return Interval::empty();
  if (b.lo > 0.0 || b.hi < 0.0) {  // 0 not in b: the four quotients
    double lo = std::fmin(std::fmin(rnd<'/'>(kDown, a.lo, b.lo), rnd<'/'>(kDown, a.lo, b.hi)),
                          std::fmin(rnd<'/'>(kDown, a.hi, b.lo), rnd<'/'>(kDown, a.hi, b.hi)));
    double hi = std::fmax(std::fmax(rnd<'/'>(kUp, a.lo, b.lo), rnd<'/'>(kUp, a.lo, b.hi)),
                          std::fmax(rnd<'/'>(kUp, a.hi, b.lo), rnd<'/'>(kUp, a.hi, b.hi)));
    return {lo, hi};
  }
  // b touches 0 at one end: 1/b is [1/b.hi, +inf] or [-inf, 1/b.lo].
  if (b.lo == 0.0) return mul(a, {rnd<'/'>(kDown, 1.0, b.hi), kInf});
  if (b.hi == 0.0) return mul(a, {-kInf, rnd<'/'>(kUp, 1.0, b.lo)});
  return {-kInf, kInf};  // 0 strictly inside b
}

// Integer power of a non-negative end point, every product rounded in `mode`.
double pown_nonneg(int mode, double v, int n) {
  double r = 1.0;
  for (int i = 0; i < n; ++i) r = rnd<'*'>(mode, r, v);
  return r;
}
Interval powi(Interval a, int n) {
  if (n == 0) return {1.0, 1.0};
  if (n < 0) return div({1.0, 1.0}, powi(a, -n));
  if (n % 2 == 0) {
    double m = std::fmin(std::fabs(a.lo), std::fabs(a.hi));
    double M = std::fmax(std::fabs(a.lo), std::fabs(a.hi));
    if (a.lo <= 0.0 && a.hi >= 0.0) m = 0.0;
    return {pown_nonneg(kDown, m, n), pown_nonneg(kUp, M, n)};
  }
  // Odd: monotone; (-v)^n = -(v^n), so round |v|^n the other way for negative ends.
  auto odd_pow = [n](double v, bool up) {
    if (v >= 0.0) return pown_nonneg(up ? kUp : kDown, v, n);
    return -pown_nonneg(up ? kDown : kUp, -v, n);
  };
  return {odd_pow(a.lo, false), odd_pow(a.hi, true)};
}

Interval sqrt_iv(Interval a) {
  if (a.hi < 0.0) return Interval::empty();
  return {rnd<'s'>(kDown, std::fmax(a.lo, 0.0)), rnd<'s'>(kUp, a.hi)};
}
Interval exp_iv(Interval a) {
  return {std::fmax(0.0, down2(exp_n(a.lo))), up2(exp_n(a.hi))};
}
Interval log_iv(Interval a) {
  if (a.hi <= 0.0) return Interval::empty();
  double lo = a.lo <= 0.0 ? -kInf : down2(log_n(a.lo));
  return {lo, up2(log_n(a.hi))};
}
// Does [lo, hi] contain offset + k*period for some integer k? Errs towards yes.
bool contains_mod(double lo, double hi, double offset, double period) {
  double k = std::ceil((lo - offset) / period - 1e-9);
  return offset + k * period <= hi + 1e-9 * (1.0 + std::fabs(hi));
}
Interval sin_iv(Interval a) {
  if (!(a.hi - a.lo < 2.0 * kPi)) return {-1.0, 1.0};
  double s0 = sin_n(a.lo), s1 = sin_n(a.hi);
  Interval r{down2(std::fmin(s0, s1)), up2(std::fmax(s0, s1))};
  if (contains_mod(a.lo, a.hi, 0.5 * kPi, 2.0 * kPi)) r.hi = 1.0;
  if (contains_mod(a.lo, a.hi, -0.5 * kPi, 2.0 * kPi)) r.lo = -1.0;
  return {std::fmax(r.lo, -1.0), std::fmin(r.hi, 1.0)};
}
Interval cos_iv(Interval a) {
  if (!(a.hi - a.lo < 2.0 * kPi)) return {-1.0, 1.0};
  double c0 = cos_n(a.lo), c1 = cos_n(a.hi);
  Interval r{down2(std::fmin(c0, c1)), up2(std::fmax(c0, c1))};
  if (contains_mod(a.lo, a.hi, 0.0, 2.0 * kPi)) r.hi = 1.0;
  if (contains_mod(a.lo, a.hi, kPi, 2.0 * kPi)) r.lo = -1.0;
  return {std::fmax(r.lo, -1.0), std::fmin(r.hi, 1.0)};
}
Interval tan_iv(Interval a) {
  if (!(a.hi - a.lo < kPi) || contains_mod(a.lo, a.hi, 0.5 * kPi, kPi)) return {-kInf, kInf};
  return {down2(tan_n(a.lo)), up2(tan_n(a.hi))};
}
Interval atan_iv(Interval a) { return {down2(atan_n(a.lo)), up2(atan_n(a.hi))}; }
Interval abs_iv(Interval a) {
  if (a.lo >= 0.0) return a;
  if (a.hi <= 0.0) return {-a.hi, -a.lo};
  return {0.0, std::fmax(-a.lo, a.hi)};
}
// x^y for real y: exp(y * log(x)), defined for x > 0 only (docs/spec.md §2).
Interval pow_iv(Interval a, Interval b) {
  Interval l = log_iv(a);
  if (l.is_empty()) return l;
  return exp_iv(mul(b, l));
}

Interval apply_up(Op op, Interval a, Interval b, int n) {
  switch (op) {
    case Op::Const:
    case Op::VarX:
    case Op::VarY:
    case Op::VarZ: return a;
    case Op::Neg: return {-a.hi, -a.lo};
    case Op::Add: return add(a, b);
    case Op::Sub: return sub(a, b);
    case Op::Mul: return mul(a, b);
    case Op::Div: return div(a, b);
    case Op::PowI: return powi(a, n);
    case Op::Pow: return pow_iv(a, b);
    case Op::Sqrt: return sqrt_iv(a);
    case Op::Exp: return exp_iv(a);
    case Op::Log: return log_iv(a);
    case Op::Sin: return sin_iv(a);
    case Op::Cos: return cos_iv(a);
    case Op::Tan: return tan_iv(a);
    case Op::Atan: return atan_iv(a);
    case Op::Abs: return abs_iv(a);
    case Op::Min: return {std::fmin(a.lo, b.lo), std::fmin(a.hi, b.hi)};
    case Op::Max: return {std::fmax(a.lo, b.lo), std::fmax(a.hi, b.hi)};
  }
  return Interval::empty();
}

}  // namespace

namespace iv {
Interval apply(Op op, Interval a, Interval b, int n) {
  RoundUpward up;
  return apply_up(op, a, b, n);
}
}  // namespace iv

Interval eval_interval(const Expr& e, Interval x, Interval y, Interval z) {
  // Per-thread scratch, reused: the renderer evaluates millions of times,
  // and an allocation per call would be a visible part of its time.
  thread_local std::vector<Interval> v;
  v.resize(e.nodes.size());
  RoundUpward up;
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& nd = e.nodes[i];
    Interval a = nd.a >= 0 ? v[nd.a] : Interval{};
    Interval b = nd.b >= 0 ? v[nd.b] : Interval{};
    switch (nd.op) {
      case Op::Const: v[i] = {nd.lo, nd.hi}; break;
      case Op::VarX: v[i] = x; break;
      case Op::VarY: v[i] = y; break;
      case Op::VarZ: v[i] = z; break;
      default: v[i] = apply_up(nd.op, a, b, nd.n); break;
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
