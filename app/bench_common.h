// What every benchmark records beside its numbers: device, driver, commit,
// whether the working tree had changes, date, host, and whether Mesa's shader
// cache was off (so first-compile costs are honest).
#pragma once
#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vk/context.h"

namespace beamcast::app {

std::string shell_line(const char* cmd);  // first line of a command's output, or "unknown"
double ms_since(std::chrono::steady_clock::time_point t0);
// `"device": ..., "driver": ..., ...` (JSON members, no braces).
std::string run_metadata_json(const vk::Context& ctx);
// Writes `text` to `path`, creating its folder, whole or not at all
// (util/atomic_file.h); throws Error(Io) naming the path.
void write_text_file(const std::string& path, const std::string& text);
// Several files (path, text), replaced together: none is if one fails.
void write_text_files(const std::vector<std::pair<std::string, std::string>>& files);
// Runs bench/charts.py (`script`) on a suite's JSON when Debian's matplotlib
// is there (else says why not and returns 0), with --results-md if given;
// throws Error(Io) if the script fails.
int draw_charts(const std::string& script, const std::string& json_path, const std::optional<std::string>& results_md);

// A comma-separated list's non-empty items.
std::vector<std::string> split(const std::string& s);
// A comma-separated list of image sizes, each in [1, kMaxImageSide]; a usage
// error naming `flag` otherwise, or when the list is empty.
std::vector<int> split_ints(const std::string& s, const char* flag);

// `beamcast bench --suite models` (app/bench_models.cpp).
int cmd_bench_models(int argc, char** argv);

}  // namespace beamcast::app
