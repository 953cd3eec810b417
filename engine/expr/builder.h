// The DAG builder both readers of the expr layer share (the formula parser,
// parser.cpp, and the .vm tape reader, vm.cpp), so that a model read either
// way is the same DAG node for node: hash-consing (one node per distinct
// operation), constant folding as double intervals, and pruning to what the
// root reaches. Internal to engine/expr.
#pragma once
#include <cstddef>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "expr/expr.h"

namespace beamcast::detail {

class Builder {
 public:
  // `shown`: the formula as messages show it (ParseError's text).
  Builder(Expr& e, const std::string& shown) : e_(e), shown_(shown) {}

  const Node& node(int i) const { return e_.nodes[i]; }
  int size() const { return static_cast<int>(e_.nodes.size()); }

  int leaf(Op op, int column);
  int constant(double lo, double hi, int column);
  // The parameter of that index in Expr::param_names: a leaf, never folded.
  int param(int index, int column);
  // Whether node i depends on a parameter and on no variable.
  bool uniform(int i) const { return flags_[i] == kHasParam; }
  // Node i's value (i uniform or a constant) at Expr::param_values, folded
  // as apply() folds constants; marks the parameters it reaches structural.
  Interval fold_structural(int i);
  // op(a, b) (b = -1 for one argument), folded when every argument is a
  // constant; a fold outside the op's domain throws ParseError at `column`.
  int apply(Op op, int a, int b, int n_exp, int column);
  // A node as it is (its arguments already nodes of this builder).
  int intern(const Node& n);

 private:
  struct KeyHash {
    size_t operator()(const std::tuple<int, int, int, int, double, double>& k) const;
  };
  static constexpr unsigned char kHasVar = 1, kHasParam = 2;
  Expr& e_;
  const std::string& shown_;
  std::vector<unsigned char> flags_;  // per node: kHasVar | kHasParam
  std::unordered_map<std::tuple<int, int, int, int, double, double>, int, KeyHash> index_;
};

// Keeps only the nodes reachable from e.root, in their order.
void prune(Expr& e);

// The double interval enclosing the decimal `text` (a number the formula
// grammar accepts); false if a bound is not finite.
bool decimal_enclosure(const std::string& text, double* lo, double* hi);

// The rounding-nearest doubles next to pi and e, as the parser encloses them.
inline constexpr double kPiD = 3.141592653589793116;
inline constexpr double kED = 2.718281828459045091;

}  // namespace beamcast::detail
