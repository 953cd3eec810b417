// `beamcast`: the command line. Commands live in app/commands.cpp; this file
// only turns typed errors into a message and an exit code.
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include "app/cmd_metrics.h"
#include "app/commands.h"
#include "util/error.h"

using namespace beamcast;

// The knob flags come from the table (scene/knobs.def), so the usage lists them all.
static const std::string kUsage =
    "usage:\n"
    "  beamcast render [SCENE] [-o out.png] [--exr out.exr] [--stats out.json]\n"
    "                  [--width N] [--height N] [--bpp 1|4] [--method beam|ray|sample|analytic] [--expr F|--model M.vm]\n"
    "                  " + app::knob_flags_usage() + "\n"
    "                  [--widen fast|exact] [--form affine|mean-value] [--device NAME|INDEX] [--validate]\n"
    "                  (render --help: the knobs)\n"
    "  beamcast render SCENE|FOLDER ... [--out-dir DIR] [--exr-dir DIR] [--stats-dir DIR] [render's flags]\n"
    "                  a batch in one process, outputs named from the scenes\n"
    "  beamcast eval --expr F|--model M.vm --box x0,x1,y0,y1,z0,z1 [--cpu] [--device D] [--validate]\n"
    "  beamcast devices\n"
    "  beamcast bench [--suite methods|tiles] [--frames N] [--width N] [--scenes DIR] [--out DIR]\n"
    "  beamcast bench --suite quick|gallery|full|stress|tiny [--only a,b] [--sizes 256,512] [--bpp 1,4]\n"
    "                 [--frames N] [--defaults-only] [--out DIR] [--results-md FILE] [--no-charts]\n"
    "                 [--save-images DIR] [--no-cache]   speed against accuracy, with charts\n"
    "  beamcast bench --suite models [--peers DIR] [--sizes 512,1024] [--rounds N] [--frames N] [--threads N]\n"
    "                 [--time-limit S] [--skip a,b|none] [--only a,b] [--list] [--out DIR] [--results-md FILE]\n"
    "                 the models of scenes/models beside fidget and libfive, with a chart\n"
    "  beamcast bench --suite edit [--sizes 32,64] [--only a,b] [--save-images DIR] [--no-compile]\n"
    "                 a viewer edit: time to the first CPU preview against the compile\n"
    "  beamcast bench-eval [--boxes N] [--repeat N] [--out FILE]   interval evaluations/s\n"
    "  beamcast reference [SCENE] [-o out.exr] [--rays N] [--bpp 1|4] [--no-cache] [--width N] [--height N]\n"
    "                     [--expr F|--model M.vm] [--threads N]   the CPU reference (A, Z, N), cached; --threads 0..256 (0: all cores)\n"
    "  beamcast compare IMAGE.exr REFERENCE.exr [--json out.json] [--csv out.csv] [--temporal IMAGE2.exr] [--bpp 1|4]\n";

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help")) {
    std::fputs(kUsage.c_str(), argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  std::string cmd = argv[1];
  // `COMMAND --help`: the usage (render's own lists its knobs).
  if (cmd != "render")
    for (int i = 2; i < argc; ++i)
      if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help")) {
        std::fputs(kUsage.c_str(), stdout);
        return 0;
      }
  try {
    if (cmd == "render") return app::cmd_render(argc, argv);
    if (cmd == "eval") return app::cmd_eval(argc, argv);
    if (cmd == "devices") return app::cmd_devices(argc, argv);
    if (cmd == "bench-eval") return app::cmd_bench_eval(argc, argv);
    if (cmd == "bench") return app::cmd_bench(argc, argv);
    if (cmd == "reference") return app::cmd_reference(argc, argv);
    if (cmd == "compare") return app::cmd_compare(argc, argv);
    throw Error(ErrorKind::Usage, "unknown command '" + cmd + "'\n" + kUsage);
  } catch (const ParseError& e) {
    std::cerr << "beamcast: formula error: " << e.what() << "\n";
    return e.exit_code();
  } catch (const Error& e) {
    std::cerr << "beamcast: " << e.what() << "\n";
    return e.exit_code();
  } catch (const std::exception& e) {
    std::cerr << "beamcast: internal error: " << e.what() << "\n";
    return static_cast<int>(ErrorKind::Internal);
  }
}
