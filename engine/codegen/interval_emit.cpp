// The interval evaluators, specialised while they are generated.
//
// Theory. Forward-mode differentiation in interval arithmetic carries, per
// node, a value and three gradient components, and the generic IG library
// (shaders/lib/interval_gradient.glsl) computes all four everywhere. But most
// of them are known before the shader runs: a node that does not depend on y
// has dF/dy = 0 exactly, and the derivatives of linear parts are constants
// (d(1 - z - sqrt(2) x)/dx = -sqrt(2)). So the generator tracks, for every
// quantity (a node's value or one gradient component), either a constant it
// knows (a double interval, computed now with outward rounding by
// interval/interval.h; [0, 0] for a structural zero) or the GLSL variable that
// holds it, and then:
//  1. folds ops whose operands are all known, here in double;
//  2. drops the chain rule's terms that hold a zero (0 times anything a
//     box can produce is 0: the enclosed derivatives are finite reals);
//  3. multiplies by a known constant with its sign known (i_mul_pos /
//     i_mul_neg: the end points pair up; x 1 and x -1 are free), and divides
//     by one as a product with its reciprocal's enclosure;
//  4. hands the other ops (div, pow, sqrt, exp, ...) to the IG library, with
//     the known components spelled as constants; a component whose inputs
//     are all zero stays zero.
// Every step encloses what the generic code encloses (the same end-point
// products, or a constant enclosed in double), so soundness carries over;
// the natural evaluator (bc_f_interval) shares the value half.
// On Kummer the interval gradient drops from 58 interval products, 58 sums
// and 8 powers to 23 products (12 of them by constants), 19 sums and 4
// powers, and the casts that use it run in about half the time.
// Polynomial formulas then also defer their rounding (see DeferredEmitter
// below): outside BC_WIDEN_EXACT, the evaluator is emitted twice, the
// deferred body first. The same emitter in a point mode (one float per
// quantity) gives bc_f_point_bound, F at a float point with its a priori
// rounding error: the mean-value form's centre value.
#include "codegen/interval_emit.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <algorithm>
#include <vector>
#include <sstream>

#include "interval/interval.h"

namespace beamcast::codegen {

std::string float_lit(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  std::ostringstream os;
  os << "uintBitsToFloat(0x" << std::hex << u << "u)";
  return os.str();
}
float float_down(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) > v) f = std::nextafter(f, -INFINITY);
  return f;
}
float float_up(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, INFINITY);
  return f;
}

namespace {

// What the generator knows about one quantity: a constant (an enclosing
// double interval), or the GLSL vec2 expression that holds it.
struct Q {
  bool known = false;
  Interval c;
  std::string var;
  static Q constant(Interval c) {
    Q q;
    q.known = true;
    q.c = c;
    return q;
  }
  static Q zero() { return constant({0.0, 0.0}); }
  static Q glsl_var(std::string v) {
    Q q;
    q.var = std::move(v);
    return q;
  }
  bool is(double v) const { return known && c.lo == v && c.hi == v; }
};

// A node: its value and, with gradients, dF/dx, dF/dy, dF/dz.
struct G {
  Q v, d[3];
};

// What both emitters share: the stream they write to, the numbering of
// the names they declare (t0, t1, ...), and library calls returning IG.
class EmitterBase {
 public:
  // A library call returning IG; its fields become quantities.
  std::string emit_ig(const std::string& expr) {
    std::string name = "g" + std::to_string(next_++);
    os_ << "  IG " << name << " = " << expr << ";\n";
    return name;
  }

 protected:
  explicit EmitterBase(std::ostringstream& os) : os_(os) {}
  std::ostringstream& os_;
  int next_ = 0;
};

class Emitter : public EmitterBase {
 public:
  explicit Emitter(std::ostringstream& os) : EmitterBase(os) {}

  std::string glsl(const Q& q) const {
    if (!q.known) return q.var;
    return "vec2(" + float_lit(float_down(q.c.lo)) + ", " + float_lit(float_up(q.c.hi)) + ")";
  }
  Q emit(const std::string& expr) {
    std::string name = "t" + std::to_string(next_++);
    os_ << "  vec2 " << name << " = " << expr << ";\n";
    return Q::glsl_var(name);
  }
  std::string pack(const G& g) const {
    return "IG(" + glsl(g.v) + ", " + glsl(g.d[0]) + ", " + glsl(g.d[1]) + ", " + glsl(g.d[2]) + ")";
  }

