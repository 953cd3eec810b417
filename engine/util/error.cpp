#include "util/error.h"

namespace beamcast {

static std::string caret_message(const std::string& formula, int column, const std::string& what) {
  std::string m = what + " at column " + std::to_string(column) + "\n  " + formula + "\n  ";
  m.append(static_cast<size_t>(column > 0 ? column - 1 : 0), ' ');
  m += '^';
  return m;
}

ParseError::ParseError(const std::string& formula, int column, const std::string& what)
    : Error(ErrorKind::Parse, caret_message(formula, column, what)), column_(column), reason_(what) {}

}  // namespace beamcast
