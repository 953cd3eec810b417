// Formula → DAG. A recursive-descent parser over the grammar
//   formula := (name '=' expr ';')* expr     (named sub-expressions)
//   expr    := term (('+' | '-') term)*
//   term    := unary (('*' | '/') unary)*
//   unary   := '-' unary | power
//   power   := primary ('^' unary)?          (right-associative, binds tightest)
//   primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
// Nodes are hash-consed and constant subexpressions folded (as double
// intervals, so a folded constant still encloses the exact value) by the
// builder the .vm reader shares (builder.h); a defined name is a leaf
// that stands for its definition's node.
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
#include <iterator>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "interval/interval.h"
#include "expr/builder.h"
#include "expr/expr.h"
#include "util/error.h"

namespace beamcast {
namespace {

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
  Parser(const std::string& s, const Display& d, const std::map<std::string, double>& params,
         const std::vector<Predefined>& predefined, Expr& e)
      : s_(s), d_(d), params_(params), b_(e, d.text) {
    for (const Predefined& p : predefined) defined_[p.name] = Name{import(*p.expr), 0, p.what};
  }

  // formula := (name '=' expr ';')* expr. Each statement is parsed in turn;
  // a name is a leaf that stands for its definition's node, so nesting
  // through names costs no recursion.
  int parse_all() {
    find_definitions();
    for (statement_ = 1;; ++statement_) {
      skip_ws();
      size_t name_at = pos_, name_end = pos_;
      const bool definition = definition_ahead(&name_end);
      try {
        if (!definition) return final_expression();
        define(name_at, name_end);
      } catch (const ParseError& e) {
        // Name the statement when there is more than one.
        std::string where = definition ? "the definition of '" + current_ + "'" : "the expression of F";
        if (!definition && statement_ == 1) throw;
        throw ParseError(d_.text, e.column(),
                         "in statement " + std::to_string(statement_) + " (" + where + "): " + e.reason());
      }
    }
  }

 private:
  struct Name {
    int node;
    int statement;     // where it is defined; 0: before the formula
    std::string what;  // for a name defined before the formula: what it is
  };

  static bool ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
  static bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

  // Whether the statement at pos_ is `NAME = ...` (and where NAME ends).
  bool definition_ahead(size_t* name_end) const {
    size_t q = pos_;
    if (q >= s_.size() || !ident_start(s_[q])) return false;
    while (q < s_.size() && ident_char(s_[q])) ++q;
    *name_end = q;
    while (q < s_.size() && std::isspace(static_cast<unsigned char>(s_[q]))) ++q;
    return q < s_.size() && s_[q] == '=';
  }

  // The names defined anywhere in the formula and their statements, read
  // ahead in one pass so that a use before the definition is named as such.
  void find_definitions() {
    int statement = 1;
    for (size_t p = 0; p <= s_.size(); ++p) {
      if (p == 0 || s_[p - 1] == ';') {
        if (p > 0) ++statement;
        size_t q = p;
        while (q < s_.size() && std::isspace(static_cast<unsigned char>(s_[q]))) ++q;
        size_t start = q;
        if (q < s_.size() && ident_start(s_[q])) {
          while (q < s_.size() && ident_char(s_[q])) ++q;
          size_t end = q;
          while (q < s_.size() && std::isspace(static_cast<unsigned char>(s_[q]))) ++q;
          if (q < s_.size() && s_[q] == '=') later_.emplace(s_.substr(start, end - start), statement);
        }
      }
    }
  }

  void define(size_t name_at, size_t name_end) {
    current_ = s_.substr(name_at, name_end - name_at);
    const std::string& id = current_;
    auto refuse = [&](const std::string& why) { fail_at(name_at, "'" + id + "' " + why + " and cannot be defined"); };
    if (id == "x" || id == "y" || id == "z") refuse("is a variable");
    if (id == "pi" || id == "e") refuse("is a constant");
    if (function_by_name(id)) refuse("is a function");
    if (params_.count(id)) refuse("is a parameter");
    if (auto it = defined_.find(id); it != defined_.end()) {
      const Name& n = it->second;
      fail_at(name_at, "'" + id + "' is already defined (" +
                           (n.statement == 0 ? n.what : "statement " + std::to_string(n.statement)) + ")");
    }
    pos_ = name_end;
    skip_ws();
    ++pos_;  // '='
    const int r = expr();
    skip_ws();
    if (pos_ >= s_.size())
      fail("expected ';' after the definition of '" + id + "' (the formula ends with the expression of F)");
    if (s_[pos_] == ')') fail("unexpected ')'");
    if (s_[pos_] != ';') fail("expected an operator or ';' after the definition of '" + id + "'");
    ++pos_;
    skip_ws();
    if (pos_ >= s_.size()) fail("expected the expression of F after the definitions");
    defined_[id] = Name{r, statement_, ""};
  }

