// Deferred rounding. For a formula of +, -, *, positive integer powers and
// constants (after folding), every end point the interval evaluator
// computes is a sum-and-product expression of the input end points and
// float constants, so its float error obeys the classic a priori bound
// (Higham, "Accuracy and Stability of Numerical Algorithms", 3.1): with
// unit roundoff u = 2^-24 and a quantity of depth d (the number of
// roundings that compound into it: d_a + d_b + 1 for a product, max(d_a,
// d_b) + 1 for a sum, n d_a + n - 1 for a^n), the computed end point is
// within gamma_d M of the exact one, gamma_d = d u / (1 - d u), where M is
// the same formula evaluated on magnitudes (|a| + |b| for a +- b, |a| |b|
// for a b, |a|^n, |c| for a constant, max |end point| for an input). Each
// quantity's M is computed next to it in float (GLSL variables m*), and
// only the outputs are widened, by (d + 2) 2^-24 M (room for M's own
// rounding; the inputs and constants count as depth 1). An output that is
// provably >= 0 (x^2 + y^2) keeps its lower bound >= 0. Where
// denormals flush to 0 a result may lose FLT_MIN = 2^-24 * 2^-102 more: every M
// is kept >= 2^-102 (IV_MAG_FLOOR), so u M covers it. No quantity may
// overflow, or the bound is void: the generator finds the largest input
// magnitude T (a power of 2) at which every M stays below 2^100, computed
// here in double, and the evaluator returns the whole line for a box that
// reaches past T. sqrt, exp, sin, cos, atan, abs, min and max (bounded for
// bounded arguments) run as the library's per-op rounded ops on widened
// arguments, and their results enter as new inputs (depth 1, their
// magnitudes checked against T too). Where the formula has other ops
// (poles, logarithms: infinite bounds would fail the guard), or T < 2^10
// (degree ~12 and up), the per-op rounding of the library stays.
// A sum of two exact operands (x - 1000) is rebased: its bound is its own
// magnitude, depth 1 (see add). Without it a surface far from the origin
// would get bounds ~1000^2 u wide and could not be culled (the stress
// suite's far_sphere). Where cancellation is the formula's own
// (far_sphere_expanded: x^2 - 2000 x + ...), the bound stays that wide.
// Per op this drops two widenings (two products, sums and comparisons
// each) for one product or sum on the magnitudes.
#include "codegen/deferred_emit.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "codegen/chain_rule.h"
#include "codegen/interval_emit.h"
#include "codegen/powers.h"
#include "interval/interval.h"

namespace beamcast::codegen {
namespace {

struct DQ {
  bool known = false;
  Interval c;       // known: the constant's enclosure
  std::string var;  // unknown: its vec2
  std::string mag;  // unknown: its magnitude bound (a float variable)
  int depth = 1;
  bool nonneg = false;    // provably >= 0 (an even power, sums and products of such)
  bool exact = false;     // an input or a library result as it is: a sound enclosure, no rounding to widen
  double mag_at_t = 0.0;  // its magnitude bound when every input is T (in double)
  static DQ constant(Interval c) {
    DQ q;
    q.known = true;
    q.c = c;
    q.nonneg = c.lo >= 0.0;
    q.mag_at_t = std::fmax(std::fabs(c.lo), std::fabs(c.hi));
    return q;
  }
  bool is(double v) const { return known && c.lo == v && c.hi == v; }
};

// Library ops the deferred arithmetic takes as new inputs: bounded for
// bounded arguments, so the magnitude guard stays meaningful. (Poles and
// logarithms give infinite bounds, which would fail the guard and lose the
// per-op code's half-bounded answers such as [1, inf]: those formulas keep
// the per-op rounding.)
bool deferrable_library_op(Op op) {
  switch (op) {
    case Op::Sqrt:
    case Op::Exp:
    case Op::Sin:
    case Op::Cos:
    case Op::Atan:
    case Op::Abs:
    case Op::Min:
    case Op::Max: return true;
    default: return false;
  }
}

struct DG {
  DQ v, d[3];
};

class DeferredEmitter : public EmitterBase {
 public:
  // `point`: the inputs are a float point (X, Y, Z floats), every quantity
  // a float, and the output F's enclosure there (bc_f_point_bound).
  DeferredEmitter(std::ostringstream& os, double t, bool point = false) : EmitterBase(os), t_(t), point_(point) {}
  static constexpr int kMaxDepth = 2000;
  bool failed = false;   // an op outside the polynomial set on an unknown operand, or too deep
  double max_mag = 0.0;  // the largest magnitude bound at input magnitude T

