// fidget's .vm tapes → the Expr DAG and the formula text of the same DAG.
// Two passes over the lines: the first collects every instruction's ID (so
// that a use before its definition is named as such), the second builds.
// Each instruction is built with the very calls the formula parser makes for
// the definition written for it (`_2=_0*_1;`), so the formula text parses
// back to the same nodes in the same order; tests/test_vm.cpp checks it.
#include "expr/vm.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "expr/builder.h"
#include "util/error.h"

namespace beamcast {
namespace {

// How an op of the tape is built: the formula's op, and how it is written.
enum class Form { Var, Const, Prefix, Infix, Call, Square, Recip };
struct TapeOp {
  std::string_view name;
  Form form;
  Op op;
  int arity;
  std::string_view text;  // the formula's operator or function name
};

// fidget's ops that the op table holds (docs/spec.md §2 "Models as tapes").
constexpr TapeOp kTapeOps[] = {
    {"var-x", Form::Var, Op::VarX, 0, "x"},    {"var-y", Form::Var, Op::VarY, 0, "y"},
    {"var-z", Form::Var, Op::VarZ, 0, "z"},    {"const", Form::Const, Op::Const, 1, ""},
    {"add", Form::Infix, Op::Add, 2, "+"},     {"sub", Form::Infix, Op::Sub, 2, "-"},
    {"mul", Form::Infix, Op::Mul, 2, "*"},     {"div", Form::Infix, Op::Div, 2, "/"},
    {"min", Form::Call, Op::Min, 2, "min"},    {"max", Form::Call, Op::Max, 2, "max"},
    {"neg", Form::Prefix, Op::Neg, 1, "-"},    {"square", Form::Square, Op::PowI, 1, "^2"},
    {"recip", Form::Recip, Op::Div, 1, "1/"},  {"sqrt", Form::Call, Op::Sqrt, 1, "sqrt"},
    {"abs", Form::Call, Op::Abs, 1, "abs"},    {"exp", Form::Call, Op::Exp, 1, "exp"},
    {"ln", Form::Call, Op::Log, 1, "log"},     {"sin", Form::Call, Op::Sin, 1, "sin"},
    {"cos", Form::Call, Op::Cos, 1, "cos"},    {"tan", Form::Call, Op::Tan, 1, "tan"},
    {"atan", Form::Call, Op::Atan, 1, "atan"},
};

// fidget's other ops: named as such rather than as unknown.
constexpr std::string_view kFidgetOnly[] = {"floor", "ceil", "round", "asin", "acos", "not",
                                            "atan2", "compare", "mod", "and", "or"};

const TapeOp* tape_op(std::string_view name) {
  for (const TapeOp& t : kTapeOps)
    if (t.name == name) return &t;
  return nullptr;
}

struct Line {
  int number;                           // 1-based line of the file
  std::vector<std::string_view> words;  // ID OP ARG...
};

std::vector<Line> instructions(const std::string& text) {
  std::vector<Line> out;
  std::string_view rest(text);
  for (int number = 1; !rest.empty(); ++number) {
    const size_t nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    Line l{number, {}};
    for (size_t p = 0; p < line.size();) {
      while (p < line.size() && std::isspace(static_cast<unsigned char>(line[p]))) ++p;
      if (p >= line.size()) break;
      if (l.words.empty() && line[p] == '#') break;  // a comment line
      size_t q = p;
      while (q < line.size() && !std::isspace(static_cast<unsigned char>(line[q]))) ++q;
      l.words.push_back(line.substr(p, q - p));
      p = q;
    }
    if (!l.words.empty()) out.push_back(std::move(l));
  }
  return out;
}

// A constant as the formula grammar writes numbers, with an optional sign:
// the magnitude's text and whether it is negated; nullopt if malformed.
std::optional<std::pair<std::string, bool>> constant_text(std::string_view w) {
  bool negative = false;
  if (!w.empty() && (w[0] == '-' || w[0] == '+')) {
    negative = w[0] == '-';
    w.remove_prefix(1);
  }
  auto digit = [&](size_t i) { return i < w.size() && w[i] >= '0' && w[i] <= '9'; };
  size_t i = 0, digits = 0;
  while (digit(i)) ++i, ++digits;
  if (i < w.size() && w[i] == '.') {
    ++i;
    while (digit(i)) ++i, ++digits;
  }
  if (digits == 0) return std::nullopt;
  if (i < w.size() && (w[i] == 'e' || w[i] == 'E')) {
    ++i;
    if (i < w.size() && (w[i] == '+' || w[i] == '-')) ++i;
    if (!digit(i)) return std::nullopt;
    while (digit(i)) ++i;
  }
  if (i != w.size()) return std::nullopt;
  return std::make_pair(std::string(w), negative);
}

std::string base36(int k) {
  std::string s;
  do {
    s.insert(s.begin(), "0123456789abcdefghijklmnopqrstuvwxyz"[k % 36]);
    k /= 36;
  } while (k > 0);
  return s;
}

std::string quoted(std::string_view w) {
  constexpr size_t kShown = 40;  // a word past this is shown cut
  std::string s(w.substr(0, kShown));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
  return "'" + s + (w.size() > kShown ? "...'" : "'");
}

class Reader {
 public:
  Reader(const std::string& source, const std::string& prefix) : source_(source), prefix_(prefix) {}

