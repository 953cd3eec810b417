// The bodies of the fuzz targets, shared by the libFuzzer binaries
// (fuzz_*.cpp, the fuzz build) and by the test that replays the seed corpora
// and the regression cases (tests/test_fuzz_regressions.cpp, every build).
// Each takes one input; a beamcast::Error is the expected answer to a bad
// input and is swallowed, anything else (another exception, a crash, a
// sanitizer report) is a bug.
#pragma once
#include <cstddef>
#include <string_view>

namespace beamcast::fuzz {

// A formula: parse it (with the parameters R and r), then evaluate it over a
// box and at a point on the CPU.
void formula(std::string_view text);
// A scene file's TOML text: parse_scene, then its formula as above. A
// surface.model is not read: a small tape stands in for every path.
void scene(std::string_view text);
// A .vm tape: read_tape, then its DAG evaluated as above, and its formula
// text parsed back, which must give the same DAG (anything else is a bug,
// thrown as std::logic_error).
void vm(std::string_view text);
// A command line, one argument per line; the first line is the command
// (render, eval, reference, or anything else for the bare flag reader).
// Parses it as that command would, without rendering or reading files.
void command_line(std::string_view text);

// The fuzzers skip inputs longer than this (and are run with -max_len of
// the same): the parser's stack depth grows with nesting, and under
// AddressSanitizer about 2600 unary minuses overflow the stack, a known limit
// whose fix is the parser's (issue 20, item 1). The replayed regression
// cases have no such cap.
inline constexpr size_t kMaxInput = 2048;

}  // namespace beamcast::fuzz