  // A constant's enclosure, as the output or as an interval operand.
  std::string glsl(const DQ& q) const {
    if (!q.known) return q.var;
    return "vec2(" + float_lit(float_down(q.c.lo)) + ", " + float_lit(float_up(q.c.hi)) + ")";
  }
  // An operand of the point arithmetic: a constant as its nearest float c~,
  // which counts as one rounding (|c - c~| <= 2^-24 |c~| for every c of its
  // enclosure; otherwise this emitter fails and the fallback serves).
  std::string operand(const DQ& q) {
    if (!point_) return glsl(q);
    if (!q.known) return q.var;
    return float_lit(nearest(q.c));
  }
  float nearest(Interval c) {
    float ct = static_cast<float>(0.5 * (c.lo + c.hi));
    if (std::fmax(std::fabs(c.lo - ct), std::fabs(c.hi - ct)) > std::ldexp(std::fabs(static_cast<double>(ct)), -24))
      failed = true;
    return ct;
  }
  std::string mag(const DQ& q) const {
    if (!q.known) return q.mag;
    return float_lit(std::fmax(float_up(q.mag_at_t), std::ldexp(1.0f, -102)));  // at least IV_MAG_FLOOR
  }
  DQ input(int axis) {
    DQ q;
    q.var = axis == 0 ? "X" : axis == 1 ? "Y" : "Z";
    q.mag = axis == 0 ? "mX" : axis == 1 ? "mY" : "mZ";
    q.mag_at_t = t_;
    q.exact = true;
    return q;
  }
  // A parameter slot. In intervals its float enclosure, exact like an
  // input (the host moves denormal end points outward); in the point
  // arithmetic its nearest float, one rounding like a constant's where the
  // host found |c - c~| <= 2^-24 |c~| for every slot (the header's x; else
  // its magnitude reads as infinite). The generator takes it as at most T
  // in magnitude, so the guard checks it like a library result: past T the
  // answer is the whole line (sound; one code path, since lavapipe would
  // run a fallback's code on every lane).
  DQ slot(int k) {
    const std::string n = std::to_string(next_++);
    const std::string ref = slot_ref(k);
    if (point_)
      os_ << "  float t" << n << " = " << ref << ".z;\n  float m" << n << " = bc_p0.x != 0.0 ? u_mag_p(t" << n
          << ") : IV_INF;\n";
    else os_ << "  vec2 t" << n << " = " << ref << ".xy;\n  float m" << n << " = u_mag(t" << n << ");\n";
    guard_.push_back("m" + n);
    DQ q;
    q.var = "t" + n;
    q.mag = "m" + n;
    q.mag_at_t = t_;
    q.exact = !point_;
    return q;
  }
  DQ emit(const std::string& expr, const std::string& mag_expr, int depth, double mag_at_t) {
    // out()'s widening factor (d + 2) u holds for d < 2000 only: deeper
    // formulas keep the per-op rounding.
    if (depth >= kMaxDepth) failed = true;
    std::string n = std::to_string(next_++);
    os_ << (point_ ? "  float t" : "  vec2 t") << n << " = " << expr << ";\n  float m" << n << " = " << mag_expr << ";\n";
    DQ q;
    q.var = "t" + n;
    q.mag = "m" + n;
    q.depth = depth;
    q.mag_at_t = mag_at_t;
    max_mag = std::fmax(max_mag, mag_at_t);
    return q;
  }