  Tape read(const std::string& text) {
    const std::vector<Line> lines = instructions(text);
    if (lines.empty()) throw Error(ErrorKind::Scene, source_ + ":1: the tape is empty (no instructions)");
    for (const Line& l : lines) first_line_.emplace(l.words[0], l.number);

    Tape t;
    detail::Builder b(t.expr, kNoFormula);
    std::unordered_map<std::string_view, std::pair<int, int>> defined;  // ID -> (node, instruction)
    defined.reserve(lines.size());
    int root = -1;
    for (const Line& l : lines) {
      line_ = l.number;
      const std::string_view id = l.words[0];
      if (auto it = defined.find(id); it != defined.end())
        fail(quoted(id) + " is already defined (line " + std::to_string(first_line_.at(id)) + ")");
      if (l.words.size() < 2) fail("expected an op after the ID " + quoted(id));
      const TapeOp* op = tape_op(l.words[1]);
      if (!op) unknown_op(l.words[1]);
      const int given = static_cast<int>(l.words.size()) - 2;
      if (given != op->arity)
        fail(quoted(op->name) + " takes " + std::to_string(op->arity) +
             (op->arity == 1 ? " argument" : " arguments") + ", got " + std::to_string(given));
      std::string name = prefix_ + base36(t.instructions);
      std::string def = name + "=";
      int args[2] = {-1, -1};
      std::string arg_names[2];
      if (op->form != Form::Const)
        for (int i = 0; i < op->arity; ++i) {
          const std::string_view a = l.words[2 + i];
          auto it = defined.find(a);
          if (it == defined.end()) undefined(a, id);
          args[i] = it->second.first;
          arg_names[i] = prefix_ + base36(it->second.second);
        }
      try {
        root = build(b, *op, l, args, arg_names, &def);
      } catch (const ParseError& e) {
        fail(quoted(op->name) + ": " + e.reason());
      }
      t.definitions += def + ";";
      defined.emplace(id, std::make_pair(root, t.instructions));
      t.root = std::move(name);
      ++t.instructions;
    }
    t.expr.root = root;
    detail::prune(t.expr);
    if (!(t.expr.uses(Op::VarX) || t.expr.uses(Op::VarY) || t.expr.uses(Op::VarZ)))
      fail("the tape's root does not depend on x, y or z");
    t.expr.formula = t.formula();
    return t;
  }

