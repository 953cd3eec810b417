// Expr → GLSL, and shader assembly from fragments (see glsl.h).
#include "codegen/glsl.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <algorithm>
#include <set>
#include <sstream>

#include "codegen/embedded.h"
#include "util/error.h"

namespace beamcast {

namespace embedded {
std::string_view source(std::string_view path) {
  for (const File& f : files())
    if (path == f.path) return f.text;
  throw Error(ErrorKind::Internal, "shader source not embedded: " + std::string(path));
}
}  // namespace embedded

namespace {

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
// A float literal that is exact: GLSL has no hex floats, so spell the bits (not a constant expression, so never in a const initialiser).
std::string float_lit(float f) {
  std::ostringstream os;
  os << "uintBitsToFloat(0x" << std::hex << bits(f) << "u)";
  return os.str();
}
// The largest float <= v and the smallest float >= v.
float float_down(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) > v) f = std::nextafter(f, -INFINITY);
  return f;
}
float float_up(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, INFINITY);
  return f;
}

const char* type_of(Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "vec2";
    case Evaluator::Point: return "float";
    case Evaluator::Gradient: return "vec4";
    case Evaluator::IntervalGradient: return "IG";
  }
  return "";
}
const char* prefix_of(Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "i_";
    case Evaluator::Point: return "p_";
    case Evaluator::Gradient: return "g_";
    case Evaluator::IntervalGradient: return "ig_";
  }
  return "";
}
const char* lib_of(Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "lib/interval.glsl";
    case Evaluator::Point: return "lib/point.glsl";
    case Evaluator::Gradient: return "lib/gradient.glsl";
    case Evaluator::IntervalGradient: return "lib/interval_gradient.glsl";
  }
  return "";
}

std::string leaf_value(const Node& n, Evaluator w) {
  const char* var = n.op == Op::VarX ? "x" : n.op == Op::VarY ? "y" : "z";
  switch (w) {
    case Evaluator::Interval: return n.op == Op::VarX ? "X" : n.op == Op::VarY ? "Y" : "Z";
    case Evaluator::Point: return std::string("p.") + var;
    case Evaluator::Gradient:
      return std::string("vec4(p.") + var + (n.op == Op::VarX ? ", 1.0, 0.0, 0.0)"
                                            : n.op == Op::VarY ? ", 0.0, 1.0, 0.0)"
                                                               : ", 0.0, 0.0, 1.0)");
    case Evaluator::IntervalGradient:
      return n.op == Op::VarX ? "IG(X, vec2(1.0), vec2(0.0), vec2(0.0))"
             : n.op == Op::VarY ? "IG(Y, vec2(0.0), vec2(1.0), vec2(0.0))"
                                : "IG(Z, vec2(0.0), vec2(0.0), vec2(1.0))";
  }
  return "";
}

std::string const_value(const Node& n, Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "vec2(" + float_lit(float_down(n.lo)) + ", " + float_lit(float_up(n.hi)) + ")";
    case Evaluator::Point: return float_lit(static_cast<float>(0.5 * (n.lo + n.hi)));
    case Evaluator::Gradient: return "vec4(" + float_lit(static_cast<float>(0.5 * (n.lo + n.hi))) + ", 0.0, 0.0, 0.0)";
    case Evaluator::IntervalGradient:
      return "IG(" + const_value(n, Evaluator::Interval) + ", vec2(0.0), vec2(0.0), vec2(0.0))";
  }
  return "";
}

// Replaces each line `#include "PATH"` with the embedded shaders/PATH (once).
std::string expand_includes(std::string_view text, std::set<std::string>& seen) {
  std::string out;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("#include \"", 0) == 0) {
      std::string path = line.substr(10, line.find('"', 10) - 10);
      if (seen.insert(path).second) out += expand_includes(embedded::source(path), seen);
      continue;
    }
    out += line + "\n";
  }
  return out;
}

}  // namespace

