#include "app/bench_peers.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "util/error.h"

extern char** environ;

namespace beamcast::app {

namespace fs = std::filesystem;

ChildRun run_child(const std::vector<std::string>& argv, const std::vector<std::pair<std::string, std::string>>& env,
                   const std::string& log_path, double limit_s) {
  ChildRun r;
  std::map<std::string, std::string> vars;
  for (char** e = environ; *e; ++e) {
    const char* eq = std::strchr(*e, '=');
    if (eq) vars[std::string(*e, static_cast<size_t>(eq - *e))] = eq + 1;
  }
  for (const auto& [k, v] : env) vars[k] = v;
  std::vector<std::string> env_text;
  for (const auto& [k, v] : vars) env_text.push_back(k + "=" + v);
  std::vector<char*> cargv, cenv;
  for (const auto& s : argv) cargv.push_back(const_cast<char*>(s.c_str()));
  cargv.push_back(nullptr);
  for (const auto& s : env_text) cenv.push_back(const_cast<char*>(s.c_str()));
  cenv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&at, 0);
  pid_t pid = 0;
  const auto t0 = std::chrono::steady_clock::now();
  int rc = posix_spawn(&pid, cargv[0], &fa, &at, cargv.data(), cenv.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  if (rc != 0) {
    r.error = argv[0] + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  int status = 0;
  struct rusage ru {};
  for (;;) {
    pid_t w = wait4(pid, &status, WNOHANG, &ru);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (limit_s > 0 && s > limit_s && !r.timed_out) {
      r.timed_out = true;
      kill(-pid, SIGKILL);  // the group spawned above: the child and whatever it started
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.peak_rss_mb = ru.ru_maxrss / 1024.0;  // Linux reports KiB
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  std::ifstream in(log_path);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

namespace {

const char* vm_name(Op op) {
  switch (op) {
    case Op::VarX: return "var-x";
    case Op::VarY: return "var-y";
    case Op::VarZ: return "var-z";
    case Op::Neg: return "neg";
    case Op::Add: return "add";
    case Op::Sub: return "sub";
    case Op::Mul: return "mul";
    case Op::Div: return "div";
    case Op::Sqrt: return "sqrt";
    case Op::Exp: return "exp";
    case Op::Log: return "ln";
    case Op::Sin: return "sin";
    case Op::Cos: return "cos";
    case Op::Tan: return "tan";
    case Op::Atan: return "atan";
    case Op::Abs: return "abs";
    case Op::Min: return "min";
    case Op::Max: return "max";
    default: return nullptr;
  }
}

std::optional<double> number_before(const std::string& log, const std::string& marker, const std::string& lead) {
  size_t m = log.rfind(marker);
  if (m == std::string::npos) return std::nullopt;
  size_t a = log.rfind(lead, m);
  if (a == std::string::npos) return std::nullopt;
  a += lead.size();
  char* end = nullptr;
  double v = std::strtod(log.c_str() + a, &end);
  if (end == log.c_str() + a || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s.substr(0, 12);
}

}  // namespace

std::string expr_to_vm(const Expr& e) {
  std::ostringstream os;
  os.precision(17);
  os << "# written by beamcast bench --suite models from the scene's surface\n";
  std::vector<std::string> id(e.nodes.size());
  int fresh = 0;
  auto line = [&](const std::string& rest) {
    std::string name = "t" + std::to_string(fresh++);
    os << name << " " << rest << "\n";
    return name;
  };
  for (size_t i = 0; i < e.nodes.size(); ++i) {
    const Node& n = e.nodes[i];
    if (n.op == Op::Const) {
      std::ostringstream v;
      v.precision(17);
      v << (n.lo == n.hi ? n.lo : 0.5 * (n.lo + n.hi));  // the nearest double to the folded constant
      id[i] = line("const " + v.str());
    } else if (n.op == Op::PowI) {
      // Repeated squaring, fidget having no power op; 1 / x^|n| for n < 0.
      long k = std::labs(static_cast<long>(n.n));
      std::string result, base = id[n.a];
      if (k == 0) result = line("const 1");
      while (k > 0) {
        if (k & 1) result = result.empty() ? base : line("mul " + result + " " + base);
        k >>= 1;
        if (k) base = line("square " + base);
      }
      id[i] = n.n < 0 ? line("div " + line("const 1") + " " + result) : result;  // fidget's text has no recip
    } else if (const char* name = vm_name(n.op)) {
      std::string args = n.a >= 0 ? " " + id[n.a] : "";
      if (n.b >= 0) args += " " + id[n.b];
      id[i] = line(std::string(name) + args);
    } else {
      throw Error(ErrorKind::Usage, std::string("no fidget op for '") + std::string(info(n.op).name) + "'");
    }
  }
  // The root last, as the format wants: a copy if an earlier line holds it.
  if (e.root >= 0 && id[e.root] != "t" + std::to_string(fresh - 1)) line("add " + id[e.root] + " " + line("const 0"));
  return os.str();
}

std::optional<double> fidget_ms_per_frame(const std::string& log) { return number_before(log, "ms/frame", " at "); }

std::optional<double> libfive_median_ms(const std::string& log) { return number_before(log, " ms", "median "); }

Peer find_fidget(const std::string& dir) {
  Peer p{"fidget", "", "", ""};
  if (dir.empty()) {
    p.absent = "no peers folder (--peers DIR or BEAMCAST_PEERS)";
    return p;
  }
  fs::path exe = fs::path(dir) / "fidget" / "target" / "release" / "fidget-cli";
  if (!fs::exists(exe)) {
    p.absent = "not built: no " + exe.string();
    return p;
  }
  p.exe = exe.string();
  p.commit = first_line(fs::path(dir) / "fidget" / ".commit");
  return p;
}

Peer find_libfive(const std::string& dir) {
  Peer p{"libfive", "", "", ""};
  if (dir.empty()) {
    p.absent = "no peers folder (--peers DIR or BEAMCAST_PEERS)";
    return p;
  }
  fs::path exe = fs::path(dir) / "lf_vm";
  if (!fs::exists(exe)) {
    p.absent = "not built: no " + exe.string() + " (bench/peers/build_lf_vm.sh, once libfive is built)";
    return p;
  }
  p.exe = exe.string();
  p.commit = first_line(fs::path(dir) / "libfive" / ".commit");
  return p;
}

}  // namespace beamcast::app