  Q neg(const Q& a) { return a.known ? Q::constant({-a.c.hi, -a.c.lo}) : emit("i_neg(" + a.var + ")"); }
  Q add(const Q& a, const Q& b) {
    if (a.is(0.0)) return b;
    if (b.is(0.0)) return a;
    if (a.known && b.known) return Q::constant(iv::apply(Op::Add, a.c, b.c, 0));
    return emit("i_add(" + glsl(a) + ", " + glsl(b) + ")");
  }
  Q sub(const Q& a, const Q& b) {
    if (b.is(0.0)) return a;
    if (a.is(0.0)) return neg(b);
    if (a.known && b.known) return Q::constant(iv::apply(Op::Sub, a.c, b.c, 0));
    return emit("i_sub(" + glsl(a) + ", " + glsl(b) + ")");
  }
  Q mul(const Q& a, const Q& b) {
    if (a.is(0.0) || b.is(0.0)) return Q::zero();
    if (a.known && b.known) return Q::constant(iv::apply(Op::Mul, a.c, b.c, 0));
    if (a.known) return scale(b, a.c);
    if (b.known) return scale(a, b.c);
    return emit("i_mul(" + a.var + ", " + b.var + ")");
  }
  // v times the constant c.
  Q scale(const Q& v, Interval c) {
    if (v.known) return Q::constant(iv::apply(Op::Mul, v.c, c, 0));
    if (c.lo == 1.0 && c.hi == 1.0) return v;
    if (c.lo == -1.0 && c.hi == -1.0) return neg(v);
    float lo = float_down(c.lo), hi = float_up(c.hi);
    if (lo > 0.0f || hi < 0.0f) {
      std::string fn = lo > 0.0f ? "i_mul_pos(" : "i_mul_neg(";
      if (lo == hi) return emit(fn + v.var + ", " + float_lit(lo) + ")");
      return emit(fn + v.var + ", vec2(" + float_lit(lo) + ", " + float_lit(hi) + "))");
    }
    return emit("i_mul(" + v.var + ", " + glsl(Q::constant(c)) + ")");
  }
  // What the shared walk (walk_chain_rule) asks of an emitter.
  Q input(int axis) const { return Q::glsl_var(axis == 0 ? "X" : axis == 1 ? "Y" : "Z"); }
  Q add(const Q& a, const Q& b, bool subtract) { return subtract ? sub(a, b) : add(a, b); }
  static bool takes_powi(int) { return true; }  // i_powi takes any integer power
  Q powi(const Q& a, int n) { return n == 1 ? a : emit("i_powi(" + a.var + ", " + std::to_string(n) + ")"); }
  // 4. The library op.
  bool library(Op op, const G* a, const G* b, bool gradient, G& r) {
    std::string name(info(op).name);
    if (!gradient) {
      r.v = emit("i_" + name + "(" + glsl(a->v) + (b ? ", " + glsl(b->v) : "") + ")");
      return true;
    }
    std::string g = emit_ig("ig_" + name + "(" + pack(*a) + (b ? ", " + pack(*b) : "") + ")");
    r.v = Q::glsl_var(g + ".v");
    for (int c = 0; c < 3; ++c)
      if (!(a->d[c].is(0.0) && (!b || b->d[c].is(0.0)))) r.d[c] = Q::glsl_var(g + "." + "xyz"[c]);
    return true;
  }
};

// The chain rule over the DAG, shared by the per-op and the deferred
// emitters (E: Emitter with quantities Q and nodes G, or DeferredEmitter
// with DQ and DG): v[i] is node i's value and gradient. False where the
// emitter does not take an op (the deferred one: not polynomial).
template <class E, class QT, class GT>
bool walk_chain_rule(const Expr& e, bool gradient, E& em, std::vector<GT>& v) {
  std::vector<bool> live(e.nodes.size(), false);
  live[e.root] = true;
  for (size_t i = e.nodes.size(); i-- > 0;)
    if (live[i]) {
      if (e.nodes[i].a >= 0) live[e.nodes[i].a] = true;
      if (e.nodes[i].b >= 0) live[e.nodes[i].b] = true;
    }
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    if (!live[i]) continue;
    const Node& n = e.nodes[i];
    GT& r = v[i];
    for (QT& d : r.d) d = QT::constant({0.0, 0.0});
    const GT* a = n.a >= 0 ? &v[n.a] : nullptr;
    const GT* b = n.b >= 0 ? &v[n.b] : nullptr;
    switch (n.op) {
      case Op::Const: r.v = QT::constant({n.lo, n.hi}); continue;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: {
        int axis = n.op == Op::VarX ? 0 : n.op == Op::VarY ? 1 : 2;
        r.v = em.input(axis);
        r.d[axis] = QT::constant({1.0, 1.0});
        continue;
      }
      default: break;
    }
    // 1. Every operand known: fold (its derivatives are 0).
    if (a->v.known && (!b || b->v.known)) {
      r.v = QT::constant(iv::apply(n.op, a->v.c, b ? b->v.c : Interval{}, n.n));
      continue;
    }
    switch (n.op) {
      case Op::Neg:
        r.v = em.neg(a->v);
        if (gradient)
          for (int c = 0; c < 3; ++c) r.d[c] = em.neg(a->d[c]);
        continue;
      case Op::Add:
      case Op::Sub: {
        bool sub = n.op == Op::Sub;
        r.v = em.add(a->v, b->v, sub);
        if (gradient)
          for (int c = 0; c < 3; ++c) r.d[c] = em.add(a->d[c], b->d[c], sub);
        continue;
      }
      case Op::Mul:
        r.v = em.mul(a->v, b->v);
        if (gradient)  // (ab)' = a' b + a b'
          for (int c = 0; c < 3; ++c) r.d[c] = em.add(em.mul(a->d[c], b->v), em.mul(a->v, b->d[c]), false);
        continue;
      case Op::PowI: {
        if (!em.takes_powi(n.n)) break;
        r.v = em.powi(a->v, n.n);
        if (!gradient) continue;
        // (a^n)' = n a^(n-1) a'
        double k = static_cast<double>(n.n);
        QT dv = n.n == 1 ? QT::constant({1.0, 1.0}) : em.scale(em.powi(a->v, n.n - 1), {k, k});
        for (int c = 0; c < 3; ++c) r.d[c] = em.mul(a->d[c], dv);
        continue;
      }
      case Op::Div:
        // 3. By a constant without 0: a times the enclosure of 1/b.
        if (b->v.known && (b->v.c.lo > 0.0 || b->v.c.hi < 0.0)) {
          Interval inv = iv::apply(Op::Div, {1.0, 1.0}, b->v.c, 0);
          r.v = em.scale(a->v, inv);
          if (gradient)
            for (int c = 0; c < 3; ++c) r.d[c] = em.scale(a->d[c], inv);
          continue;
        }
        break;
      default: break;
    }
    if (!em.library(n.op, a, b, gradient, r)) return false;
  }
  return true;
}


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
// magnitude, depth 1 (see add). Without that, a surface far from the
// origin got bounds ~1000^2 u wide and could not be culled (the stress
// suite's far_sphere). Where cancellation is the formula's own
// (far_sphere_expanded: x^2 - 2000 x + ...), the bound stays that wide.
// Per op this drops two widenings (two products, sums and comparisons
// each) for one product or sum on the magnitudes.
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
  bool failed = false;   // an op outside the polynomial set on an unknown operand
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
  DQ emit(const std::string& expr, const std::string& mag_expr, int depth, double mag_at_t) {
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
    DQ q = emit((point_ ? "u_pow(" : "u_powi(") + a.var + ", " + std::to_string(n) + ")",
                "u_mag_pow(" + a.mag + ", " + std::to_string(n) + ")", n * a.depth + n - 1,
                std::pow(a.mag_at_t, n));
    q.nonneg = n % 2 == 0 || a.nonneg;
    return q;
  }
  static bool takes_powi(int n) { return n >= 1; }  // a negative power divides
  // Another op: the library's, per-op rounded, on the widened arguments;
  // its result is a new input (and its magnitude goes into the guard).
  bool library(Op op, const DG* a, const DG* b, bool gradient, DG& r) {
    if (point_ || !deferrable_library_op(op)) return false;  // (the point arithmetic: polynomials only)
    std::string name(info(op).name);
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
  std::string guard(bool derivatives = false) const {
    std::string g = "max(max(mX, mY), mZ)";
    for (const std::string& m : guard_) g = "max(" + g + ", " + m + ")";
    if (derivatives)
      for (const std::string& m : guard_d_) g = "max(" + g + ", " + m + ")";
    return g + " <= " + float_lit(static_cast<float>(t_));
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
bool emit_deferred(const Expr& e, bool gradient, bool point, int log2_t, std::ostringstream& os, double* max_mag) {
  DeferredEmitter em(os, std::ldexp(1.0, log2_t), point);
  if (point) os << "  float X = p.x, Y = p.y, Z = p.z;\n  float mX = u_mag_p(X), mY = u_mag_p(Y), mZ = u_mag_p(Z);\n";
  else os << "  float mX = u_mag(X), mY = u_mag(Y), mZ = u_mag(Z);\n";
  std::vector<DG> v(e.nodes.size());
  if (!walk_chain_rule<DeferredEmitter, DQ, DG>(e, gradient, em, v) || em.failed) return false;
  const DG& root = v[e.root];
  const std::string ok = em.guard();
  // (bc_empty: a library op's argument was wholly outside its domain.)
  if (gradient) {
    os << "  bool bc_ok = " << ok << ", bc_ok_d = " << em.guard(true) << ";\n";
    auto d = [&](const DQ& q) { return "bc_ok_d ? " + em.out(q) + " : IV_ENTIRE"; };
    os << "  return IG(bc_ok ? " << em.out(root.v) << " : IV_ENTIRE, " << d(root.d[0]) << ", " << d(root.d[1]) << ", "
       << d(root.d[2]) << ");\n";
  }
  else
    os << "  return " << (point ? "" : "bc_empty ? IV_EMPTY : ") << ok << " ? " << em.out(root.v) << " : IV_ENTIRE;\n";
  *max_mag = em.max_mag;
  return true;
}

// The deferred body with the largest T that keeps every magnitude bound
// below 2^100, or "" where deferred rounding does not apply.
std::string deferred_body(const Expr& e, bool gradient, bool point = false) {
  int best = -1;
  std::string body;
  for (int k = 10; k <= 60; k += 2) {  // T = 2^10 .. 2^60
    std::ostringstream os;
    double m = 0.0;
    if (!emit_deferred(e, gradient, point, k, os, &m)) return "";
    if (!(m < std::ldexp(1.0, 100))) break;
    best = k;
    body = os.str();
  }
  return best < 0 ? "" : body;
}
}  // namespace

std::string generate_interval_evaluator(const Expr& e, bool gradient) {
  std::ostringstream os;
  os << "// Generated from: " << e.formula << "\n"
     << (gradient ? "IG bc_f_interval_gradient" : "vec2 bc_f_interval") << "(vec2 X, vec2 Y, vec2 Z) {\n"
     << "  bc_empty = false;\n";
  // Deferred rounding where it applies, except with exact widening
  // (BC_WIDEN_EXACT), which keeps the per-op reference.
  const std::string deferred = deferred_body(e, gradient);
  if (!deferred.empty()) os << "#if !BC_WIDEN_EXACT\n" << deferred << "#else\n";
  Emitter em(os);
  std::vector<G> v(e.nodes.size());
  walk_chain_rule<Emitter, Q, G>(e, gradient, em, v);  // the per-op emitter takes every op
  const G& root = v[e.root];
  if (gradient)
    os << "  return IG(" << em.glsl(root.v) << ", " << em.glsl(root.d[0]) << ", " << em.glsl(root.d[1]) << ", "
       << em.glsl(root.d[2]) << ");\n";
  else
    os << "  return bc_empty ? IV_EMPTY : " << em.glsl(root.v) << ";\n";
  if (!deferred.empty()) os << "#endif\n";
  os << "}\n";
  return os.str();
}

std::string generate_point_bound_evaluator(const Expr& e) {
  std::ostringstream os;
  os << "// Generated from: " << e.formula << "\n"
     << "vec2 bc_f_point_bound(vec3 p) {\n";
  // The point arithmetic where deferred rounding applies (a polynomial),
  // else, and with exact widening, the interval evaluator on the point.
  const std::string deferred = deferred_body(e, false, true);
  if (!deferred.empty()) os << "#if !BC_WIDEN_EXACT\n" << deferred << "#else\n";
  os << "  return bc_f_interval(vec2(p.x), vec2(p.y), vec2(p.z));\n";
  if (!deferred.empty()) os << "#endif\n";
  os << "}\n";
  return os.str();
}

}  // namespace beamcast::codegen
