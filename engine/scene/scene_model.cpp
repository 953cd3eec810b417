// A scene's model (docs/spec.md §2 "Models as tapes"): the .vm tape read
// into formula text, so that everything that takes a scene's formula
// (renderer, CPU reference, caches, viewer) takes the model unchanged. The
// tape's instructions become definitions under a prefix that no other name
// of the formula starts with; surface.f, if given, follows with the root
// named `model`.
#include <cctype>
#include <string>
#include <vector>

#include "expr/expr.h"
#include "expr/vm.h"
#include "scene/scene.h"
#include "util/error.h"

namespace beamcast {
namespace {

bool ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// The names written in a formula (identifiers; a number's exponent is skipped).
std::vector<std::string> names_in(const std::string& f) {
  std::vector<std::string> out;
  for (size_t p = 0; p < f.size();) {
    if (ident_start(f[p])) {
      size_t q = p;
      while (q < f.size() && ident_char(f[q])) ++q;
      out.push_back(f.substr(p, q - p));
      p = q;
    } else if (std::isdigit(static_cast<unsigned char>(f[p])) || f[p] == '.') {
      while (p < f.size() && (ident_char(f[p]) || f[p] == '.')) ++p;
    } else {
      ++p;
    }
  }
  return out;
}

// "_", "__", ...: the first that starts no name of `names` followed by a
// base-36 digit, so that no generated name (vm.h) is one of them.
std::string free_prefix(const std::vector<std::string>& names) {
  std::string prefix = "_";
  for (;;) {
    bool taken = false;
    for (const std::string& n : names) {
      if (n.size() <= prefix.size() || n.compare(0, prefix.size(), prefix) != 0) continue;
      const char c = n[prefix.size()];
      if ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z')) taken = true;
    }
    if (!taken) return prefix;
    prefix += '_';
  }
}

}  // namespace

void set_model(Scene& s, const std::string& path, const std::string& formula, const std::string& where,
               const TapeReader& read) {
  auto rethrow = [&](const Error& e) -> void { throw Error(e.kind(), where + e.what()); };
  if (s.params.count("model"))
    throw Error(ErrorKind::Scene, s.source + ": params.model: \"model\" names the value of surface.model in surface.f");
  std::vector<std::string> names = names_in(formula);
  if (!formula.empty()) {
    bool uses_model = false;
    for (const std::string& n : names) uses_model = uses_model || n == "model";
    if (!uses_model)
      throw Error(ErrorKind::Scene, s.source +
                                        ": surface.f: does not use `model`; with surface.model, surface.f is a "
                                        "formula over the model's value, `model` (leave surface.f out for the "
                                        "model alone)");
  }
  for (const auto& [name, value] : s.params) names.push_back(name);

  Tape t;
  try {
    t = read_tape(read(path), path, free_prefix(names));
    check_tape_float_constants(t.expr, path);
  } catch (const Error& e) {
    rethrow(e);
  }

  std::string combined = t.formula();
  if (!formula.empty()) {
    // The user's formula on its own first, so that its errors point into it.
    try {
      check_float_constants(parse(formula, s.params, {{"model", &t.expr, "the value of surface.model"}}));
    } catch (const ParseError& e) {
      throw ParseError(shown_formula(formula), e.column(), s.source + ": surface.f: " + e.reason());
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::Parse) throw;
      throw Error(ErrorKind::Parse, s.source + ": surface.f: " + e.what());
    }
    combined = t.definitions + "model=" + t.root + ";" + formula;
  }
  if (combined.size() > kMaxFormulaLength)
    throw Error(ErrorKind::Scene, where + path + ": the model (" + std::to_string(t.instructions) +
                                      " instructions) is too large: read as a formula it is " +
                                      std::to_string(combined.size()) + " bytes, more than the " +
                                      std::to_string(kMaxFormulaLength) + " a formula may be");
  s.formula = std::move(combined);
  s.model = path;
  s.model_formula = formula;
}

}  // namespace beamcast
