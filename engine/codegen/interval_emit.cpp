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
#include <functional>
#include <sstream>
#include <vector>

#include "codegen/chain_rule.h"
#include "codegen/deferred_emit.h"
#include "codegen/powers.h"
#include "interval/interval.h"
#include "shaders/common/types.h"
#include "util/error.h"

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
    if (cap && !gradient && (op == Op::Min || op == Op::Max)) {  // laid out with its blocks
      std::string var = "t" + std::to_string(next_++);
      os_ << "  vec2 " << var << ";\n";
      cap->choice_of[cap->cur] = static_cast<int>(cap->choices.size());
      cap->choices.push_back({cap->cur, op, glsl(a->v), glsl(b->v), var, ""});
      r.v = Q::glsl_var(var);
      return true;
    }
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


namespace {
// How deep guarded blocks nest at most: a choice whose min/max sits deeper
// selects its side but guards nothing (a long min-chain would otherwise nest
// a block per link).
constexpr int kMaxGuardDepth = 48;

// The GLSL of the choice helpers the pruned evaluator calls (once per shader).
std::string choice_helpers(bool has_min, bool has_max) {
  std::string h = "#ifndef BC_CHOICE_HELPERS\n#define BC_CHOICE_HELPERS\n";
  // c: the choice's 2 bits (1: the left side alone is live, 2: the right,
  // 3: both). keep: the bits a region's enclosures a, b leave (an empty
  // side decides nothing).
  if (has_min)
    h += "vec2 bc_pick_min(uint c, vec2 a, vec2 b) { return c == 3u ? i_min(a, b) : c == 1u ? a : b; }\n"
         "uint bc_keep_min(vec2 a, vec2 b) {\n"
         "  if (!(a.x <= a.y && b.x <= b.y)) return 3u;\n"
         "  return a.y <= b.x ? 1u : b.y <= a.x ? 2u : 3u;\n}\n";
  if (has_max)
    h += "vec2 bc_pick_max(uint c, vec2 a, vec2 b) { return c == 3u ? i_max(a, b) : c == 1u ? a : b; }\n"
         "uint bc_keep_max(vec2 a, vec2 b) {\n"
         "  if (!(a.x <= a.y && b.x <= b.y)) return 3u;\n"
         "  return a.x >= b.y ? 1u : b.x >= a.y ? 2u : 3u;\n}\n";
  return h + "#endif\n";
}
}  // namespace

namespace {
// Moves the declarations of a node's code to the function's top (`decls`),
// since the node may sit in a guarded block and its value be read after it:
// `  vec2 t5 = e;` becomes `  t5 = e;`. Magnitudes start at 0, so that the
// deferred form's final guard reads 0 for the nodes a choice skipped.
std::string hoist(const std::string& text, std::vector<std::string>& decls) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    for (const char* type : {"vec2", "float"}) {
      const std::string lead = std::string("  ") + type + " ";
      if (line.rfind(lead, 0) != 0) continue;
      const size_t name_end = line.find_first_of(" ;", lead.size());
      if (name_end == std::string::npos) break;
      const std::string name = line.substr(lead.size(), name_end - lead.size());
      decls.push_back(std::string(type) + " " + name + (std::string(type) == "float" ? " = 0.0" : ""));
      line = line[name_end] == ';' ? "" : "  " + name + line.substr(name_end);
      break;
    }
    if (!line.empty()) out += line + "\n";
  }
  return out;
}

struct Layout {
  std::string body;  // declarations, head, blocks, tail
  int ops = 0;
};

