// CPU reference interval arithmetic (double, directed rounding with
// fesetround; see rnd() for why -frounding-math alone is not enough).
#include "interval/interval.h"

#include <cmath>
#include <vector>

namespace beamcast {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

using iv::RoundUpward;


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

// Integer power of a non-negative end point, every product rounded in
// `mode` (products of non-negative numbers are monotone, so each rounding
// in one direction keeps the bound). Small n by n products; larger n by
// repeated squaring, in O(log n) products.
double pown_nonneg(int mode, double v, int n) {
  double r = 1.0;
  if (n <= 64) {
    for (int i = 0; i < n; ++i) r = rnd<'*'>(mode, r, v);
    return r;
  }
  for (double sq = v; n > 0; n >>= 1) {
    if (n & 1) r = rnd<'*'>(mode, r, sq);
    if (n > 1) sq = rnd<'*'>(mode, sq, sq);
  }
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
    case Op::Param:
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
Interval apply_upward(Op op, Interval a, Interval b, int n) { return apply_up(op, a, b, n); }
}  // namespace iv

}  // namespace beamcast
