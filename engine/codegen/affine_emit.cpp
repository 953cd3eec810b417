// The affine evaluator: each node one call of shaders/lib/affine.glsl.
// Products and quotients with a constant scale by its float middle and
// radius; the other ops call their rule (af_NAME), which linearises the op
// over its argument's range with an error term.
#include "codegen/affine_emit.h"

#include <algorithm>
#include <optional>
#include <sstream>

#include "codegen/chain_rule.h"
#include "codegen/glsl.h"
#include "codegen/interval_emit.h"
#include "codegen/powers.h"
#include "interval/interval.h"
#include "util/error.h"

namespace beamcast {

namespace {

// af_powi's error bound is linear in n: past this, a power's interval.
constexpr int kAffinePowMax = 64;

// (middle, radius) of the double interval [lo, hi] as GLSL literals: the
// float middle and a float radius rounded up so that middle +- radius holds it.
std::string mid_rad(double lo, double hi) {
  const codegen::FloatMidRad k = codegen::float_mid_rad(lo, hi);
  return codegen::float_lit(k.mid) + ", " + codegen::float_lit(k.rad);
}

// The ops whose rules are exact in the symbols up to a Taylor remainder
// (no range test, no domain): the polynomial formulas.
bool polynomial_node(const Node& n) {
  switch (n.op) {
    case Op::Const:
    case Op::Param:
    case Op::VarX:
    case Op::VarY:
    case Op::VarZ:
    case Op::Neg:
    case Op::Add:
    case Op::Sub:
    case Op::Mul: return true;
    case Op::PowI: return n.n >= 0 && n.n <= kAffinePowMax;
    case Op::Div:
    case Op::Pow:
    case Op::Sqrt:
    case Op::Exp:
    case Op::Log:
    case Op::Sin:
    case Op::Cos:
    case Op::Tan:
    case Op::Atan:
    case Op::Abs:
    case Op::Min:
    case Op::Max: return false;
  }
  return false;
}

// Whether the op's rule takes its arguments' intervals: the rules that
// test a domain's edge or a sign (exp, the trig rules and large powers
// take the form's range alone; their own interval is still there).
bool needs_arg_intervals(const Node& n) {
  switch (n.op) {
    case Op::Div:
    case Op::Pow:
    case Op::Sqrt:
    case Op::Log:
    case Op::Abs:
    case Op::Min:
    case Op::Max: return true;
    case Op::PowI: return n.n < 0 && n.n >= -kAffinePowMax;
    default: return false;
  }
}

// The statements of node i: its form vN and, where has_iv[i] (an argument
// of a rule that takes intervals, or of a node that has one), its
// interval iN. Nothing where the op has no rule.
// A parameter slot (ps) is a constant whose enclosure, middle and radius the
// host writes to the parameter buffer (param_buffer_data): nodes inside a
// slot are never emitted.
std::optional<std::string> affine_node(const Expr& e, const ParamSlots& ps, int i, const std::vector<char>& has_iv,
                                       std::string& defs) {
  const Node& n = e.nodes[i];
  const bool iv = has_iv[i] != 0;
  const std::string N = std::to_string(i), v = "v" + N, I = "i" + N;
  auto va = [&] { return "v" + std::to_string(n.a); };
  auto vb = [&] { return "v" + std::to_string(n.b); };
  auto ia = [&] { return "i" + std::to_string(n.a); };
  // The argument's interval where it has one, else what stands for it.
  auto ia_or = [&](const std::string& none) { return has_iv[n.a] ? ia() : none; };
  auto ib = [&] { return "i" + std::to_string(n.b); };
  // A constant node's (middle, radius) and its interval, if it is one.
  auto konst = [&](int k) -> std::optional<std::string> {
    if (ps.slot_of_node[k] >= 0) {
      const std::string ref = codegen::slot_ref(ps.slot_of_node[k]);
      return ref + ".z, " + ref + ".w";
    }
    const Node& c = e.nodes[k];
    if (c.op != Op::Const) return std::nullopt;
    return mid_rad(c.lo, c.hi);
  };
  auto kiv = [&](double lo, double hi) {
    return "vec2(" + codegen::float_lit(codegen::float_down(lo)) + ", " + codegen::float_lit(codegen::float_up(hi)) + ")";
  };
  // A constant's or a slot's interval.
  auto civ = [&](int k) {
    if (ps.slot_of_node[k] >= 0) return codegen::slot_ref(ps.slot_of_node[k]) + ".xy";
    return kiv(e.nodes[k].lo, e.nodes[k].hi);
  };
  // A polynomial node: its form, and its interval where asked.
  auto poly = [&](const std::string& form, const std::string& interval) {
    std::string s = "  AF " + v + " = " + form + ";\n";
    if (iv) s += "  vec2 " + I + " = " + interval + ";\n";
    return s;
  };
  // A rule's call: it sets the interval of its result.
  auto rule = [&](const std::string& call_head) {
    return "  vec2 " + I + ";\n  AF " + v + " = " + call_head + ", " + I + ");\n";
  };
  if (ps.slot_of_node[i] >= 0) return poly("af_const(" + *konst(i) + ")", civ(i));
  switch (n.op) {
    case Op::Const: return poly("af_const(" + *konst(i) + ")", kiv(n.lo, n.hi));
    case Op::Param: return std::nullopt;  // (a slot, or inside one: never here)
    case Op::VarX: return poly("X", "af_range(X)");
    case Op::VarY: return poly("Y", "af_range(Y)");
    case Op::VarZ: return poly("Z", "af_range(Z)");
    case Op::Neg: return poly("af_neg(" + va() + ")", "i_neg(" + ia() + ")");
    case Op::Add: return poly("af_add(" + va() + ", " + vb() + ")", "i_add(" + ia() + ", " + ib() + ")");
    case Op::Sub: return poly("af_sub(" + va() + ", " + vb() + ")", "i_sub(" + ia() + ", " + ib() + ")");
    case Op::Mul: {
      const std::string prod = "i_mul(" + ia() + ", " + ib() + ")";
      if (auto k = konst(n.a)) return poly("af_scale(" + vb() + ", " + *k + ")", prod);
      if (auto k = konst(n.b)) return poly("af_scale(" + va() + ", " + *k + ")", prod);
      if (n.a == n.b) return poly("af_sq(" + va() + ")", iv ? codegen::pow_call(codegen::PowKind::Interval, 2, ia(), defs) : "");
      return poly("af_mul(" + va() + ", " + vb() + ")", prod);
    }
    case Op::Div: {
      const Node& d = e.nodes[n.b];
      if (d.op == Op::Const && (d.lo > 0.0 || d.hi < 0.0)) {
        // Times the reciprocal's enclosure, in double with directed rounding.
        Interval r = iv::apply(Op::Div, Interval::point(1.0), Interval{d.lo, d.hi}, 0);
        return poly("af_scale(" + va() + ", " + mid_rad(r.lo, r.hi) + ")", "i_mul(" + ia() + ", " + kiv(r.lo, r.hi) + ")");
      }
      // a * (1/b), the reciprocal's interval rN as i_div takes it.
      std::string s = "  vec2 r" + N + ";\n  AF w" + N + " = af_rcp(" + vb() + ", " + ib() + ", r" + N + ");\n";
      if (auto k = konst(n.a)) s += poly("af_scale(w" + N + ", " + *k + ")", "i_mul(" + ia() + ", r" + N + ")");
      else s += poly("af_mul(" + va() + ", w" + N + ")", "i_mul(" + ia() + ", r" + N + ")");
      return s;
    }
    case Op::PowI:
      if (n.n >= 0 && n.n <= kAffinePowMax)
        return poly(codegen::pow_call(codegen::PowKind::Affine, n.n, va(), defs),
                    iv ? codegen::pow_call(codegen::PowKind::Interval, n.n, ia(), defs) : "");
      if (n.n < 0 && n.n >= -kAffinePowMax)  // 1 / x^|n|
        return "  AF w" + N + " = " + codegen::pow_call(codegen::PowKind::Affine, -n.n, va(), defs) + ";\n" +
               rule("af_rcp(w" + N + ", " + codegen::pow_call(codegen::PowKind::Interval, -n.n, ia(), defs));
      // Past af_powi's range: the power's interval, an independent term.
      return "  vec2 " + I + " = " +
             codegen::pow_call(codegen::PowKind::Interval, n.n, ia_or("af_range(" + va() + ")"), defs) + ";\n  AF " + v +
             " = af_hull(" + I + ");\n";
    case Op::Pow: {  // exp(y log x), as i_pow
      std::string s = "  vec2 l" + N + ";\n  AF w" + N + " = af_log(" + va() + ", " + ia() + ", l" + N + ");\n";
      if (auto k = konst(n.b)) return s + rule("af_exp(af_scale(w" + N + ", " + *k + "), i_mul(l" + N + ", " + civ(n.b) + ")");
      return s + rule("af_exp(af_mul(" + vb() + ", w" + N + "), i_mul(" + ib() + ", l" + N + ")");
    }
    case Op::Sqrt:
    case Op::Exp:
    case Op::Log:
    case Op::Sin:
    case Op::Cos:
    case Op::Tan:
    case Op::Atan:
    case Op::Abs: return rule("af_" + std::string(info(n.op).name) + "(" + va() + ", " + ia_or("IV_ENTIRE"));
    case Op::Min:
    case Op::Max:
      return rule("af_" + std::string(info(n.op).name) + "(" + va() + ", " + vb() + ", " + ia() + ", " + ib());
  }
  return std::nullopt;
}

// Calls f(node) for every node the root reaches, a slot's insides excepted
// (one pass from the root: the node order is an evaluation order), so a
// large formula costs linear time.
template <class F>
void for_reachable(const Expr& e, const ParamSlots& ps, F f) {
  std::vector<char> live(e.nodes.size(), 0);
  if (e.root >= 0) live[e.root] = 1;
  for (size_t i = e.nodes.size(); i-- > 0;) {
    if (!live[i]) continue;
    const Node& n = e.nodes[i];
    f(n);
    if (ps.slot_of_node[i] >= 0) continue;  // a constant here, whatever is inside
    if (n.a >= 0) live[n.a] = 1;
    if (n.b >= 0) live[n.b] = 1;
  }
}

}  // namespace

bool affine_supported(const Expr& e) {
  const ParamSlots ps = param_slots(e);
  const std::vector<char> no_iv(e.nodes.size(), 0);
  bool ok = true;
  for_reachable(e, ps, [&](const Node& n) {
    std::string defs;  // (not needed here)
    ok = ok && affine_node(e, ps, static_cast<int>(&n - e.nodes.data()), no_iv, defs).has_value();
  });
  return ok;
}

bool affine_polynomial(const Expr& e) {
  const ParamSlots ps = param_slots(e);
  bool ok = true;
  for_reachable(e, ps, [&](const Node& n) {
    ok = ok && (ps.slot_of_node[&n - e.nodes.data()] >= 0 || polynomial_node(n));
  });
  return ok;
}

namespace codegen {

std::vector<std::string> affine_extra_sections(const Expr& e) {
  std::vector<std::string> out;
  for_reachable(e, param_slots(e), [&](const Node& n) {
    if (n.op != Op::PowI) return;
    if (n.n < 0 && n.n >= -kAffinePowMax) out.emplace_back("rcp");
    if (n.n > kAffinePowMax || n.n < -kAffinePowMax) out.emplace_back("lin");
  });
  return out;
}

std::string generate_affine_evaluator(const Expr& e) {
  if (!affine_supported(e)) throw Error(ErrorKind::Internal, "the affine evaluator does not take: " + e.formula);
  // Rules past the polynomial ones may find an argument wholly outside its
  // op's domain (bc_empty, as the interval evaluator sets it): F is then
  // empty on the box, which the form says by a negative infinite remainder
  // (af_range gives lo > hi).
  const bool domain = !affine_polynomial(e);
  const ParamSlots ps = param_slots(e);
  std::ostringstream os;
  std::string defs;
  os << "AF bc_f_affine(AF X, AF Y, AF Z) {\n";
  if (domain) os << "  bc_empty = false;\n";
  // Which nodes carry an interval: the arguments of the rules that take
  // them, and the arguments of a polynomial node that carries one (a
  // rule's own interval is its op's over the range it took).
  std::vector<char> iv(e.nodes.size(), 0);
  for (size_t i = e.nodes.size(); i-- > 0;) {
    const Node& n = e.nodes[i];
    if (ps.inside[i] || ps.slot_of_node[i] >= 0) continue;  // (a slot's interval is in the buffer)
    if (!needs_arg_intervals(n) && !(iv[i] && polynomial_node(n))) continue;
    if (n.a >= 0) iv[n.a] = 1;
    if (n.b >= 0) iv[n.b] = 1;
  }
  for (size_t i = 0; i < e.nodes.size(); ++i)  // (a node without a rule is unreachable: affine_supported)
    if (!ps.inside[i])
      os << affine_node(e, ps, static_cast<int>(i), iv, defs)
              .value_or("  AF v" + std::to_string(i) + " = AF(0.0, AF_S(0.0), IV_INF);\n");
  if (domain) os << "  return bc_empty ? AF(0.0, AF_S(0.0), -IV_INF) : v" << e.root << ";\n}\n";
  else os << "  return v" << e.root << ";\n}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
}

}  // namespace codegen
}  // namespace beamcast
