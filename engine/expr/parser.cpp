// Formula → DAG. A recursive-descent parser over the grammar
//   expr    := term (('+' | '-') term)*
//   term    := unary (('*' | '/') unary)*
//   unary   := '-' unary | power
//   power   := primary ('^' unary)?          (right-associative, binds tightest)
//   primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
// Nodes are hash-consed and constant subexpressions folded (as double
// intervals, so a folded constant still encloses the exact value).
// The recursion is bounded (docs/spec.md §7): a run of unary minuses is a
// loop, and each '(' , function call and '^' operand counts one level of
// kMaxFormulaDepth, so no formula can exhaust the stack.
// Columns count code points, not bytes, so the caret of a message sits
// under a non-ASCII character; bytes that are not UTF-8 are shown as U+FFFD.
#include <algorithm>
#include <cctype>
#include <cfenv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <tuple>
#include <vector>

#include "interval/interval.h"
#include "expr/expr.h"
#include "util/error.h"

namespace beamcast {
namespace {

constexpr double kPiD = 3.141592653589793116;  // nearest double to pi
constexpr double kED = 2.718281828459045091;   // nearest double to e

class Builder {
 public:
  Builder(Expr& e, const std::string& shown) : e_(e), shown_(shown) {}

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
        throw ParseError(shown_, column,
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
  const std::string& shown_;  // the formula as messages show it
  std::map<std::tuple<int, int, int, int, double, double>, int> index_;
};

// The formula as messages show it, and the column of each byte: columns
// count code points, and a byte that is not part of valid UTF-8 is shown as
// U+FFFD (one column), so every message is valid UTF-8 and its caret sits
// under the character it names.
struct Display {
  std::string text;          // the formula, valid UTF-8
  std::vector<int> columns;  // columns[p]: the 1-based column of byte p (size + 1 entries)
};

// The length of the UTF-8 sequence that starts at s[p] (its code point in
// *code), or 0 if none does.
size_t utf8_length(const std::string& s, size_t p, uint32_t* code = nullptr) {
  const unsigned char c = static_cast<unsigned char>(s[p]);
  size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (n == 0 || p + n > s.size()) return 0;
  uint32_t cp = n == 1 ? c : n == 2 ? c & 0x1F : n == 3 ? c & 0x0F : c & 0x07;
  for (size_t i = 1; i < n; ++i) {
    const unsigned char k = static_cast<unsigned char>(s[p + i]);
    if ((k >> 6) != 0x2) return 0;
    cp = (cp << 6) | (k & 0x3F);
  }
  // Overlong forms, surrogates and values past U+10FFFF are not UTF-8.
  static const uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  if (code) *code = cp;
  return n;
}

Display display(const std::string& s) {
  Display d;
  d.columns.assign(s.size() + 1, 0);
  int col = 1;
  for (size_t p = 0; p < s.size();) {
    size_t n = utf8_length(s, p);
    if (n == 0) {
      d.text += "\xEF\xBF\xBD";  // U+FFFD REPLACEMENT CHARACTER
      n = 1;
    } else {
      d.text.append(s, p, n);
    }
    for (size_t i = 0; i < n; ++i) d.columns[p + i] = col;
    p += n;
    ++col;
  }
  d.columns[s.size()] = col;
  return d;
}

class Parser {
 public:
  Parser(const std::string& s, const Display& d, const std::map<std::string, double>& params, Expr& e)
      : s_(s), d_(d), params_(params), b_(e, d.text) {}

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
  [[noreturn]] void fail_at(size_t p, const std::string& what) { throw ParseError(d_.text, col(p), what); }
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
  int col(size_t p) const { return d_.columns[std::min(p, s_.size())]; }

  // One level of nesting ('(', a function's arguments, the operand of '^'):
  // the recursion stays within kMaxFormulaDepth levels.
  class Level {
   public:
    Level(Parser& p, size_t at) : p_(p) {
      if (++p_.depth_ > kMaxFormulaDepth)
        p_.fail_at(at, "the formula nests deeper than " + std::to_string(kMaxFormulaDepth) +
                           " levels (parentheses, function calls and chained '^' together)");
    }
    ~Level() { --p_.depth_; }
    Level(const Level&) = delete;
    Level& operator=(const Level&) = delete;

