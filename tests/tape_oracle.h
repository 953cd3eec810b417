// An independent reading of a .vm tape for the tests: each line evaluated
// in double as it is written, straight from the text (its own tokenizer,
// strtod for constants), with beamcast's point semantics (docs/spec.md §3:
// NaN where an op is undefined, and min/max of an undefined argument
// undefined). It shares nothing with engine/expr/vm.cpp.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace beamcast::test {

class TapeOracle {
 public:
  explicit TapeOracle(const std::string& text) {
    std::istringstream in(text);
    std::map<std::string, int> index;
    for (std::string line; std::getline(in, line);) {
      std::istringstream words(line);
      std::vector<std::string> w;
      for (std::string t; words >> t;) w.push_back(t);
      if (w.empty() || w[0][0] == '#') continue;
      Ins ins;
      ins.op = w[1];
      if (ins.op == "const") ins.value = std::strtod(w[2].c_str(), nullptr);
      else
        for (size_t i = 2; i < w.size(); ++i) ins.args.push_back(index.at(w[i]));
      index[w[0]] = static_cast<int>(tape_.size());
      tape_.push_back(ins);
    }
  }

  size_t size() const { return tape_.size(); }

  double operator()(double x, double y, double z) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> v(tape_.size());
    for (size_t i = 0; i < tape_.size(); ++i) {
      const Ins& t = tape_[i];
      const double a = t.args.size() > 0 ? v[t.args[0]] : 0.0, b = t.args.size() > 1 ? v[t.args[1]] : 0.0;
      const std::string& op = t.op;
      double r = nan;
      if (op == "var-x") r = x;
      else if (op == "var-y") r = y;
      else if (op == "var-z") r = z;
      else if (op == "const") r = t.value;
      else if (op == "add") r = a + b;
      else if (op == "sub") r = a - b;
      else if (op == "mul") r = a * b;
      else if (op == "div") r = b == 0.0 ? nan : a / b;
      else if (op == "recip") r = a == 0.0 ? nan : 1.0 / a;
      else if (op == "min") r = std::isnan(a) || std::isnan(b) ? nan : (a < b ? a : b);
      else if (op == "max") r = std::isnan(a) || std::isnan(b) ? nan : (a > b ? a : b);
      else if (op == "neg") r = -a;
      else if (op == "square") r = a * a;
      else if (op == "sqrt") r = a >= 0.0 ? std::sqrt(a) : nan;
      else if (op == "abs") r = std::fabs(a);
      else if (op == "exp") r = std::exp(a);
      else if (op == "ln") r = a > 0.0 ? std::log(a) : nan;
      else if (op == "sin") r = std::sin(a);
      else if (op == "cos") r = std::cos(a);
      else if (op == "tan") r = std::tan(a);
      else if (op == "atan") r = std::atan(a);
      v[i] = r;
    }
    return v.back();
  }

 private:
  struct Ins {
    std::string op;
    std::vector<int> args;
    double value = 0.0;
  };
  std::vector<Ins> tape_;
};

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The models of the repository's models/ folder.
inline std::vector<std::filesystem::path> repository_models() {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(BC_SOURCE_DIR) / "models"))
    if (e.path().extension() == ".vm") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace beamcast::test
