// The polynomial evaluator (poly_emit.h).
//
// Theory. Along the ray p(s) = c + s e every coordinate is a polynomial of
// degree 1 in s, so every node of a polynomial formula is a polynomial in s
// of at most the node's degree (expr/degree.h). The generator carries, per
// node, the coefficients of s^0 .. s^deg as GLSL floats: sums add them,
// products take the Cauchy product, truncated at s^4. Truncation is the
// ring map to polynomials modulo s^5, so it is exact wherever the formula's
// degree is at most 4, whatever cancels between the nodes; and the degrees
// known now leave out every coefficient that is structurally zero, so a
// product of two linear nodes costs 4 products, not 25. A node with no
// variable below it is a single float, computed by the point evaluator's
// op (shaders/lib/point.glsl), so constant subexpressions take any op.
#include "codegen/poly_emit.h"

#include <algorithm>
#include <sstream>
#include <vector>

#include "codegen/chain_rule.h"
#include "codegen/interval_emit.h"
#include "codegen/powers.h"
#include "expr/degree.h"
#include "util/error.h"

namespace beamcast::codegen {

namespace {

using Coefs = std::vector<std::string>;  // GLSL names of s^0, s^1, ...

class Emitter {
 public:
  explicit Emitter(std::ostringstream& os) : os_(os) {}

  // A new float holding `value`.
  std::string def(const std::string& value) {
    std::string name = "t" + std::to_string(temps_++);
    os_ << "  float " << name << " = " << value << ";\n";
    return name;
  }
  // The truncated product of a and b.
  Coefs mul(const Coefs& a, const Coefs& b) {
    const size_t n = std::min<size_t>(a.size() + b.size() - 1, kAnalyticMaxDegree + 1);
    Coefs r;
    for (size_t k = 0; k < n; ++k) {
      std::string sum;
      for (size_t j = 0; j <= k; ++j)
        if (j < a.size() && k - j < b.size()) sum += (sum.empty() ? "" : " + ") + a[j] + " * " + b[k - j];
      r.push_back(def(sum));
    }
    return r;
  }
  // a^2, each cross term once and doubled.
  Coefs square(const Coefs& a) {
    const size_t n = std::min<size_t>(2 * a.size() - 1, kAnalyticMaxDegree + 1);
    Coefs r;
    for (size_t k = 0; k < n; ++k) {
      std::string cross, diag;
      for (size_t j = 0; 2 * j < k; ++j)
        if (k - j < a.size()) cross += (cross.empty() ? "" : " + ") + a[j] + " * " + a[k - j];
      if (k % 2 == 0 && k / 2 < a.size()) diag = a[k / 2] + " * " + a[k / 2];
      std::string sum = cross.empty() ? diag : "2.0 * (" + cross + ")" + (diag.empty() ? "" : " + " + diag);
      r.push_back(def(sum));
    }
    return r;
  }

 private:
  std::ostringstream& os_;
  int temps_ = 0;
};

}  // namespace

std::string generate_polynomial_evaluator(const Expr& e) {
  if (!analytic_supported(e))
    throw Error(ErrorKind::Internal, "the polynomial evaluator does not take: " + e.formula);
  const std::vector<int> deg = node_degrees(e);
  const ParamSlots ps = param_slots(e);
  std::ostringstream os;
  std::string defs;
  Emitter em(os);
  std::vector<Coefs> v(e.nodes.size());
  auto one = [&](size_t i, const std::string& value) { v[i] = {em.def(value)}; };
  os << "void bc_f_poly(vec3 c, vec3 e, out float q[" << kAnalyticMaxDegree + 1 << "]) {\n";
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    const Coefs none;
    const Coefs& a = n.a >= 0 ? v[n.a] : none;
    const Coefs& b = n.b >= 0 ? v[n.b] : none;
    if (ps.inside[i]) continue;  // (folded into its slot on the host)
    if (ps.slot_of_node[i] >= 0) {  // a parameter slot: its middle, as the point evaluator reads it
      one(i, slot_ref(ps.slot_of_node[i]) + ".z");
      continue;
    }
    if (deg[i] == 0 && n.op != Op::Const) {  // a constant subexpression: the point op
      const std::string args = n.b >= 0 ? a[0] + ", " + b[0] : n.a >= 0 ? a[0] : "";
      if (n.op == Op::PowI) one(i, pow_call(PowKind::Point, n.n, a[0], defs));
      else one(i, "p_" + std::string(info(n.op).name) + "(" + args + ")");
      continue;
    }
    switch (n.op) {
      case Op::Const: one(i, float_lit(static_cast<float>(0.5 * (n.lo + n.hi)))); break;
      case Op::VarX: v[i] = {em.def("c.x"), em.def("e.x")}; break;
      case Op::VarY: v[i] = {em.def("c.y"), em.def("e.y")}; break;
      case Op::VarZ: v[i] = {em.def("c.z"), em.def("e.z")}; break;
      case Op::Neg:
        for (const std::string& x : a) v[i].push_back(em.def("-" + x));
        break;
      case Op::Add:
      case Op::Sub: {
        const char* op = n.op == Op::Add ? " + " : " - ";
        for (size_t k = 0; k < std::max(a.size(), b.size()); ++k) {
          if (k < a.size() && k < b.size()) v[i].push_back(em.def(a[k] + op + b[k]));
          else if (k < a.size()) v[i].push_back(a[k]);
          else v[i].push_back(em.def(n.op == Op::Add ? b[k] : "-" + b[k]));
        }
        break;
      }
      case Op::Mul: v[i] = n.a == n.b ? em.square(a) : em.mul(a, b); break;
      case Op::Div:  // by a constant (degree.h)
        for (const std::string& x : a) v[i].push_back(em.def(x + " / " + b[0]));
        break;
      case Op::PowI:  // 0 <= n <= 4 for a non-constant base (degree.h)
        if (n.n == 0) one(i, "1.0");
        else if (n.n == 1) v[i] = a;
        else if (n.n == 2) v[i] = em.square(a);
        else if (n.n == 3) v[i] = em.mul(em.square(a), a);
        else v[i] = em.square(em.square(a));
        break;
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
      case Op::Max:  // only of constants (handled above)
      case Op::Param:  // (a slot or inside one: handled above)
        throw Error(ErrorKind::Internal, "polynomial evaluator: a function of a non-constant");
    }
  }
  const Coefs& r = v[e.root];
  for (int k = 0; k <= kAnalyticMaxDegree; ++k)
    os << "  q[" << k << "] = " << (k < static_cast<int>(r.size()) ? r[k] : "0.0") << ";\n";
  os << "}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
}

}  // namespace beamcast::codegen
