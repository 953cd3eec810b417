// Formula → DAG. A recursive-descent parser over the grammar
//   expr    := term (('+' | '-') term)*
//   term    := unary (('*' | '/') unary)*
//   unary   := '-' unary | power
//   power   := primary ('^' unary)?          (right-associative, binds tightest)
//   primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
// Nodes are hash-consed and constant subexpressions folded (as double
// intervals, so a folded constant still encloses the exact value).
#include <algorithm>
#include <cctype>
#include <cfenv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <tuple>

#include "interval/interval.h"
#include "expr/expr.h"
#include "util/error.h"

namespace beamcast {
namespace {

constexpr double kPiD = 3.141592653589793116;  // nearest double to pi
constexpr double kED = 2.718281828459045091;   // nearest double to e

class Builder {
 public:
  explicit Builder(Expr& e) : e_(e) {}

  const Node& node(int i) const { return e_.nodes[i]; }

  int leaf(Op op, int column) {
    Node n;
    n.op = op;
    n.column = column;
    return intern(n);
  }
  int constant(double lo, double hi, int column) {
    Node n;
    n.lo = lo;
    n.hi = hi;
    n.column = column;
    return intern(n);
  }
  // Builds op(a, b), folding it when every argument is a constant.
  int apply(Op op, int a, int b, int n_exp, int column) {
    if (op == Op::Add || op == Op::Mul || op == Op::Min || op == Op::Max)
      if (b >= 0 && b < a) std::swap(a, b);  // commutative: one node for x*y and y*x
    const Node& na = e_.nodes[a];
    bool all_const = na.op == Op::Const && (b < 0 || e_.nodes[b].op == Op::Const);
    if (all_const) {
      Interval ia{na.lo, na.hi};
      Interval ib = b >= 0 ? Interval{e_.nodes[b].lo, e_.nodes[b].hi} : Interval{};
      Interval r = iv::apply(op, ia, ib, n_exp);
      if (r.is_empty())
        throw ParseError(e_.formula, column,
                         std::string("'") + std::string(info(op).name) +
                             "' is undefined for these constant arguments");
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

 private:
  int intern(const Node& n) {
    auto key = std::make_tuple(static_cast<int>(n.op), n.a, n.b, n.n, n.lo, n.hi);
    auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    e_.nodes.push_back(n);
    int id = static_cast<int>(e_.nodes.size()) - 1;
    index_.emplace(key, id);
    return id;
  }
  Expr& e_;
  std::map<std::tuple<int, int, int, int, double, double>, int> index_;
};

class Parser {
 public:
  Parser(const std::string& s, const std::map<std::string, double>& params, Expr& e)
      : s_(s), params_(params), b_(e) {}

  int parse_all() {
    skip_ws();
    int r = expr();
    skip_ws();
    if (pos_ < s_.size()) {
      if (s_[pos_] == ')') fail("unexpected ')'");
      fail("expected an operator or the end of the formula");
    }
    return r;
  }

 private:
  [[noreturn]] void fail(const std::string& what) { fail_at(pos_, what); }
  [[noreturn]] void fail_at(size_t p, const std::string& what) {
    throw ParseError(s_, static_cast<int>(p) + 1, what);
  }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool eat(char c) {
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  int col() const { return static_cast<int>(pos_) + 1; }

  int expr() {
    int lhs = term();
    for (;;) {
      skip_ws();
      size_t p = pos_;
      if (eat('+')) lhs = b_.apply(Op::Add, lhs, term(), 0, static_cast<int>(p) + 1);
      else if (eat('-')) lhs = b_.apply(Op::Sub, lhs, term(), 0, static_cast<int>(p) + 1);
      else return lhs;
    }
  }
  int term() {
    int lhs = unary();
    for (;;) {
      skip_ws();
      size_t p = pos_;
      if (eat('*')) lhs = b_.apply(Op::Mul, lhs, unary(), 0, static_cast<int>(p) + 1);
      else if (eat('/')) lhs = b_.apply(Op::Div, lhs, unary(), 0, static_cast<int>(p) + 1);
      else return lhs;
    }
  }
  int unary() {
    skip_ws();
    size_t p = pos_;
    if (eat('-')) return b_.apply(Op::Neg, unary(), -1, 0, static_cast<int>(p) + 1);
    if (pos_ < s_.size() && s_[pos_] == '+') fail("unary '+' is not supported");
    return power();
  }
  int power() {
    int base = primary();
    skip_ws();
    size_t p = pos_;
    if (!eat('^')) return base;
    int column = static_cast<int>(p) + 1;
    int ex = unary();
    return make_power(base, ex, column);
  }
  // x^n with n an integer constant is an integer power; anything else is real.
  int make_power(int base, int ex, int column) {
    const Node& ne = b_.node(ex);
    if (ne.op == Op::Const && ne.lo == ne.hi && std::floor(ne.lo) == ne.lo &&
        std::fabs(ne.lo) <= kMaxIntPower) {
      int n = static_cast<int>(ne.lo);
      if (n == 1) return base;
      return b_.apply(Op::PowI, base, -1, n, column);
    }
    return b_.apply(Op::Pow, base, ex, 0, column);
  }

  int primary() {
    skip_ws();
    if (pos_ >= s_.size()) fail("expected a number, variable, function or '('");
    char c = s_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
    if (c == '(') {
      size_t open = pos_++;
      int r = expr();
      if (!eat(')')) {
        skip_ws();
        if (pos_ >= s_.size()) fail_at(pos_, "expected ')' to close the '(' at column " + std::to_string(open + 1));
        fail("expected ')'");
      }
      return r;
    }
    if (c == ')' || c == '*' || c == '/' || c == '^' || c == '+' || c == ',')
      fail("expected a number, variable, function or '('");
    fail(std::string("unexpected character '") + c + "'");
  }

  int number() {
    size_t start = pos_;
    while (pos_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '.')) ++pos_;
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      size_t q = pos_ + 1;
      if (q < s_.size() && (s_[q] == '+' || s_[q] == '-')) ++q;
      if (q >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[q])))
        fail_at(start, "malformed number (exponent without digits)");
      pos_ = q;
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    }
    std::string text = s_.substr(start, pos_ - start);
    if (std::count(text.begin(), text.end(), '.') > 1 || text == ".")
      fail_at(start, "malformed number '" + text + "'");
    // Enclose the decimal value: strtod rounds in the current rounding mode.
    std::fesetround(FE_DOWNWARD);
    double lo = std::strtod(text.c_str(), nullptr);
    std::fesetround(FE_UPWARD);
    double hi = std::strtod(text.c_str(), nullptr);
    std::fesetround(FE_TONEAREST);
    if (!std::isfinite(lo) || !std::isfinite(hi)) fail_at(start, "number '" + text + "' is out of range");
    return b_.constant(lo, hi, static_cast<int>(start) + 1);
  }