 private:
  // The calls the formula parser makes for `def`'s right-hand side.
  int build(detail::Builder& b, const TapeOp& op, const Line& l, const int* args, const std::string* names,
            std::string* def) {
    const int at = l.number;
    switch (op.form) {
      case Form::Var: *def += op.text; return b.leaf(op.op, at);
      case Form::Const: {
        auto c = constant_text(l.words[2]);
        if (!c) fail("malformed constant " + quoted(l.words[2]) + " (expected a decimal number such as -1.5e-3)");
        double lo = 0.0, hi = 0.0;
        if (!detail::decimal_enclosure(c->first, &lo, &hi)) fail("constant " + quoted(l.words[2]) + " is out of range");
        *def += (c->second ? "-" : "") + c->first;
        const int k = b.constant(lo, hi, at);
        return c->second ? b.apply(Op::Neg, k, -1, 0, at) : k;
      }
      case Form::Prefix: *def += std::string(op.text) + names[0]; return b.apply(op.op, args[0], -1, 0, at);
      case Form::Infix:
        *def += names[0] + std::string(op.text) + names[1];
        return b.apply(op.op, args[0], args[1], 0, at);
      case Form::Call:
        *def += std::string(op.text) + "(" + names[0] + (op.arity == 2 ? "," + names[1] : "") + ")";
        return b.apply(op.op, args[0], op.arity == 2 ? args[1] : -1, 0, at);
      case Form::Square:
        *def += names[0] + "^2";
        b.constant(2.0, 2.0, at);  // the parser reads the exponent as a constant first
        return b.apply(Op::PowI, args[0], -1, 2, at);
      case Form::Recip: {
        *def += "1/" + names[0];
        const int one = b.constant(1.0, 1.0, at);
        return b.apply(Op::Div, one, args[0], 0, at);
      }
    }
    fail("internal: unhandled op form");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorKind::Scene, source_ + ":" + std::to_string(line_) + ": " + what);
  }
  [[noreturn]] void unknown_op(std::string_view w) const {
    for (std::string_view f : kFidgetOnly)
      if (f == w) fail("op " + quoted(w) + " (a fidget op) has no counterpart in beamcast's op table");
    std::string known;
    for (const TapeOp& t : kTapeOps) known += (known.empty() ? "" : " ") + std::string(t.name);
    fail("unknown op " + quoted(w) + " (expected one of " + known + ")");
  }
  [[noreturn]] void undefined(std::string_view a, std::string_view id) const {
    if (a == id) fail(quoted(a) + " is used in its own definition");
    if (auto it = first_line_.find(a); it != first_line_.end())
      fail(quoted(a) + " is used before its definition (line " + std::to_string(it->second) + ")");
    fail(quoted(a) + " is not defined (an argument is the ID of an earlier line)");
  }

  inline static const std::string kNoFormula;  // fold errors are rethrown with the line
  const std::string& source_;
  const std::string& prefix_;
  int line_ = 0;
  std::unordered_map<std::string_view, int> first_line_;  // every ID: the first line defining it
};

}  // namespace

Tape read_tape(const std::string& text, const std::string& source, const std::string& prefix) {
  return Reader(source, prefix).read(text);
}

std::string read_tape_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(ErrorKind::Io, path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, path + ": cannot open for reading: " + std::generic_category().message(errno));
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxTapeBytes)
      throw Error(ErrorKind::Scene, path + ": the tape is larger than " + std::to_string(kMaxTapeBytes >> 20) +
                                        " MiB, the most a model may be");
  }
  if (in.bad()) throw Error(ErrorKind::Io, path + ": read error");
  return text;
}

void check_tape_float_constants(const Expr& e, const std::string& source) {
  const double kFloatMax = std::numeric_limits<float>::max();
  for (const Node& n : e.nodes)
    if (n.op == Op::Const && !(std::fabs(n.lo) <= kFloatMax && std::fabs(n.hi) <= kFloatMax)) {
      std::ostringstream os;
      os.precision(9);
      os << source << ":" << n.column << ": the constant " << (std::fabs(n.lo) > std::fabs(n.hi) ? n.lo : n.hi)
         << " is outside float range (magnitude at most " << kFloatMax << "), which the device computes in";
      throw Error(ErrorKind::Scene, os.str());
    }
}

}  // namespace beamcast
