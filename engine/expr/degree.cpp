// Degree analysis on the DAG (see degree.h).
#include "expr/degree.h"

#include <algorithm>
#include <string>

#include "util/error.h"

namespace beamcast {

std::vector<int> node_degrees(const Expr& e) {
  std::vector<int> deg(e.nodes.size(), 0);
  auto cap = [](long long d) { return static_cast<int>(std::min<long long>(d, kMaxIntPower)); };
  for (size_t i = 0; i < e.nodes.size(); ++i) {  // arguments come first: one pass
    const Node& n = e.nodes[i];
    const int a = n.a >= 0 ? deg[n.a] : 0, b = n.b >= 0 ? deg[n.b] : 0;
    // A function of constants is a constant; of anything else, not a polynomial.
    const int constant_args = (a == 0 && b == 0) ? 0 : -1;
    int& d = deg[i];
    switch (n.op) {
      case Op::Const:
      case Op::Param: d = 0; break;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: d = 1; break;
      case Op::Neg: d = a; break;
      case Op::Add:
      case Op::Sub: d = (a < 0 || b < 0) ? -1 : std::max(a, b); break;
      case Op::Mul: d = (a < 0 || b < 0) ? -1 : cap(static_cast<long long>(a) + b); break;
      case Op::Div: d = (a < 0 || b != 0) ? -1 : a; break;  // by a constant: a scaling
      case Op::PowI:
        if (a <= 0) d = a;  // a constant's power is a constant
        else d = n.n < 0 ? -1 : cap(static_cast<long long>(a) * n.n);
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
      case Op::Max: d = constant_args; break;
    }
  }
  return deg;
}

namespace {
// Why node i is not a polynomial (its arguments are), for the message.
std::string why_not(const Node& n) {
  if (n.op == Op::Div) return "division by a non-constant";
  if (n.op == Op::PowI) return "a negative power of a non-constant";
  return "'" + std::string(info(n.op).name) + "' of a non-constant";
}
}  // namespace

void check_analytic(const Expr& e) {
  const std::vector<int> deg = node_degrees(e);
  const std::string head = "the analytic method takes polynomials in x, y, z of degree at most " +
                           std::to_string(kAnalyticMaxDegree) + "; ";
  // Every node is reached from the root and degrees only grow towards it
  // (but for constants), so the first offending node in evaluation order is
  // where the formula leaves the method.
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    const bool args_ok = (n.a < 0 || deg[n.a] >= 0) && (n.b < 0 || deg[n.b] >= 0);
    if (deg[i] < 0 && args_ok)
      throw ParseError(shown_formula(e.formula), n.column, head + why_not(n) + " is not one");
    if (deg[i] > kAnalyticMaxDegree)
      throw ParseError(shown_formula(e.formula), n.column,
                       head + "this has degree " + std::to_string(deg[i]));
  }
}

bool analytic_supported(const Expr& e) {
  if (e.root < 0) return false;
  const std::vector<int> deg = node_degrees(e);
  return std::all_of(deg.begin(), deg.end(), [](int d) { return d >= 0 && d <= kAnalyticMaxDegree; });
}

}  // namespace beamcast