std::string generate_evaluator(const Expr& e, Evaluator w) {
  std::ostringstream os;
  const char* T = type_of(w);
  const char* P = prefix_of(w);
  const char* fn = w == Evaluator::Interval           ? "bc_f_interval(vec2 X, vec2 Y, vec2 Z)"
                   : w == Evaluator::IntervalGradient ? "bc_f_interval_gradient(vec2 X, vec2 Y, vec2 Z)"
                   : w == Evaluator::Point            ? "bc_f_point(vec3 p)"
                                                      : "bc_f_gradient(vec3 p)";
  const bool interval = w == Evaluator::Interval || w == Evaluator::IntervalGradient;
  os << "// Generated from: " << e.formula << "\n" << T << " " << fn << " {\n";
  if (interval) os << "  bc_empty = false;\n";
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    os << "  " << T << " v" << i << " = ";
    switch (n.op) {
      case Op::Const: os << const_value(n, w); break;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: os << leaf_value(n, w); break;
      case Op::PowI: os << P << "powi(v" << n.a << ", " << n.n << ")"; break;
      case Op::Neg:
      case Op::Sqrt:
      case Op::Exp:
      case Op::Log:
      case Op::Sin:
      case Op::Cos:
      case Op::Tan:
      case Op::Atan:
      case Op::Abs: os << P << info(n.op).name << "(v" << n.a << ")"; break;
      case Op::Add:
      case Op::Sub:
      case Op::Mul:
      case Op::Div:
      case Op::Pow:
      case Op::Min:
      case Op::Max: os << P << info(n.op).name << "(v" << n.a << ", v" << n.b << ")"; break;
    }
    os << ";\n";
  }
  if (w == Evaluator::Interval)
    os << "  return bc_empty ? IV_EMPTY : v" << e.root << ";\n}\n";
  else if (w == Evaluator::IntervalGradient)  // the caller reads bc_empty
    os << "  return v" << e.root << ";\n}\n";
  else
    os << "  return v" << e.root << ";\n}\n";
  return os.str();
}

namespace {
struct Section {
  std::string name, text;
  std::vector<std::string> needs;
};
// Splits a library into sections: "//@section NAME [needs A B]".
std::vector<Section> split_sections(const std::string& lib) {
  std::vector<Section> sections;
  std::istringstream in(lib);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("//@section ", 0) == 0) {
      std::istringstream hs(line.substr(11));
      Section s;
      hs >> s.name;
      std::string word;
      if (hs >> word && word == "needs")
        while (hs >> word) s.needs.push_back(word);
      sections.push_back(std::move(s));
    } else if (!sections.empty()) {
      sections.back().text += line + "\n";
    }
  }
  return sections;
}
std::set<std::string> closure(const std::vector<Section>& sections, const std::vector<std::string>& ops) {
  std::set<std::string> want(ops.begin(), ops.end());
  want.insert("common");
  for (bool grew = true; grew;) {
    grew = false;
    for (const Section& s : sections)
      if (want.count(s.name))
        for (const std::string& n : s.needs) grew |= want.insert(n).second;
  }
  return want;
}
}  // namespace

std::vector<std::string> library_closure(const std::string& lib, const std::vector<std::string>& ops) {
  std::set<std::string> want = closure(split_sections(lib), ops);
  return {want.begin(), want.end()};
}

std::string library_sections(const std::string& lib, const std::vector<std::string>& ops) {
  std::vector<Section> sections = split_sections(lib);
  std::set<std::string> want = closure(sections, ops);
  std::string out;
  for (const Section& s : sections)
    if (want.count(s.name)) out += s.text;
  return out;
}

std::string assemble_shader(const Expr& e, const std::string& pass, const std::vector<Evaluator>& evaluators,
                            const ShaderOptions& opts) {
  std::vector<std::string> ops;
  for (Op op : e.ops_used()) ops.emplace_back(info(op).name);
  // Every pass builds world boxes with interval add and mul.
  ops.emplace_back("add");
  ops.emplace_back("mul");
  std::ostringstream os;
  os << "#version 450\n";
  os << "#define BC_WIDEN_EXACT " << (opts.widen_exact ? 1 : 0) << "\n";
  for (const auto& [k, v] : opts.defines) os << "#define " << k << " " << v << "\n";
  os << embedded::source("common/types.h") << "\n";
  // The interval library is always present: passes use its helpers, and the
  // interval-gradient library (and the mean-value form) is built on it.
  std::vector<std::string> iv_ops = ops;
  bool ig = std::find(evaluators.begin(), evaluators.end(), Evaluator::IntervalGradient) != evaluators.end();
  if (ig) {
    for (const std::string& n : library_closure(std::string(embedded::source(lib_of(Evaluator::IntervalGradient))), ops))
      iv_ops.push_back(n);
    iv_ops.emplace_back("sub");  // the mean-value form's B - m
  }
  os << library_sections(std::string(embedded::source(lib_of(Evaluator::Interval))), iv_ops);
  for (Evaluator w : evaluators)
    if (w != Evaluator::Interval) os << library_sections(std::string(embedded::source(lib_of(w))), ops);
  for (Evaluator w : evaluators) os << generate_evaluator(e, w);
  std::set<std::string> seen;
  os << expand_includes(embedded::source(pass), seen);
  return os.str();
}

}  // namespace beamcast
