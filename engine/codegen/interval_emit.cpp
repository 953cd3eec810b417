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
// On the classic surfaces most gradient terms are zeros or constants, so
// the specialised gradient does a fraction of the generic one's work.
// Polynomial formulas then also defer their rounding (deferred_emit.cpp):
// outside BC_WIDEN_EXACT, the evaluator is emitted twice, the deferred body
// first. The same emitter in a point mode (one float per quantity) gives
// bc_f_point_bound, F at a float point with its a priori rounding error:
// the mean-value form's centre value.
#include "codegen/interval_emit.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <vector>

#include "codegen/chain_rule.h"
#include "codegen/deferred_emit.h"
#include "codegen/powers.h"
#include "interval/interval.h"
#include "shaders/common/types.h"

namespace beamcast::codegen {

std::string slot_ref(int k) { return "bc_p" + std::to_string(k + static_cast<int>(gpu::kParamSlotBase)); }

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

FloatMidRad float_mid_rad(double lo, double hi) {
  const float mid = static_cast<float>(0.5 * (lo + hi));
  return {mid, float_up(std::max(hi - static_cast<double>(mid), static_cast<double>(mid) - lo))};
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
  // A parameter slot: its float enclosure, outward rounded on the host as
  // glsl() rounds a constant; unknown here, so no product specialises on
  // its sign.
  Q slot(int k) const { return Q::glsl_var(slot_ref(k) + ".xy"); }
  Q add(const Q& a, const Q& b, bool subtract) { return subtract ? sub(a, b) : add(a, b); }
  static bool takes_powi(int) { return true; }  // i_powi takes any integer power
  Q powi(const Q& a, int n) {
    if (n == 1) return a;
    return emit(pow_call(PowKind::Interval, n, a.var, defs));
  }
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
}  // namespace

std::string generate_interval_evaluator(const Expr& e, bool gradient) {
  std::ostringstream os;
  os << (gradient ? "IG bc_f_interval_gradient" : "vec2 bc_f_interval") << "(vec2 X, vec2 Y, vec2 Z) {\n"
     << "  bc_empty = false;\n";
  // Deferred rounding where it applies, except with exact widening
  // (BC_WIDEN_EXACT), which keeps the per-op reference.
  std::string defs;
  const std::string deferred = deferred_body(e, gradient, false, &defs);
  if (!deferred.empty()) os << "#if !BC_WIDEN_EXACT\n" << deferred << "#else\n";
  Emitter em(os);
  em.defs = defs;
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
  return "// Generated from: " + e.formula + "\n" + em.defs + os.str();
}

std::string generate_point_bound_evaluator(const Expr& e) {
  std::ostringstream os;
  os << "vec2 bc_f_point_bound(vec3 p) {\n";
  // The point arithmetic where deferred rounding applies (a polynomial),
  // else, and with exact widening, the interval evaluator on the point.
  std::string defs;
  const std::string deferred = deferred_body(e, false, true, &defs);
  if (!deferred.empty()) os << "#if !BC_WIDEN_EXACT\n" << deferred << "#else\n";
  os << "  return bc_f_interval(vec2(p.x), vec2(p.y), vec2(p.z));\n";
  if (!deferred.empty()) os << "#endif\n";
  os << "}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
}

}  // namespace beamcast::codegen