  DQ neg(const DQ& a) {
    if (a.known) return DQ::constant({-a.c.hi, -a.c.lo});
    DQ q = a;  // no rounding: the same magnitude, depth and exactness
    q.var = (point_ ? "(-" : "i_neg(") + a.var + ")";
    q.nonneg = false;
    return q;
  }
  DQ add(const DQ& a, const DQ& b, bool subtract = false) {
    if (b.is(0.0)) return a;
    if (a.is(0.0)) return subtract ? neg(b) : b;
    if (a.known && b.known) return DQ::constant(iv::apply(subtract ? Op::Sub : Op::Add, a.c, b.c, 0));
    const std::string sum = point_ ? "(" + operand(a) + (subtract ? " - " : " + ") + operand(b) + ")"
                                   : (subtract ? "u_sub(" : "u_add(") + glsl(a) + ", " + glsl(b) + ")";
    // Rebasing: both operands exact (an input, a library result, a normal
    // float constant), so the sum's only errors are its own rounding and
    // the flush of a denormal operand (FLT_MIN each): the bound is the
    // result's own magnitude, depth 1, not |a| + |b|. For x - 1000 on a
    // box near x = 1000 that is ~1 instead of ~2000, which keeps a surface
    // far from the origin as tight as per-op rounding does.
    if (exact_operand(a) && exact_operand(b)) {
      std::string n = std::to_string(next_);
      DQ q = emit(sum, (point_ ? "u_mag_rebased_p(t" : "u_mag_rebased(t") + n + ")", 1, a.mag_at_t + b.mag_at_t);
      q.nonneg = !subtract && a.nonneg && b.nonneg;
      return q;
    }
    DQ q = emit(sum, mag(a) + " + " + mag(b), std::max(a.depth, b.depth) + 1, a.mag_at_t + b.mag_at_t);
    q.nonneg = !subtract && a.nonneg && b.nonneg;
    return q;
  }
  // An input, a library result, or a constant whose float end points are
  // 0 or normal (a denormal constant could flush); in the point arithmetic
  // only a constant that is one such float (c~ = c).
  bool exact_operand(const DQ& q) const {
    if (!q.known) return q.exact;
    auto normal_or_zero = [](float f) { return f == 0.0f || std::fabs(f) >= std::ldexp(1.0f, -126); };
    if (point_ && !(q.c.lo == q.c.hi && static_cast<double>(static_cast<float>(q.c.lo)) == q.c.lo)) return false;
    return normal_or_zero(float_down(q.c.lo)) && normal_or_zero(float_up(q.c.hi));
  }
  DQ mul(const DQ& a, const DQ& b) {
    if (a.is(0.0) || b.is(0.0)) return DQ::constant({0.0, 0.0});
    if (a.known && b.known) return DQ::constant(iv::apply(Op::Mul, a.c, b.c, 0));
    if (a.known) return scale(b, a.c);
    if (b.known) return scale(a, b.c);
    DQ q = emit(point_ ? "(" + a.var + " * " + b.var + ")" : "u_mul(" + a.var + ", " + b.var + ")", "u_mag_mul(" + a.mag + ", " + b.mag + ")",
                a.depth + b.depth + 1, a.mag_at_t * b.mag_at_t);
    q.nonneg = a.nonneg && b.nonneg;
    return q;
  }
  DQ scale(const DQ& v, Interval c) {
    if (v.known) return DQ::constant(iv::apply(Op::Mul, v.c, c, 0));
    if (c.lo == 1.0 && c.hi == 1.0) return v;
    if (c.lo == -1.0 && c.hi == -1.0) return neg(v);
    DQ k = DQ::constant(c);
    float lo = float_down(c.lo), hi = float_up(c.hi);
    std::string e;
    if (point_) {
      e = "(" + v.var + " * " + float_lit(nearest(c)) + ")";
    } else if (lo > 0.0f || hi < 0.0f) {
      std::string fn = lo > 0.0f ? "u_mul_pos(" : "u_mul_neg(";
      e = lo == hi ? fn + v.var + ", " + float_lit(lo) + ")"
                   : fn + v.var + ", vec2(" + float_lit(lo) + ", " + float_lit(hi) + "))";
    } else {
      e = "u_mul(" + v.var + ", " + glsl(k) + ")";
    }
    DQ q = emit(e, "u_mag_mul(" + v.mag + ", " + mag(k) + ")", v.depth + k.depth + 1, v.mag_at_t * k.mag_at_t);
    q.nonneg = v.nonneg && c.lo >= 0.0;
    return q;
  }
  DQ powi(const DQ& a, int n) {
    if (n == 1) return a;
    DQ q = emit(pow_call(point_ ? PowKind::DeferredP : PowKind::Deferred, n, a.var, defs),
                pow_call(PowKind::MagPow, n, a.mag, defs), n * a.depth + n - 1,
                std::pow(a.mag_at_t, n));
    q.nonneg = n % 2 == 0 || a.nonneg;
    return q;
  }
  // A negative power divides; past 64 the magnitude guard fails anyway
  // (T^n > 2^100 for T >= 2^10), and n * depth must not overflow.
  static bool takes_powi(int n) { return n >= 1 && n <= 64; }
  // Another op: the library's, per-op rounded, on the widened arguments;
  // its result is a new input (and its magnitude goes into the guard).
  bool library(Op op, const DG* a, const DG* b, bool gradient, DG& r) {
    if (point_ || !deferrable_library_op(op)) return false;  // (the point arithmetic: polynomials only)
    std::string name(info(op).name);
    if (cap && !gradient && (op == Op::Min || op == Op::Max)) {  // laid out with its blocks, as library_result
      const std::string n = std::to_string(next_++);
      os_ << "  vec2 t" << n << ";\n  float m" << n << ";\n";
      cap->choice_of[cap->cur] = static_cast<int>(cap->choices.size());
      cap->choices.push_back({cap->cur, op, out(a->v), out(b->v), "t" + n, "m" + n});
      guard_.push_back("m" + n);
      DQ q;
      q.var = "t" + n;
      q.mag = "m" + n;
      q.mag_at_t = t_;
      q.exact = true;
      r.v = q;
      return true;
    }
    if (!gradient) {
      r.v = library_result("i_" + name + "(" + out(a->v) + (b ? ", " + out(b->v) : "") + ")");
      return true;
    }
    std::string g = emit_ig("ig_" + name + "(" + pack_out(*a) + (b ? ", " + pack_out(*b) : "") + ")");
    r.v = library_result(g + ".v");
    for (int c = 0; c < 3; ++c)
      if (!(a->d[c].is(0.0) && (!b || b->d[c].is(0.0)))) r.d[c] = library_result(g + "." + "xyz"[c], true);
    return true;
  }
  // The result of a library op (rounded outward per op): a new input of
  // the deferred arithmetic, depth 1, whose magnitude the guard checks too.
  // (`derivative`: a component of an interval gradient: only derivative
  // outputs depend on it, so only their guard checks it; a value may be
  // bounded where its derivative is not, as sqrt at 0.)
  DQ library_result(const std::string& expr, bool derivative = false) {
    std::string n = std::to_string(next_++);
    os_ << "  vec2 t" << n << " = " << expr << ";\n  float m" << n << " = u_mag(t" << n << ");\n";
    (derivative ? guard_d_ : guard_).push_back("m" + n);
    DQ q;
    q.var = "t" + n;
    q.mag = "m" + n;
    q.mag_at_t = t_;
    q.exact = true;
    return q;
  }
  std::string pack_out(const DG& g) const {
    return "IG(" + out(g.v) + ", " + out(g.d[0]) + ", " + out(g.d[1]) + ", " + out(g.d[2]) + ")";
  }
  // Every input and library result the outputs depend on is at most T in
  // magnitude (values; with `derivatives` also the gradients' components).
  // Past 16 terms the maximum is accumulated in statements (`name`), not
  // nested: an expression nested as deep as the formula has library ops
  // would cost quadratic time here and deep recursion in the GLSL compiler.
  std::string guard(bool derivatives = false) const {
    std::vector<std::string> ms = guard_;
    if (derivatives) ms.insert(ms.end(), guard_d_.begin(), guard_d_.end());
    const std::string t = " <= " + float_lit(static_cast<float>(t_));
    if (ms.size() > 16) {
      const std::string name = derivatives ? "bc_guard_d" : "bc_guard";
      os_ << "  float " << name << " = max(max(mX, mY), mZ);\n";
      for (const std::string& m : ms) os_ << "  " << name << " = max(" << name << ", " << m << ");\n";
      return name + t;
    }
    std::string g = "max(max(mX, mY), mZ)";
    for (const std::string& m : ms) g = "max(" + g + ", " + m + ")";
    return g + t;
  }