   private:
    Parser& p_;
  };

  int expr() {
    int lhs = term();
    for (;;) {
      skip_ws();
      size_t p = pos_;
      if (eat('+')) lhs = b_.apply(Op::Add, lhs, term(), 0, col(p));
      else if (eat('-')) lhs = b_.apply(Op::Sub, lhs, term(), 0, col(p));
      else return lhs;
    }
  }
  int term() {
    int lhs = unary();
    for (;;) {
      skip_ws();
      size_t p = pos_;
      if (eat('*')) lhs = b_.apply(Op::Mul, lhs, unary(), 0, col(p));
      else if (eat('/')) lhs = b_.apply(Op::Div, lhs, unary(), 0, col(p));
      else return lhs;
    }
  }
  // unary := '-' unary | power, as a loop: negation is exact, so an even
  // number of minuses is the operand itself and an odd number one Neg.
  int unary() {
    skip_ws();
    size_t first = pos_;
    bool negate = false;
    while (eat('-')) negate = !negate;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == '+') fail("unary '+' is not supported");
    int r = power();
    return negate ? b_.apply(Op::Neg, r, -1, 0, col(first)) : r;
  }
  int power() {
    int base = primary();
    skip_ws();
    size_t p = pos_;
    if (!eat('^')) return base;
    Level level(*this, p);
    int ex = unary();
    return make_power(base, ex, col(p), p);
  }
  // x^n with n an integer constant is an integer power, whatever its size
  // (up to kMaxIntPower); anything else is real.
  int make_power(int base, int ex, int column, size_t at) {
    const Node& ne = b_.node(ex);
    if (ne.op == Op::Const && ne.lo == ne.hi && std::floor(ne.lo) == ne.lo) {
      if (!(std::fabs(ne.lo) <= kMaxIntPower))
        fail_at(at, "integer exponent " + number_text(ne.lo) + " is too large (at most " +
                        std::to_string(kMaxIntPower) + " in magnitude)");
      int n = static_cast<int>(ne.lo);
      if (n == 1) return base;
      return b_.apply(Op::PowI, base, -1, n, column);
    }
    return b_.apply(Op::Pow, base, ex, 0, column);
  }
  static std::string number_text(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  }