  int final_expression() {
    current_.clear();
    const int r = expr();
    skip_ws();
    if (pos_ < s_.size()) {
      if (s_[pos_] == ')') fail("unexpected ')'");
      if (s_[pos_] == ';')
        fail("';' ends a definition (NAME = EXPRESSION;), but this is the expression of F, which ends the formula");
      fail("expected an operator or the end of the formula");
    }
    return r;
  }

  // Copies the nodes of `e` into this formula's DAG; returns its root.
  int import(const Expr& e) {
    std::vector<int> id(e.nodes.size());
    for (size_t i = 0; i < e.nodes.size(); ++i) {
      Node n = e.nodes[i];
      if (n.a >= 0) n.a = id[n.a];
      if (n.b >= 0) n.b = id[n.b];
      id[i] = b_.intern(n);
    }
    return id[e.root];
  }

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
  // An exponent with parameters is folded now (they become structural):
  // whether x^n is an integer power depends on n's value.
  int make_power(int base, int ex, int column, size_t at) {
    if (b_.uniform(ex)) {
      const Interval c = b_.fold_structural(ex);
      ex = b_.constant(c.lo, c.hi, b_.node(ex).column);
    }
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
    double lo = 0.0, hi = 0.0;
    if (!detail::decimal_enclosure(text, &lo, &hi)) fail_at(start, "number '" + text + "' is out of range");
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
    if (id == "pi") return b_.constant(std::nextafter(detail::kPiD, 0.0), std::nextafter(detail::kPiD, 4.0), column);
    if (id == "e") return b_.constant(std::nextafter(detail::kED, 0.0), std::nextafter(detail::kED, 4.0), column);
    if (auto it = params_.find(id); it != params_.end())
      return b_.param(static_cast<int>(std::distance(params_.begin(), it)), column);
    if (auto it = defined_.find(id); it != defined_.end()) return it->second.node;
    auto fn = function_by_name(id);
    if (!fn) {
      if (id == current_) fail_at(start, "'" + id + "' is used in its own definition");
      if (auto it = later_.find(id); it != later_.end() && it->second > statement_)
        fail_at(start, "'" + id + "' is used before its definition (statement " + std::to_string(it->second) + ")");
      fail_at(start, "unknown name '" + id + "'");
    }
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
  detail::Builder b_;
  size_t pos_ = 0;
  int depth_ = 0;
  int statement_ = 1;
  std::string current_;                     // the name being defined, if any
  std::unordered_map<std::string, Name> defined_;
  std::unordered_map<std::string, int> later_;  // every name a statement defines: its first statement
};

}  // namespace

Expr parse(const std::string& formula, const std::map<std::string, double>& params) {
  return parse(formula, params, {});
}

Expr parse(const std::string& formula, const std::map<std::string, double>& params,
           const std::vector<Predefined>& predefined) {
  // (Not a ParseError: its message would echo the whole formula.)
  if (formula.size() > kMaxFormulaLength)
    throw Error(ErrorKind::Parse, "formula error: the formula is " + std::to_string(formula.size()) +
                                      " bytes long, more than the " + std::to_string(kMaxFormulaLength) +
                                      " allowed");
  const Display shown = display(formula);
  Expr e;
  e.formula = formula;
  for (const auto& [name, value] : params) {
    e.param_names.push_back(name);
    e.param_values.push_back(value);
  }
  e.param_structural.assign(params.size(), 0);
  // Columns count characters; keep the caret honest by rejecting layout characters.
  size_t layout = formula.find_first_of("\n\t");
  if (layout != std::string::npos)
    throw ParseError(shown.text, shown.columns[layout], "tabs and line breaks are not allowed in a formula");
  Parser p(formula, shown, params, predefined, e);
  e.root = p.parse_all();
  detail::prune(e);
  bool has_var = e.uses(Op::VarX) || e.uses(Op::VarY) || e.uses(Op::VarZ);
  if (!has_var) throw ParseError(shown.text, 1, "the formula does not depend on x, y or z");
  slot_values(e, param_slots(e));  // the values given must keep every op in its domain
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
  const ParamSlots slots = param_slots(e);
  const std::vector<Interval> values = slot_values(e, slots);
  for (size_t k = 0; k < values.size(); ++k)
    if (!(std::fabs(values[k].lo) <= kFloatMax && std::fabs(values[k].hi) <= kFloatMax)) {
      std::ostringstream os;
      os.precision(9);
      os << "the constant " << (std::fabs(values[k].lo) > std::fabs(values[k].hi) ? values[k].lo : values[k].hi)
         << " is outside float range (magnitude at most " << kFloatMax << "), which the device computes in";
      throw ParseError(shown_formula(e.formula), e.nodes[slots.nodes[k]].column, os.str());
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
    if (n.op == Op::Param) os << " " << e.param_names.at(n.n) << " = " << e.param_values.at(n.n);
    if (n.a >= 0) os << " v" << n.a;
    if (n.b >= 0) os << " v" << n.b;
    if (n.op == Op::PowI) os << " " << n.n;
    os << "\n";
  }
  os << "root v" << e.root << "\n";
  return os.str();
}

}  // namespace beamcast
