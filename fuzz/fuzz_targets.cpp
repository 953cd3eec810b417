#include "fuzz/fuzz_targets.h"

#include <string>
#include <vector>

#include "app/args.h"
#include "cpu/evaluate.h"
#include "expr/expr.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast::fuzz {

namespace {

void evaluate(const std::string& f, const std::map<std::string, double>& params) {
  const Expr e = parse(f, params);
  (void)eval_interval(e, {-2.0, 2.0}, {-1.5, 0.5}, {0.25, 0.75});
  (void)eval_point(e, 0.3, -0.5, 0.7);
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
    const Scene s = parse_scene(std::string(text), "fuzz.toml");
    evaluate(s.formula, s.params);
  } catch (const Error&) {
  }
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
    if (cmd == "render") (void)app::parse_render_command_line(argc, argv.data(), no_file);
    else if (cmd == "eval") (void)app::parse_eval_command_line(argc, argv.data());
    else if (cmd == "reference") (void)app::parse_reference_command_line(argc, argv.data(), no_file);
    else (void)app::Args(argc, argv.data(), 2, {"-o", "--width", "--frames"}, {"--validate"});
  } catch (const Error&) {
  }
}

}  // namespace beamcast::fuzz
