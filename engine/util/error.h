// Typed errors thrown by the engine. Library code never prints or exits; the
// front ends (app/, viewer/) turn these into a message and an exit code.
#pragma once
#include <stdexcept>
#include <string>

namespace beamcast {

enum class ErrorKind {
  Usage = 2,     // bad command line
  Parse = 3,     // malformed formula
  Scene = 4,     // broken scene file
  Io = 5,        // file could not be read or written
  Vulkan = 6,    // no device, or a Vulkan call failed
  Compile = 7,   // generated GLSL did not compile (an engine bug)
  Internal = 8,  // anything else
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  int exit_code() const { return static_cast<int>(kind_); }

 private:
  ErrorKind kind_;
};

// A formula error: `column` is 1-based; message() holds the formula with a
// caret under the column.
class ParseError : public Error {
 public:
  ParseError(const std::string& formula, int column, const std::string& what);
  int column() const { return column_; }
  const std::string& reason() const { return reason_; }

 private:
  int column_;
  std::string reason_;
};

}  // namespace beamcast