// The guarded blocks of one capture: each node goes to the innermost region
// that holds all its uses (region 0 the whole evaluation, 1 + 2k + s side s
// of choice k): the lowest common ancestor of its users' regions, a side's
// operand counting in that side, so a node shared across sides stays
// outside both.
Layout lay_out(const Expr& e, Capture& cap) {
  const int K = static_cast<int>(cap.choices.size());
  const ParamSlots slots = param_slots(e);
  const size_t N = e.nodes.size();
  std::vector<bool> live(N, false);  // as the walk has it (a parameter slot is a leaf)
  live[e.root] = true;
  for (size_t i = N; i-- > 0;)
    if (live[i] && slots.slot_of_node[i] < 0) {
      if (e.nodes[i].a >= 0) live[e.nodes[i].a] = true;
      if (e.nodes[i].b >= 0) live[e.nodes[i].b] = true;
    }
  std::vector<int> parent(1 + 2 * K, -1), depth(1 + 2 * K, 0), ctx(N, -1);
  auto lca = [&](int p, int q) {
    if (p < 0) return q;
    while (depth[p] > depth[q]) p = parent[p];
    while (depth[q] > depth[p]) q = parent[q];
    while (p != q) p = parent[p], q = parent[q];
    return p;
  };
  ctx[e.root] = 0;
  for (size_t i = N; i-- > 0;) {
    if (!live[i] || slots.slot_of_node[i] >= 0 || ctx[i] < 0) continue;
    const Node& n = e.nodes[i];
    const int k = cap.choice_of[i];
    if (k >= 0)
      for (int side = 0; side < 2; ++side) {
        parent[1 + 2 * k + side] = ctx[i];
        depth[1 + 2 * k + side] = depth[ctx[i]] + 1;
      }
    for (int side = 0; side < 2; ++side) {
      const int arg = side == 0 ? n.a : n.b;
      if (arg < 0) continue;
      int use = ctx[i];
      if (k >= 0 && n.a != n.b && depth[ctx[i]] < kMaxGuardDepth) use = 1 + 2 * k + side;
      ctx[arg] = lca(ctx[arg], use);
    }
  }
  // Each region's nodes in index order (arguments first), and its op
  // count: a node that emits code, or a choice's select.
  std::vector<std::vector<int>> members(1 + 2 * K);
  std::vector<int> ops(1 + 2 * K, 0);
  std::vector<std::string> decls;
  Layout out;
  for (size_t i = 0; i < N; ++i) {
    if (!live[i] || ctx[i] < 0) continue;
    cap.text[i] = hoist(cap.text[i], decls);
    if (cap.text[i].empty() && cap.choice_of[i] < 0) continue;
    members[ctx[i]].push_back(static_cast<int>(i));
    ops[ctx[i]]++;
    out.ops++;
  }
  std::ostringstream os;
  for (const std::string& d : decls) os << "  " << d << ";\n";
  os << cap.head;
  auto choice_line = [&](int k) {
    const auto& c = cap.choices[k];
    const std::string word = "bc_ch" + std::to_string(k / 16), shift = std::to_string(2 * (k % 16)) + "u";
    const char* op = c.op == Op::Min ? "min" : "max";
    os << "  " << c.var << " = bc_pick_" << op << "((" << word << " >> " << shift << ") & 3u, " << c.a << ", " << c.b
       << ");\n";
    if (!c.mag.empty()) os << "  " << c.mag << " = u_mag(" << c.var << ");\n";
    os << "  if (record && ((" << word << " >> " << shift << ") & 3u) == 3u) " << word << " &= ~((3u ^ bc_keep_" << op
       << "(" << c.a << ", " << c.b << ")) << " << shift << ");\n";
  };
  // Recursion as deep as the blocks nest, at most kMaxGuardDepth. Every
  // line keeps two spaces' indent, so that split_blocks bounds the blocks
  // inside the guarded ones too.
  std::function<void(int)> emit_region = [&](int r) {
    for (int i : members[r]) {
      const int k = cap.choice_of[i];
      if (k < 0) {
        os << cap.text[i];
        continue;
      }
      for (int side = 0; side < 2; ++side) {
        const int rr = 1 + 2 * k + side;
        if (members[rr].empty()) continue;
        os << "  if ((bc_ch" << k / 16 << " & " << ((1u + side) << (2 * (k % 16))) << "u) != 0u) {\n  bc_ops += "
           << ops[rr] << "u;\n";
        emit_region(rr);
        os << "  }\n";
      }
      choice_line(k);
    }
  };
  os << "  bc_ops += " << ops[0] << "u;\n";
  emit_region(0);
  os << cap.tail;
  out.body = os.str();
  return out;
}
}  // namespace