  int name() {
    size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
    std::string id = s_.substr(start, pos_ - start);
    int column = static_cast<int>(start) + 1;
    if (id == "x") return b_.leaf(Op::VarX, column);
    if (id == "y") return b_.leaf(Op::VarY, column);
    if (id == "z") return b_.leaf(Op::VarZ, column);
    if (id == "pi") return b_.constant(std::nextafter(kPiD, 0.0), std::nextafter(kPiD, 4.0), column);
    if (id == "e") return b_.constant(std::nextafter(kED, 0.0), std::nextafter(kED, 4.0), column);
    if (auto it = params_.find(id); it != params_.end()) return b_.constant(it->second, it->second, column);
    auto fn = function_by_name(id);
    if (!fn) fail_at(start, "unknown name '" + id + "'");
    if (!eat('(')) fail("expected '(' after function '" + id + "'");
    std::vector<int> args;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == ')') {
      ++pos_;
    } else {
      args.push_back(expr());
      while (eat(',')) args.push_back(expr());
      if (!eat(')')) {
        skip_ws();
        fail("expected ',' or ')' in the arguments of '" + id + "'");
      }
    }
    int want = info(*fn).arity;
    if (static_cast<int>(args.size()) != want)
      fail_at(start, "function '" + id + "' takes " + std::to_string(want) +
                         (want == 1 ? " argument" : " arguments") + ", got " + std::to_string(args.size()));
    if (*fn == Op::Pow) return make_power(args[0], args[1], column);
    return b_.apply(*fn, args[0], want > 1 ? args[1] : -1, 0, column);
  }

  const std::string& s_;
  const std::map<std::string, double>& params_;
  Builder b_;
  size_t pos_ = 0;
};

// Keep only the nodes reachable from the root (folding leaves dead constants).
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

}  // namespace

Expr parse(const std::string& formula, const std::map<std::string, double>& params) {
  Expr e;
  e.formula = formula;
  for (char c : formula)
    if (c == '\n' || c == '\t') {
      // Columns count characters; keep the caret honest by rejecting layout characters.
      size_t p = formula.find(c);
      throw ParseError(formula, static_cast<int>(p) + 1, "tabs and line breaks are not allowed in a formula");
    }
  Parser p(formula, params, e);
  e.root = p.parse_all();
  prune(e);
  bool has_var = e.uses(Op::VarX) || e.uses(Op::VarY) || e.uses(Op::VarZ);
  if (!has_var) throw ParseError(formula, 1, "the formula does not depend on x, y or z");
  return e;
}

std::vector<Op> Expr::ops_used() const {
  std::vector<Op> out;
  for (const Node& n : nodes)
    if (std::find(out.begin(), out.end(), n.op) == out.end()) out.push_back(n.op);
  return out;
}

bool Expr::uses(Op op) const {
  for (const Node& n : nodes)
    if (n.op == op) return true;
  return false;
}

std::string to_string(const Expr& e) {
  std::ostringstream os;
  os.precision(17);
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    os << "v" << i << " = " << info(n.op).name;
    if (n.op == Op::Const) os << " [" << n.lo << ", " << n.hi << "]";
    if (n.a >= 0) os << " v" << n.a;
    if (n.b >= 0) os << " v" << n.b;
    if (n.op == Op::PowI) os << " " << n.n;
    os << "\n";
  }
  os << "root v" << e.root << "\n";
  return os.str();
}

}  // namespace beamcast
