#include "fuzz/fuzz_targets.h"

#include <stdexcept>
#include <string>
#include <vector>

#include "app/args.h"
#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "expr/vm.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast::fuzz {

namespace {

void evaluate(const Expr& e) {
  (void)eval_interval(e, {-2.0, 2.0}, {-1.5, 0.5}, {0.25, 0.75});
  (void)eval_point(e, 0.3, -0.5, 0.7);
}

void evaluate(const std::string& f, const std::map<std::string, double>& params) { evaluate(parse(f, params)); }

// A model file is never read: the fuzzer could name /dev/zero. This tape
// (a sphere cut by a plane) stands in for every path.
std::string stand_in_tape(const std::string&) {
  return "# stand-in\n_0 var-x\n_1 var-y\n_2 var-z\n_3 square _0\n_4 square _1\n_5 square _2\n"
         "_6 add _3 _4\n_7 add _6 _5\n_8 const 1\n_9 sub _7 _8\n_a max _9 _2\n";
}

bool same_dag(const Expr& a, const Expr& b) {
  if (a.root != b.root || a.nodes.size() != b.nodes.size()) return false;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const Node &p = a.nodes[i], &q = b.nodes[i];
    if (p.op != q.op || p.a != q.a || p.b != q.b || p.n != q.n || !(p.lo == q.lo) || !(p.hi == q.hi)) return false;
  }
  return true;
}

}  // namespace

void formula(std::string_view text) {
  try {
    evaluate(std::string(text), {{"R", 1.0}, {"r", 0.4}});
  } catch (const Error&) {
  }
}

void scene(std::string_view text) {
  try {
    const Scene s = parse_scene(std::string(text), "fuzz.toml", stand_in_tape);
    evaluate(s.formula, s.params);
  } catch (const Error&) {
  }
}

void vm(std::string_view text) {
  Tape t;
  try {
    t = read_tape(std::string(text), "fuzz.vm");
    evaluate(t.expr);
  } catch (const Error&) {
    return;
  }
  const std::string f = t.formula();
  if (f.size() > kMaxFormulaLength) return;
  Expr back;
  try {
    back = parse(f);
  } catch (const Error& e) {
    throw std::logic_error(std::string("a tape read but its formula text did not parse: ") + e.what());
  }
  if (!same_dag(back, t.expr)) throw std::logic_error("a tape's formula text parsed to another DAG");
}

void command_line(std::string_view text) {
  std::vector<std::string> words{"beamcast"};
  for (size_t start = 0; start <= text.size() && words.size() < 64;) {
    size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    words.emplace_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const int argc = static_cast<int>(words.size());
  // A scene file named on the command line is not read: the fuzzer could
  // name /dev/zero. The default scene stands in, under that name.
  auto no_file = [](const std::string& path) {
    Scene s = default_scene();
    s.source = path;
    return s;
  };
  try {
    const std::string& cmd = words[1];
    if (cmd == "render") (void)app::parse_render_command_line(argc, argv.data(), no_file, stand_in_tape);
    else if (cmd == "eval") (void)app::parse_eval_command_line(argc, argv.data());
    else if (cmd == "reference")
      (void)app::parse_reference_command_line(argc, argv.data(), no_file, stand_in_tape);
    else (void)app::Args(argc, argv.data(), 2, {"-o", "--width", "--frames"}, {"--validate"});
  } catch (const Error&) {
  }
}

}  // namespace beamcast::fuzz