  // The output: widened by its error bound (a constant is exact), and
  // kept >= 0 where it provably is.
  std::string out(const DQ& q) const {
    if (q.known) return glsl(q);
    if (q.exact) return point_ ? "vec2(" + q.var + ")" : q.var;
    // gamma_d / (1 - gamma_d) <= (d + 1) u for d < 2000, covering M's own
    // rounding and the product m c's: (d + 2) u keeps an ulp to spare.
    std::string w = (point_ ? "u_widen_p(" : "u_widen(") + q.var + ", " + q.mag + ", " +
                    float_lit(static_cast<float>((q.depth + 2) * std::ldexp(1.0, -24))) + ")";
    return q.nonneg ? "u_nonneg(" + w + ")" : w;
  }

 private:
  double t_;
  bool point_;
  std::vector<std::string> guard_, guard_d_;
};

// Emits the deferred-rounding body for input magnitude bound T (2^log2_t);
// false if the formula has ops deferred rounding does not take. `point`:
// the body of bc_f_point_bound (no gradient).
bool emit_deferred(const Expr& e, bool gradient, bool point, int log2_t, std::ostringstream& os, double* max_mag,
                   std::string* defs, Capture* cap = nullptr) {
  DeferredEmitter em(os, std::ldexp(1.0, log2_t), point);
  em.cap = cap;
  if (point) os << "  float X = p.x, Y = p.y, Z = p.z;\n  float mX = u_mag_p(X), mY = u_mag_p(Y), mZ = u_mag_p(Z);\n";
  else os << "  float mX = u_mag(X), mY = u_mag(Y), mZ = u_mag(Z);\n";
  std::vector<DG> v(e.nodes.size());
  if (!walk_chain_rule<DeferredEmitter, DQ, DG>(e, gradient, em, v) || em.failed) return false;
  em.flush();
  if (cap) cap->cur = -1;  // what follows is the tail
  const DG& root = v[e.root];
  const std::string ok = em.guard();
  // (bc_empty: a library op's argument was wholly outside its domain.)
  if (gradient) {
    const std::string ok_d = em.guard(true);
    os << "  bool bc_ok = " << ok << ", bc_ok_d = " << ok_d << ";\n";
    auto d = [&](const DQ& q) { return "bc_ok_d ? " + em.out(q) + " : IV_ENTIRE"; };
    os << "  return IG(bc_ok ? " << em.out(root.v) << " : IV_ENTIRE, " << d(root.d[0]) << ", " << d(root.d[1]) << ", "
       << d(root.d[2]) << ");\n";
  }
  else
    os << "  return " << (point ? "" : "bc_empty ? IV_EMPTY : ") << ok << " ? " << em.out(root.v) << " : IV_ENTIRE;\n";
  *max_mag = em.max_mag;
  *defs = em.defs;
  return true;
}
}  // namespace

bool deferred_pruned_body(const Expr& e, Capture& cap) {
  int best = -1;
  for (int k = 10; k <= 60; k += 2) {  // the T deferred_body takes
    std::ostringstream os;
    double m = 0.0;
    std::string d;
    if (!emit_deferred(e, false, false, k, os, &m, &d)) return false;
    if (!(m < std::ldexp(1.0, 100))) break;
    best = k;
  }
  if (best < 0) return false;
  std::ostringstream os;
  double m = 0.0;
  if (!emit_deferred(e, false, false, best, os, &m, &cap.defs, &cap)) return false;
  cap.tail = os.str();
  return true;
}

std::string deferred_body(const Expr& e, bool gradient, bool point, std::string* defs) {
  int best = -1;
  std::string body, best_defs;
  for (int k = 10; k <= 60; k += 2) {  // T = 2^10 .. 2^60
    std::ostringstream os;
    double m = 0.0;
    std::string d;
    if (!emit_deferred(e, gradient, point, k, os, &m, &d)) return "";
    if (!(m < std::ldexp(1.0, 100))) break;
    best = k;
    body = os.str();
    best_defs = std::move(d);
  }
  if (best < 0) return "";
  *defs += best_defs;
  return body;
}

}  // namespace beamcast::codegen
