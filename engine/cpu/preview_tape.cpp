// PreviewTape: see preview_tape.h.
#include "cpu/preview_tape.h"

#include <xmmintrin.h>

#include <cmath>
#include <limits>

namespace beamcast {

int g_preview_tape_mutation = 0;

namespace {

// The common ops inline, each the very operations interval/interval.cpp
// applies (so the same end points, bit for bit: the tests compare), without
// its call and switch: with the rounding mode upward, a lower end is the
// negated upper end of the negated operation. The empty asm statements pin
// operands in place against reordering across the mode switch (see rnd()
// there).
inline double up_add(double a, double b) {
  asm volatile("" : "+x"(a), "+x"(b));
  double r = a + b;
  asm volatile("" : "+x"(r));
  return r;
}
inline double up_sub(double a, double b) {
  asm volatile("" : "+x"(a), "+x"(b));
  double r = a - b;
  asm volatile("" : "+x"(r));
  return r;
}
inline double up_mul(double a, double b) {
  asm volatile("" : "+x"(a), "+x"(b));
  double r = a * b;
  asm volatile("" : "+x"(r));
  return std::isnan(r) ? 0.0 : r;  // 0 * inf is 0 for interval end points
}
inline double down_mul(double a, double b) { return -up_mul(-a, b); }

// The products are never NaN (0 * inf is 0), so a comparison picks what
// fmin and fmax would (up to the sign of a zero end, which no op tells apart).
inline double min2(double a, double b) { return b < a ? b : a; }
inline double max2(double a, double b) { return b > a ? b : a; }
inline Interval mul(Interval a, Interval b) {
  const double lo = min2(min2(down_mul(a.lo, b.lo), down_mul(a.lo, b.hi)), min2(down_mul(a.hi, b.lo), down_mul(a.hi, b.hi)));
  const double hi = max2(max2(up_mul(a.lo, b.lo), up_mul(a.lo, b.hi)), max2(up_mul(a.hi, b.lo), up_mul(a.hi, b.hi)));
  return {lo, hi};
}

// The SSE rounding mode alone (MXCSR bits 13-14), which is all double
// arithmetic on x86-64 reads: far cheaper than fesetround, which also sets
// the x87 unit. A tape with an op whose library rule calls fesetround
// (Tape::needs_fenv) uses iv::RoundUpward instead, so the x87 mode is left
// as it was found either way.
constexpr unsigned kRoundingBits = 0x6000u, kRoundUp = 0x4000u;
struct SseRoundUpward {
  unsigned saved;
  SseRoundUpward() : saved(_mm_getcsr()) {
    _mm_setcsr((saved & ~kRoundingBits) | kRoundUp);
    asm volatile("" ::: "memory");
  }
  ~SseRoundUpward() {
    asm volatile("" ::: "memory");
    _mm_setcsr(saved);
  }
};
// exp and log in round-to-nearest, where glibc documents their accuracy,
// widened by 2 ulps: interval.cpp's exp_iv and log_iv, with the mode
// switched through MXCSR.
template <class F>
inline double nearest(F f, double x) {
  const unsigned up = _mm_getcsr();
  _mm_setcsr(up & ~kRoundingBits);
  asm volatile("" : "+x"(x));
  double r = f(x);
  asm volatile("" : "+x"(r));
  _mm_setcsr(up);
  return r;
}
constexpr double kInf = std::numeric_limits<double>::infinity();
inline double down2(double v) { return std::nextafter(std::nextafter(v, -kInf), -kInf); }
inline double up2(double v) { return std::nextafter(std::nextafter(v, kInf), kInf); }
inline Interval exp_iv(Interval a) {
  auto e = [](double v) { return std::exp(v); };
  return {std::fmax(0.0, down2(nearest(e, a.lo))), up2(nearest(e, a.hi))};
}
inline Interval log_iv(Interval a) {
  if (a.hi <= 0.0) return Interval::empty();
  auto l = [](double v) { return std::log(v); };
  return {a.lo <= 0.0 ? -kInf : down2(nearest(l, a.lo)), up2(nearest(l, a.hi))};
}

bool needs_fenv(Op op) {
  return op == Op::Sin || op == Op::Cos || op == Op::Tan || op == Op::Atan || op == Op::Pow;
}
inline Interval square(Interval a) {
  double m = std::fmin(std::fabs(a.lo), std::fabs(a.hi));
  const double M = std::fmax(std::fabs(a.lo), std::fabs(a.hi));
  if (a.lo <= 0.0 && a.hi >= 0.0) m = 0.0;
  return {down_mul(m, m), up_mul(M, M)};  // pown_nonneg's 1 * m * m: the first product is exact
}

}  // namespace

PreviewTape make_preview_tape(const Expr& e) {
  PreviewTape t;
  if (e.root < 0) return t;
  // Only what the root reaches: the tape is F's, whatever else the DAG holds.
  std::vector<char> live(e.nodes.size(), 0);
  live[e.root] = 1;
  for (int i = e.root; i >= 0; --i) {
    if (!live[i]) continue;
    const Node& nd = e.nodes[i];
    if (nd.a >= 0) live[nd.a] = 1;
    if (nd.b >= 0) live[nd.b] = 1;
  }
  std::vector<int> slot(e.nodes.size(), -1);
  for (int i = 0; i <= e.root; ++i) {
    if (!live[i]) continue;
    const Node& nd = e.nodes[i];
    PreviewTape::Ins in;
    in.op = nd.op;
    in.a = nd.a >= 0 ? slot[nd.a] : -1;
    in.b = nd.b >= 0 ? slot[nd.b] : -1;
    in.n = nd.n;
    in.lo = nd.lo;
    in.hi = nd.hi;
    if (nd.op == Op::Param) {  // one value a frame: a constant to the tape
      in.op = Op::Const;
      in.lo = in.hi = e.param_values[nd.n];
    }
    slot[i] = static_cast<int>(t.ins.size());
    t.ins.push_back(in);
    t.needs_fenv |= needs_fenv(in.op);
  }
  return t;
}

namespace {
Interval run(const PreviewTape& t, Interval x, Interval y, Interval z, std::vector<Interval>& v,
             std::vector<Choice>* choices);
}  // namespace

Interval eval_tape(const PreviewTape& t, Interval x, Interval y, Interval z, std::vector<Interval>& v,
                   std::vector<Choice>* choices) {
  const size_t n = t.ins.size();
  if (n == 0) return Interval::empty();
  v.resize(n);
  if (choices) choices->assign(n, Choice::Both);
  if (t.needs_fenv) {
    iv::RoundUpward up;
    return run(t, x, y, z, v, choices);
  }
  SseRoundUpward up;
  return run(t, x, y, z, v, choices);
}

namespace {
Interval run(const PreviewTape& t, Interval x, Interval y, Interval z, std::vector<Interval>& v,
             std::vector<Choice>* choices) {
  const size_t n = t.ins.size();
  for (size_t i = 0; i < n; ++i) {
    const PreviewTape::Ins& in = t.ins[i];
    Interval r;
    switch (in.op) {
      case Op::Const: r = {in.lo, in.hi}; break;
      case Op::VarX: r = x; break;
      case Op::VarY: r = y; break;
      case Op::VarZ: r = z; break;
      case Op::Neg: r = {-v[in.a].hi, -v[in.a].lo}; break;
      case Op::Add:
        r = {-up_add(-v[in.a].lo, -v[in.b].lo), up_add(v[in.a].hi, v[in.b].hi)};
        if (g_preview_tape_mutation == 2) r.hi = r.lo + 0.5 * (r.hi - r.lo);
        break;
      case Op::Sub: r = {-up_sub(v[in.b].hi, v[in.a].lo), up_sub(v[in.a].hi, v[in.b].lo)}; break;
      case Op::Mul: r = mul(v[in.a], v[in.b]); break;
      case Op::Exp: r = exp_iv(v[in.a]); break;
      case Op::Log: r = log_iv(v[in.a]); break;
      case Op::PowI:
        if (in.n != 2) r = iv::apply_upward(in.op, v[in.a], Interval{}, in.n);
        else r = square(v[in.a]);
        break;
      case Op::Min:
      case Op::Max: {
        const Interval a = v[in.a], b = v[in.b];
        r = iv::apply_upward(in.op, a, b, in.n);
        if (choices && !a.is_empty() && !b.is_empty()) {
          // Strictly: at a tie either side may be F's value, and both must stay.
          const bool lower = g_preview_tape_mutation == 1;
          const bool a_below = lower ? a.lo < b.lo : a.hi < b.lo, b_below = lower ? b.lo < a.lo : b.hi < a.lo;
          if (in.op == Op::Min) (*choices)[i] = a_below ? Choice::Left : b_below ? Choice::Right : Choice::Both;
          else (*choices)[i] = b_below ? Choice::Left : a_below ? Choice::Right : Choice::Both;
        }
        break;
      }
      default:
        r = iv::apply_upward(in.op, in.a >= 0 ? v[in.a] : Interval{}, in.b >= 0 ? v[in.b] : Interval{}, in.n);
        break;
    }
    // An empty sub-expression makes F undefined on the whole box.
    if (r.is_empty()) {
      if (choices) choices->assign(n, Choice::Both);
      return Interval::empty();
    }
    v[i] = r;
  }
  return v[n - 1];
}

}  // namespace

PreviewTape prune_tape(const PreviewTape& t, const std::vector<Choice>& choices) {
  const int n = static_cast<int>(t.ins.size());
  PreviewTape out;
  if (n == 0) return out;
  // alias[i]: the instruction i's value is, once decided min/max are
  // replaced by their winning side (which is earlier, so already resolved).
  std::vector<int> alias(n);
  for (int i = 0; i < n; ++i) {
    const Choice c = choices.size() == t.ins.size() ? choices[i] : Choice::Both;
    alias[i] = c == Choice::Left ? alias[t.ins[i].a] : c == Choice::Right ? alias[t.ins[i].b] : i;
  }
  std::vector<char> live(n, 0);
  live[alias[n - 1]] = 1;
  for (int i = n - 1; i >= 0; --i) {
    if (!live[i] || alias[i] != i) continue;
    const PreviewTape::Ins& in = t.ins[i];
    if (in.a >= 0) live[alias[in.a]] = 1;
    if (in.b >= 0) live[alias[in.b]] = 1;
  }
  std::vector<int> slot(n, -1);
  out.ins.reserve(n);
  for (int i = 0; i < n; ++i) {
    if (!live[i] || alias[i] != i) continue;
    PreviewTape::Ins in = t.ins[i];
    if (in.a >= 0) in.a = slot[alias[in.a]];
    if (in.b >= 0) in.b = slot[alias[in.b]];
    slot[i] = static_cast<int>(out.ins.size());
    out.ins.push_back(in);
    out.needs_fenv |= needs_fenv(in.op);
  }
  // The root must stay last: it is alias[n - 1], the last live instruction.
  return out;
}

}  // namespace beamcast