PrunedEvaluator generate_pruned_interval_evaluator(const Expr& e) {
  PrunedEvaluator out;
  // The per-op form (the reference of BC_WIDEN_EXACT, and the only one
  // where deferred rounding does not apply), then the deferred form.
  Capture per_op(e.nodes.size());
  std::ostringstream cap_os;
  Emitter em(cap_os);
  em.cap = &per_op;
  std::vector<G> v(e.nodes.size());
  walk_chain_rule<Emitter, Q, G>(e, false, em, v);
  em.flush();
  per_op.tail = "  return bc_empty ? IV_EMPTY : " + em.glsl(v[e.root].v) + ";\n";
  per_op.defs = em.defs;
  const int K = static_cast<int>(per_op.choices.size());
  out.choices = K;
  out.words = (K + 15) / 16;
  if (K == 0) return out;
  Capture deferred(e.nodes.size());
  const bool has_deferred = deferred_pruned_body(e, deferred);
  if (has_deferred && static_cast<int>(deferred.choices.size()) != K)
    throw Error(ErrorKind::Internal, "the pruned evaluator's two forms disagree on the choices");
  const Layout plain = lay_out(e, per_op);
  const Layout fast = has_deferred ? lay_out(e, deferred) : Layout{};
  out.ops = has_deferred ? fast.ops : plain.ops;  // the form that runs (but with BC_WIDEN_EXACT)

  std::ostringstream os;
  bool has_min = false, has_max = false;
  for (const auto& c : per_op.choices) (c.op == Op::Min ? has_min : has_max) = true;
  os << choice_helpers(has_min, has_max);
  // The choices, 2 bits each, 16 to a word: a global each, as the parameter
  // slots, so that the lanes keep them in registers.
  for (int w = 0; w < out.words; ++w) os << "uint bc_ch" << w << ";\n";
  os << "uint bc_ops;  // ops evaluated, for the statistics\n";
  os << "void bc_choices_all() {\n";
  for (int w = 0; w < out.words; ++w) os << "  bc_ch" << w << " = 0xffffffffu;\n";
  os << "}\n";
  // A copy to return to (the casts: a beam's choices, before each segment narrows them).
  for (int w = 0; w < out.words; ++w) os << "uint bc_sv" << w << ";\n";
  os << "void bc_choices_save() {\n";
  for (int w = 0; w < out.words; ++w) os << "  bc_sv" << w << " = bc_ch" << w << ";\n";
  os << "}\nvoid bc_choices_restore() {\n";
  for (int w = 0; w < out.words; ++w) os << "  bc_ch" << w << " = bc_sv" << w << ";\n";
  os << "}\n";
  // Every decided choice turned to its other side: a wrong choice on
  // purpose, for the tests that must see one (eval.comp, BC_PRUNE_FLIP).
  os << "void bc_choices_flip() {\n";
  for (int w = 0; w < out.words; ++w)
    os << "  bc_ch" << w << " ^= ((bc_ch" << w << " ^ (bc_ch" << w << " >> 1u)) & 0x55555555u) * 3u;\n";
  os << "}\n";
  os << "vec2 bc_f_interval_pruned(vec2 X, vec2 Y, vec2 Z, bool record) {\n  bc_empty = false;\n";
  if (has_deferred) os << "#if !BC_WIDEN_EXACT\n" << fast.body << "#else\n";
  os << plain.body;
  if (has_deferred) os << "#endif\n";
  os << "}\n";
  out.text = "// Pruned, generated from: " + e.formula + "\n" + per_op.defs + deferred.defs + os.str();
  return out;
}

}  // namespace beamcast::codegen
