// Parameters as leaves (expr.h): the slots the evaluators read, their values
// folded on the host, and new values for a parsed formula.
#include <cmath>
#include <limits>
#include <sstream>

#include "expr/expr.h"
#include "util/error.h"

namespace beamcast {

ParamSlots param_slots(const Expr& e) {
  const size_t n = e.nodes.size();
  ParamSlots s;
  s.slot_of_node.assign(n, -1);
  s.inside.assign(n, 0);
  // uniform: depends on a parameter and on no variable.
  std::vector<unsigned char> has_var(n, 0), has_param(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const Node& nd = e.nodes[i];
    has_var[i] = nd.op == Op::VarX || nd.op == Op::VarY || nd.op == Op::VarZ;
    has_param[i] = nd.op == Op::Param;
    for (int a : {nd.a, nd.b})
      if (a >= 0) {
        has_var[i] |= has_var[a];
        has_param[i] |= has_param[a];
      }
  }
  auto uniform = [&](int i) { return has_param[i] && !has_var[i]; };
  // A uniform node is a slot where a non-uniform node uses it (the root is
  // never uniform: a formula depends on x, y or z); the rest are inside.
  std::vector<char> slot(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (uniform(static_cast<int>(i))) continue;
    for (int a : {e.nodes[i].a, e.nodes[i].b})
      if (a >= 0 && uniform(a)) slot[a] = 1;
  }
  for (size_t i = 0; i < n; ++i) {
    if (slot[i]) {
      s.slot_of_node[i] = static_cast<int>(s.nodes.size());
      s.nodes.push_back(static_cast<int>(i));
    } else if (uniform(static_cast<int>(i))) {
      s.inside[i] = 1;
    }
  }
  return s;
}

std::vector<Interval> slot_values(const Expr& e, const ParamSlots& s) {
  std::vector<Interval> v(e.nodes.size());
  std::vector<Interval> out;
  out.reserve(s.nodes.size());
  // Every uniform node precedes its users: one pass in node order.
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    if (!s.inside[i] && s.slot_of_node[i] < 0) continue;
    const Node& n = e.nodes[i];
    auto arg = [&](int a) -> Interval {
      const Node& na = e.nodes[a];
      return na.op == Op::Const ? Interval{na.lo, na.hi} : v[a];
    };
    if (n.op == Op::Param) v[i] = {e.param_values.at(n.n), e.param_values.at(n.n)};
    else v[i] = iv::apply(n.op, arg(n.a), n.b >= 0 ? arg(n.b) : Interval{}, n.n);
    if (v[i].is_empty())
      throw ParseError(shown_formula(e.formula), n.column,
                       std::string("'") + std::string(info(n.op).name) + "' is undefined for these constant arguments");
    if (s.slot_of_node[i] >= 0) out.push_back(v[i]);
  }
  return out;
}

void set_param_values(Expr& e, const std::map<std::string, double>& params) {
  std::vector<double> values;
  size_t k = 0;
  for (const auto& [name, value] : params) {
    if (k >= e.param_names.size() || e.param_names[k] != name)
      throw Error(ErrorKind::Usage, "parameter '" + name + "' is not one the formula was built with");
    if (e.param_structural[k] && !(value == e.param_values[k]))  // (bit for bit: the exponent's fold)
      throw Error(ErrorKind::Usage, "parameter '" + name +
                                        "' is in an exponent, whose value chooses the code: a new value needs a new build");
    values.push_back(value);
    ++k;
  }
  if (k != e.param_names.size())
    throw Error(ErrorKind::Usage, "parameter '" + e.param_names[k] + "' is missing from the new values");
  Expr next = e;  // (nodes shared by copy: a formula's DAG is small next to a frame)
  next.param_values = std::move(values);
  slot_values(next, param_slots(next));
  check_float_constants(next);
  e.param_values = std::move(next.param_values);
}

}  // namespace beamcast
