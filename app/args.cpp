#include "app/args.h"

#include <cctype>
#include <cstdlib>

#include "util/error.h"

namespace beamcast::app {

Args::Args(int argc, char** argv, int first, const std::set<std::string>& flags,
           const std::set<std::string>& switches) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.'))) {
      std::string value;
      bool inline_value = false;
      if (auto eq = a.find('='); eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        inline_value = true;
      }
      if (switches.count(a)) {
        switches_.insert(a);
      } else if (flags.count(a)) {
        if (!inline_value) {
          if (i + 1 >= argc) throw Error(ErrorKind::Usage, "option " + a + " needs a value");
          value = argv[++i];
        }
        values_[a] = value;
      } else {
        throw Error(ErrorKind::Usage, "unknown option " + a);
      }
    } else {
      positional_.push_back(a);
    }
  }
}

std::optional<std::string> Args::get(const std::string& flag) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

int Args::get_int(const std::string& flag, int fallback) const {
  auto v = get(flag);
  if (!v) return fallback;
  char* end = nullptr;
  long n = std::strtol(v->c_str(), &end, 10);
  if (end == v->c_str() || *end != '\0' || n < -2147483647L || n > 2147483647L)
    throw Error(ErrorKind::Usage, "option " + flag + " expects an integer, got '" + *v + "'");
  return static_cast<int>(n);
}

}  // namespace beamcast::app
