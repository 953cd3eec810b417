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
// cpu/interval.h; [0, 0] for a structural zero) or the GLSL variable that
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
#include "codegen/interval_emit.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "cpu/interval.h"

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

class Emitter {
 public:
  explicit Emitter(std::ostringstream& os) : os_(os) {}

  std::string glsl(const Q& q) const {
    if (!q.known) return q.var;
    return "vec2(" + float_lit(float_down(q.c.lo)) + ", " + float_lit(float_up(q.c.hi)) + ")";
  }
  Q emit(const std::string& expr) {
    std::string name = "t" + std::to_string(next_++);
    os_ << "  vec2 " << name << " = " << expr << ";\n";
    return Q::glsl_var(name);
  }
  // A library call returning IG; its fields as quantities.
  std::string emit_ig(const std::string& expr) {
    std::string name = "g" + std::to_string(next_++);
    os_ << "  IG " << name << " = " << expr << ";\n";
    return name;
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

 private:
  std::ostringstream& os_;
  int next_ = 0;
};

}  // namespace

std::string generate_interval_evaluator(const Expr& e, bool gradient) {
  std::ostringstream os;
  os << "// Generated from: " << e.formula << "\n"
     << (gradient ? "IG bc_f_interval_gradient" : "vec2 bc_f_interval") << "(vec2 X, vec2 Y, vec2 Z) {\n"
     << "  bc_empty = false;\n";
  Emitter em(os);
  std::vector<G> v(e.nodes.size());
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    G& r = v[i];
    for (Q& d : r.d) d = Q::zero();
    const G* a = n.a >= 0 ? &v[n.a] : nullptr;
    const G* b = n.b >= 0 ? &v[n.b] : nullptr;
    switch (n.op) {
      case Op::Const: r.v = Q::constant({n.lo, n.hi}); continue;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: {
        int axis = n.op == Op::VarX ? 0 : n.op == Op::VarY ? 1 : 2;
        r.v = Q::glsl_var(axis == 0 ? "X" : axis == 1 ? "Y" : "Z");
        r.d[axis] = Q::constant({1.0, 1.0});
        continue;
      }
      default: break;
    }
    // 1. Every operand known: fold (its derivatives are 0).
    if (a->v.known && (!b || b->v.known)) {
      r.v = Q::constant(iv::apply(n.op, a->v.c, b ? b->v.c : Interval{}, n.n));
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
        bool add = n.op == Op::Add;
        r.v = add ? em.add(a->v, b->v) : em.sub(a->v, b->v);
        if (gradient)
          for (int c = 0; c < 3; ++c) r.d[c] = add ? em.add(a->d[c], b->d[c]) : em.sub(a->d[c], b->d[c]);
        continue;
      }
      case Op::Mul:
        r.v = em.mul(a->v, b->v);
        if (gradient)  // (ab)' = a' b + a b'
          for (int c = 0; c < 3; ++c) r.d[c] = em.add(em.mul(a->d[c], b->v), em.mul(a->v, b->d[c]));
        continue;
      case Op::PowI: {
        r.v = em.emit("i_powi(" + a->v.var + ", " + std::to_string(n.n) + ")");
        if (!gradient) continue;
        // (a^n)' = n a^(n-1) a'
        Q dv = n.n == 1   ? Q::constant({1.0, 1.0})
               : n.n == 2 ? em.scale(a->v, {2.0, 2.0})
                          : em.scale(em.emit("i_powi(" + a->v.var + ", " + std::to_string(n.n - 1) + ")"),
                                     {static_cast<double>(n.n), static_cast<double>(n.n)});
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
    // 4. The library op.
    std::string name(info(n.op).name);
    if (!gradient) {
      r.v = em.emit("i_" + name + "(" + em.glsl(a->v) + (b ? ", " + em.glsl(b->v) : "") + ")");
      continue;
    }
    std::string g = em.emit_ig("ig_" + name + "(" + em.pack(*a) + (b ? ", " + em.pack(*b) : "") + ")");
    r.v = Q::glsl_var(g + ".v");
    for (int c = 0; c < 3; ++c)
      if (!(a->d[c].is(0.0) && (!b || b->d[c].is(0.0)))) r.d[c] = Q::glsl_var(g + "." + "xyz"[c]);
  }
  const G& root = v[e.root];
  if (gradient)
    os << "  return IG(" << em.glsl(root.v) << ", " << em.glsl(root.d[0]) << ", " << em.glsl(root.d[1]) << ", "
       << em.glsl(root.d[2]) << ");\n}\n";
  else
    os << "  return bc_empty ? IV_EMPTY : " << em.glsl(root.v) << ";\n}\n";
  return os.str();
}

}  // namespace beamcast::codegen
