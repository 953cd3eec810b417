// A small command-line reader: positional arguments and --flags with values.
#pragma once
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace beamcast::app {

class Args {
 public:
  // `flags`: options that take a value; `switches`: options that don't.
  Args(int argc, char** argv, int first, const std::set<std::string>& flags, const std::set<std::string>& switches);
  const std::vector<std::string>& positional() const { return positional_; }
  std::optional<std::string> get(const std::string& flag) const;
  bool has(const std::string& sw) const { return switches_.count(sw) > 0; }
  int get_int(const std::string& flag, int fallback) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> switches_;
};

}  // namespace beamcast::app
