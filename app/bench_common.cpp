#include "app/bench_common.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace beamcast::app {

std::string shell_line(const char* cmd) {
  std::string out;
  if (FILE* p = popen(cmd, "r")) {
    char buf[256];
    if (fgets(buf, sizeof buf, p)) out = buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out.empty() ? "unknown" : out;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string run_metadata_json(const vk::Context& ctx) {
  auto q = [](const std::string& s) {
    std::string o = "\"";
    for (char c : s)
      if (c == '"' || c == '\\') o += std::string("\\") + c;
      else if (static_cast<unsigned char>(c) >= 0x20) o += c;
    return o + "\"";
  };
  bool dirty = shell_line("git status --porcelain --untracked-files=no 2>/dev/null | head -1") != "unknown";
  return "  \"device\": " + q(ctx.info().name) + ",\n  \"driver\": " + q(ctx.info().driver) +
         ",\n  \"commit\": " + q(shell_line("git rev-parse --short HEAD 2>/dev/null")) +
         ",\n  \"tree_dirty\": " + (dirty ? "true" : "false") +
         ",\n  \"date\": " + q(shell_line("date -u +%Y-%m-%dT%H:%M:%SZ")) + ",\n  \"host\": " +
         q(shell_line("uname -nm")) + ",\n  \"cpu\": " +
         q(shell_line("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'")) +
         ",\n  \"mesa_shader_cache_disabled\": " + (std::getenv("MESA_SHADER_CACHE_DISABLE") ? "true" : "false");
}

void write_text_file(const std::string& path, const std::string& text) { write_file_atomically(path, text); }

void write_text_files(const std::vector<std::pair<std::string, std::string>>& files) {
  OutputFiles set;
  for (const auto& [path, text] : files) set.stage(path, text);
  set.commit();
}

int draw_charts(const std::string& script, const std::string& json_path, const std::optional<std::string>& results_md) {
  std::fflush(stdout);  // before the script's own output
  if (!std::filesystem::exists(script)) {
    std::printf("charts skipped: %s not found (run from the repository root, or pass --charts)\n", script.c_str());
    return 0;
  }
  // Debian's matplotlib lives in the system Python; a pyenv or venv python3
  // earlier on PATH may lack it.
  const std::string py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (std::system((py + " -c 'import matplotlib' 2>/dev/null").c_str()) != 0) {
    std::printf("charts skipped: %s has no matplotlib (apt install python3-matplotlib)\n", py.c_str());
    return 0;
  }
  std::string cmd = py + " '" + script + "' '" + json_path + "'";
  if (results_md) cmd += " --results-md '" + *results_md + "'";
  if (std::system(cmd.c_str()) != 0) throw Error(ErrorKind::Io, "chart script failed: " + cmd);
  return 0;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<int> split_ints(const std::string& s, const char* flag) {
  std::vector<int> out;
  for (const std::string& item : split(s)) {
    char* end = nullptr;
    long v = std::strtol(item.c_str(), &end, 10);
    if (!end || *end || v <= 0 || v > kMaxImageSide)
      throw Error(ErrorKind::Usage, std::string(flag) + ": '" + item + "' is not a size in [1, " +
                                        std::to_string(kMaxImageSide) + "]");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw Error(ErrorKind::Usage, std::string(flag) + " needs at least one value");
  return out;
}

}  // namespace beamcast::app
