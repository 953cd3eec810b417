#include "expr/builder.h"

#include <cfenv>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <utility>
#include <vector>

#include "interval/interval.h"
#include "util/error.h"

namespace beamcast::detail {

size_t Builder::KeyHash::operator()(const std::tuple<int, int, int, int, double, double>& k) const {
  size_t h = std::hash<int>()(std::get<0>(k));
  auto mix = [&h](size_t v) { h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2); };
  mix(std::hash<int>()(std::get<1>(k)));
  mix(std::hash<int>()(std::get<2>(k)));
  mix(std::hash<int>()(std::get<3>(k)));
  mix(std::hash<double>()(std::get<4>(k)));
  mix(std::hash<double>()(std::get<5>(k)));
  return h;
}

int Builder::leaf(Op op, int column) {
  Node n;
  n.op = op;
  n.column = column;
  return intern(n);
}

int Builder::constant(double lo, double hi, int column) {
  Node n;
  n.lo = lo;
  n.hi = hi;
  n.column = column;
  return intern(n);
}

int Builder::param(int index, int column) {
  Node n;
  n.op = Op::Param;
  n.n = index;
  n.column = column;
  return intern(n);
}

Interval Builder::fold_structural(int i) {
  std::vector<char> live(i + 1, 0);
  live[i] = 1;
  for (int k = i; k >= 0; --k) {
    if (!live[k]) continue;
    const Node& n = e_.nodes[k];
    if (n.op == Op::Param) e_.param_structural[n.n] = 1;
    if (n.a >= 0) live[n.a] = 1;
    if (n.b >= 0) live[n.b] = 1;
  }
  std::vector<Interval> v(i + 1);
  for (int k = 0; k <= i; ++k) {
    if (!live[k]) continue;
    const Node& n = e_.nodes[k];
    if (n.op == Op::Const) v[k] = {n.lo, n.hi};
    else if (n.op == Op::Param) v[k] = {e_.param_values[n.n], e_.param_values[n.n]};
    else v[k] = iv::apply(n.op, v[n.a], n.b >= 0 ? v[n.b] : Interval{}, n.n);
    if (v[k].is_empty())
      throw ParseError(shown_, n.column,
                       std::string("'") + std::string(info(n.op).name) + "' is undefined for these constant arguments");
  }
  return v[i];
}

int Builder::apply(Op op, int a, int b, int n_exp, int column) {
  if (op == Op::Add || op == Op::Mul || op == Op::Min || op == Op::Max)
    if (b >= 0 && b < a) std::swap(a, b);  // commutative: one node for x*y and y*x
  const Node& na = e_.nodes[a];
  const bool all_const = na.op == Op::Const && (b < 0 || e_.nodes[b].op == Op::Const);
  if (all_const) {
    const Interval ia{na.lo, na.hi};
    const Interval ib = b >= 0 ? Interval{e_.nodes[b].lo, e_.nodes[b].hi} : Interval{};
    const Interval r = iv::apply(op, ia, ib, n_exp);
    if (r.is_empty())
      throw ParseError(shown_, column,
                       std::string("'") + std::string(info(op).name) + "' is undefined for these constant arguments");
    return constant(r.lo, r.hi, column);
  }
  Node n;
  n.op = op;
  n.a = a;
  n.b = b;
  n.n = n_exp;
  n.column = column;
  return intern(n);
}

int Builder::intern(const Node& n) {
  auto key = std::make_tuple(static_cast<int>(n.op), n.a, n.b, n.n, n.lo, n.hi);
  auto it = index_.find(key);
  if (it != index_.end()) return it->second;
  e_.nodes.push_back(n);
  unsigned char f = n.op == Op::VarX || n.op == Op::VarY || n.op == Op::VarZ ? kHasVar
                    : n.op == Op::Param                                      ? kHasParam
                                                                             : 0;
  if (n.a >= 0) f |= flags_[n.a];
  if (n.b >= 0) f |= flags_[n.b];
  flags_.push_back(f);
  const int id = static_cast<int>(e_.nodes.size()) - 1;
  index_.emplace(key, id);
  return id;
}

void prune(Expr& e) {
  std::vector<char> live(e.nodes.size(), 0);
  live[e.root] = 1;
  for (int i = e.root; i >= 0; --i) {
    if (!live[i]) continue;
    if (e.nodes[i].a >= 0) live[e.nodes[i].a] = 1;
    if (e.nodes[i].b >= 0) live[e.nodes[i].b] = 1;
  }
  std::vector<int> remap(e.nodes.size(), -1);
  std::vector<Node> out;
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    if (!live[i]) continue;
    Node n = e.nodes[i];
    if (n.a >= 0) n.a = remap[n.a];
    if (n.b >= 0) n.b = remap[n.b];
    remap[i] = static_cast<int>(out.size());
    out.push_back(n);
  }
  e.root = remap[e.root];
  e.nodes = std::move(out);
}

bool decimal_enclosure(const std::string& text, double* lo, double* hi) {
  // strtod rounds in the current rounding mode: down, then up.
  const int mode = std::fegetround();
  std::fesetround(FE_DOWNWARD);
  *lo = std::strtod(text.c_str(), nullptr);
  std::fesetround(FE_UPWARD);
  *hi = std::strtod(text.c_str(), nullptr);
  std::fesetround(mode);
  return std::isfinite(*lo) && std::isfinite(*hi);
}

}  // namespace beamcast::detail
