// Expr → GLSL, and shader assembly from fragments (see glsl.h).
#include "codegen/glsl.h"

#include <algorithm>
#include <optional>
#include <set>
#include <sstream>

#include "codegen/affine_emit.h"
#include "codegen/embedded.h"
#include "codegen/interval_emit.h"
#include "codegen/poly_emit.h"
#include "codegen/powers.h"
#include "util/error.h"

namespace beamcast {

namespace embedded {
std::string_view source(std::string_view path) {
  for (const File& f : files())
    if (path == f.path) return f.text;
  throw Error(ErrorKind::Internal, "shader source not embedded: " + std::string(path));
}
}  // namespace embedded

using codegen::float_lit;

namespace {

const char* lib_of(Evaluator w) {
  switch (w) {
    case Evaluator::Interval: return "lib/interval.glsl";
    case Evaluator::Point: return "lib/point.glsl";
    case Evaluator::Gradient: return "lib/gradient.glsl";
    case Evaluator::IntervalGradient: return "lib/interval_gradient.glsl";
    case Evaluator::PointBound: return "lib/interval.glsl";  // its `deferred` section
    case Evaluator::Affine: return "lib/affine.glsl";
    case Evaluator::Polynomial: return "lib/poly.glsl";
  }
  return "";
}

// The point (float) and gradient (vec4 dual number) evaluators' leaves.
std::string leaf_value(const Node& n, bool gradient) {
  const char* var = n.op == Op::VarX ? "x" : n.op == Op::VarY ? "y" : "z";
  if (!gradient) return std::string("p.") + var;
  return std::string("vec4(p.") + var + (n.op == Op::VarX ? ", 1.0, 0.0, 0.0)"
                                        : n.op == Op::VarY ? ", 0.0, 1.0, 0.0)"
                                                           : ", 0.0, 0.0, 1.0)");
}
std::string const_value(const Node& n, bool gradient) {
  std::string mid = float_lit(static_cast<float>(0.5 * (n.lo + n.hi)));
  return gradient ? "vec4(" + mid + ", 0.0, 0.0, 0.0)" : mid;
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
  if (w == Evaluator::Affine) return codegen::generate_affine_evaluator(e);
  if (w == Evaluator::Polynomial) return codegen::generate_polynomial_evaluator(e);
  if (w == Evaluator::Interval || w == Evaluator::IntervalGradient)
    return codegen::generate_interval_evaluator(e, w == Evaluator::IntervalGradient);
  if (w == Evaluator::PointBound) return codegen::generate_point_bound_evaluator(e);
  // The point and gradient evaluators: one library call per node.
  const bool gradient = w == Evaluator::Gradient;
  const char* T = gradient ? "vec4" : "float";
  const char* P = gradient ? "g_" : "p_";
  std::ostringstream os;
  std::string defs;
  os << T << (gradient ? " bc_f_gradient(vec3 p) {\n" : " bc_f_point(vec3 p) {\n");
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    os << "  " << T << " v" << i << " = ";
    switch (n.op) {
      case Op::Const: os << const_value(n, gradient); break;
      case Op::VarX:
      case Op::VarY:
      case Op::VarZ: os << leaf_value(n, gradient); break;
      // A loop-free helper, any n (codegen/powers.h).
      case Op::PowI:
        os << codegen::pow_call(gradient ? codegen::PowKind::Gradient : codegen::PowKind::Point, n.n,
                                "v" + std::to_string(n.a), defs);
        break;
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
  os << "  return v" << e.root << ";\n}\n";
  return "// Generated from: " + e.formula + "\n" + defs + os.str();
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
  check_float_constants(e);  // a constant past float range would be infinite on the device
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
  // The generated interval code may also negate and subtract
  // (engine/codegen/interval_emit.cpp).
  std::vector<std::string> iv_ops = ops;
  iv_ops.emplace_back("neg");
  iv_ops.emplace_back("sub");
  iv_ops.emplace_back("deferred");  // the generated evaluators' deferred-rounding ops
  bool ig = std::find(evaluators.begin(), evaluators.end(), Evaluator::IntervalGradient) != evaluators.end();
  if (ig) {
    for (const std::string& n : library_closure(std::string(embedded::source(lib_of(Evaluator::IntervalGradient))), ops))
      iv_ops.push_back(n);
  }
  os << library_sections(std::string(embedded::source(lib_of(Evaluator::Interval))), iv_ops);
  for (Evaluator w : evaluators)
    if (w != Evaluator::Interval && w != Evaluator::PointBound) {
      std::vector<std::string> w_ops = ops;
      if (w == Evaluator::Affine)
        for (std::string& n : codegen::affine_extra_sections(e)) w_ops.push_back(std::move(n));
      os << library_sections(std::string(embedded::source(lib_of(w))), w_ops);
    }
  // The point bound falls back to the interval evaluator, so follows it.
  auto at = [&](Evaluator w) { return std::find(evaluators.begin(), evaluators.end(), w) - evaluators.begin(); };
  if (at(Evaluator::PointBound) < static_cast<long>(evaluators.size()) && at(Evaluator::Interval) > at(Evaluator::PointBound))
    throw Error(ErrorKind::Internal, "the point-bound evaluator needs the interval evaluator listed before it");
  for (Evaluator w : evaluators) os << generate_evaluator(e, w);
  std::set<std::string> seen;
  os << expand_includes(embedded::source(pass), seen);
  return os.str();
}

}  // namespace beamcast