  int primary() {
    skip_ws();
    if (pos_ >= s_.size()) fail("expected a number, variable, function or '('");
    char c = s_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
    if (c == '(') {
      size_t open = pos_++;
      Level level(*this, open);
      int r = expr();
      if (!eat(')')) {
        skip_ws();
        if (pos_ >= s_.size())
          fail_at(pos_, "expected ')' to close the '(' at column " + std::to_string(col(open)));
        fail("expected ')'");
      }
      return r;
    }
    if (c == ')' || c == '*' || c == '/' || c == '^' || c == '+' || c == ',')
      fail("expected a number, variable, function or '('");
    if (static_cast<unsigned char>(c) >= 0x80) {
      uint32_t cp = 0;
      size_t n = utf8_length(s_, pos_, &cp);
      if (n == 0) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
        fail(std::string("byte ") + hex + " is not UTF-8");
      }
      char code[16];
      std::snprintf(code, sizeof code, "U+%04X", static_cast<unsigned>(cp));
      fail("unexpected character '" + s_.substr(pos_, n) + "' (" + code + ")");
    }
    fail(std::string("unexpected character '") + c + "'");
  }
  // number := digits ['.' [digits]] [exponent] | '.' digits [exponent],
  // exponent := ('e' | 'E') ['+' | '-'] digits: at least one digit before
  // the exponent, so ".e5" and "." are errors, not 0.
  int number() {
    auto digit = [&](size_t q) { return q < s_.size() && std::isdigit(static_cast<unsigned char>(s_[q])); };
    size_t start = pos_;
    size_t mantissa_digits = 0;
    while (digit(pos_)) ++pos_, ++mantissa_digits;
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      while (digit(pos_)) ++pos_, ++mantissa_digits;
    }
    // A second point ("1.2.3", "1..") or a mantissa without digits (".", ".e5").
    auto whole_run = [&] {
      size_t q = pos_;
      while (q < s_.size() && (digit(q) || s_[q] == '.' || s_[q] == 'e' || s_[q] == 'E')) ++q;
      return s_.substr(start, q - start);
    };
    if (pos_ < s_.size() && s_[pos_] == '.') fail_at(start, "malformed number '" + whole_run() + "'");
    if (mantissa_digits == 0) fail_at(start, "malformed number '" + whole_run() + "'");
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      size_t q = pos_ + 1;
      if (q < s_.size() && (s_[q] == '+' || s_[q] == '-')) ++q;
      if (!digit(q)) fail_at(start, "malformed number (exponent without digits)");
      pos_ = q;
      while (digit(pos_)) ++pos_;
    }
    std::string text = s_.substr(start, pos_ - start);
    // Enclose the decimal value: strtod rounds in the current rounding mode.
    std::fesetround(FE_DOWNWARD);
    double lo = std::strtod(text.c_str(), nullptr);
    std::fesetround(FE_UPWARD);
    double hi = std::strtod(text.c_str(), nullptr);
    std::fesetround(FE_TONEAREST);
    if (!std::isfinite(lo) || !std::isfinite(hi)) fail_at(start, "number '" + text + "' is out of range");
    return b_.constant(lo, hi, col(start));
  }

  int name() {
    size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
    std::string id = s_.substr(start, pos_ - start);
    int column = col(start);
    if (id == "x") return b_.leaf(Op::VarX, column);
    if (id == "y") return b_.leaf(Op::VarY, column);
    if (id == "z") return b_.leaf(Op::VarZ, column);
    if (id == "pi") return b_.constant(std::nextafter(kPiD, 0.0), std::nextafter(kPiD, 4.0), column);
    if (id == "e") return b_.constant(std::nextafter(kED, 0.0), std::nextafter(kED, 4.0), column);
    if (auto it = params_.find(id); it != params_.end()) return b_.constant(it->second, it->second, column);
    auto fn = function_by_name(id);
    if (!fn) fail_at(start, "unknown name '" + id + "'");
    if (!eat('(')) fail("expected '(' after function '" + id + "'");
    Level level(*this, pos_ - 1);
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
    if (*fn == Op::Pow) return make_power(args[0], args[1], column, start);
    return b_.apply(*fn, args[0], want > 1 ? args[1] : -1, 0, column);
  }

  const std::string& s_;
  const Display& d_;
  const std::map<std::string, double>& params_;
  Builder b_;
  size_t pos_ = 0;
  int depth_ = 0;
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
  // (Not a ParseError: its message would echo the whole formula.)
  if (formula.size() > kMaxFormulaLength)
    throw Error(ErrorKind::Parse, "formula error: the formula is " + std::to_string(formula.size()) +
                                      " bytes long, more than the " + std::to_string(kMaxFormulaLength) +
                                      " allowed");
  const Display shown = display(formula);
  Expr e;
  e.formula = formula;
  // Columns count characters; keep the caret honest by rejecting layout characters.
  size_t layout = formula.find_first_of("\n\t");
  if (layout != std::string::npos)
    throw ParseError(shown.text, shown.columns[layout], "tabs and line breaks are not allowed in a formula");
  Parser p(formula, shown, params, e);
  e.root = p.parse_all();
  prune(e);
  bool has_var = e.uses(Op::VarX) || e.uses(Op::VarY) || e.uses(Op::VarZ);
  if (!has_var) throw ParseError(shown.text, 1, "the formula does not depend on x, y or z");
  return e;
}

std::string shown_formula(const std::string& formula) { return display(formula).text; }

void check_float_constants(const Expr& e) {
  const double kFloatMax = std::numeric_limits<float>::max();
  for (const Node& n : e.nodes)
    if (n.op == Op::Const && !(std::fabs(n.lo) <= kFloatMax && std::fabs(n.hi) <= kFloatMax)) {
      std::ostringstream os;
      os.precision(9);
      os << "the constant " << (std::fabs(n.lo) > std::fabs(n.hi) ? n.lo : n.hi)
         << " is outside float range (magnitude at most " << kFloatMax << "), which the device computes in";
      throw ParseError(shown_formula(e.formula), n.column, os.str());
    }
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
