// A scene: what one picture needs and nothing more (docs/spec.md §2 "Scene file"):
// the function and its box, the camera, the image, a few shading colours and
// the method's knobs. Every key but the surface (surface.f, surface.model or
// both) has a default.
#pragma once
#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "expr/vm.h"
#include "scene/knobs.h"

namespace beamcast {

enum class Projection { Perspective, Orthographic };

struct Camera {
  std::array<double, 3> eye{0.0, -3.0, 2.0};
  std::array<double, 3> target{0.0, 0.0, 0.0};
  std::array<double, 3> up{0.0, 0.0, 1.0};
  Projection projection = Projection::Perspective;
  double fovy_deg = 40.0;  // perspective: vertical field of view
  double height = 3.0;     // orthographic: world height of the view
  double near = 0.0;       // rays start at view depth w >= near
};

struct ImageSpec {
  int width = 512;
  int height = 512;
  int beams_per_pixel = 1;  // 1 or 4
};

struct Shading {
  std::array<double, 3> color{0.85, 0.55, 0.3};
  std::array<double, 3> background{0.08, 0.08, 0.1};
  std::array<double, 3> light{1.0, 1.0, 2.0};  // direction towards the light
};

// [render]: the method and its quality knobs, one optional field per row of
// scene/knobs.def (samples, depth_tol, budget, tile, precision, ...), read
// from the key of its row. A knob left unset takes the renderer's default
// (the table's), so defaults live in one place; render_options(const Scene&)
// in render/renderer.h turns this into the renderer's options.
// Command-line flags (`--samples`, ...) override these keys.
struct RenderSettings {
  Method method = Method::Beam;
#define BC_KNOB(name, owner, type, ...) std::optional<KnobSetting<type>> name;
#include "scene/knobs.def"
#undef BC_KNOB
};

struct Scene {
  // The surface as parse() reads it: surface.f, or with a model the tape's
  // formula text (expr/vm.h) followed by `model=ROOT;` and surface.f.
  std::string formula;
  std::string model;          // surface.model: the tape's path (resolved); empty: a formula
  std::string model_formula;  // with a model: surface.f as written, over `model` (empty: the model alone)
  std::array<double, 6> bounds{-2, 2, -2, 2, -2, 2};  // xmin xmax ymin ymax zmin zmax
  std::map<std::string, double> params;              // [params]: named constants
  Camera camera;
  ImageSpec image;
  Shading shading;
  RenderSettings render;
  std::string source = "<built-in>";  // file name, for messages
};

// Largest image side accepted: 16384 keeps every per-pixel buffer well inside
// the 4 GiB a Vulkan storage buffer range may address on common devices.
inline constexpr int kMaxImageSide = 16384;

// Reads the text of a model's tape file (read_tape_file, expr/vm.h; tests
// and the fuzzers stand in for it).
using TapeReader = std::function<std::string(const std::string& path)>;

// Parses a scene from TOML text; `source` names it in errors. Throws
// beamcast::Error(ErrorKind::Scene) naming the file, the key and the problem
// for: TOML syntax errors (with line and column), unknown tables or keys,
// wrong types, wrong array lengths, invalid values (empty bounds, fovy outside
// (0, 180), non-positive sizes, sizes above kMaxImageSide, beams_per_pixel not
// 1 or 4, eye == target, up parallel to the view direction, unknown projection,
// unknown method, quality knobs out of range: knob_problem, numbers past
// what the device's floats hold); a formula error in surface.f is a
// ParseError naming the file and the key (check_formula). surface.model is
// a path relative to the folder of `source`, read with `read_tape`
// (set_model).
Scene parse_scene(const std::string& toml_text, const std::string& source,
                  const TapeReader& read_tape = read_tape_file);

// Makes the scene's surface the model at `path` (docs/spec.md §2 "Models as
// tapes"), alone or under `formula` (a formula over the model's value,
// named `model`, with the scene's params). `where` ("scene.toml:
// surface.model: " or "--model: ") starts every message. Reads the tape with
// `read` (ErrorKind::Io as it throws); a bad tape, a formula that does not
// use `model`, a parameter named `model`, or a model whose formula text
// would pass kMaxFormulaLength is ErrorKind::Scene; a formula error in
// `formula` is a ParseError naming the file and surface.f.
void set_model(Scene& s, const std::string& path, const std::string& formula, const std::string& where,
               const TapeReader& read = read_tape_file);

// The largest magnitude of a position, size or colour of a scene (bounds,
// camera, shading; docs/spec.md §7): float's range with room for the ray
// setup's differences and quotients.
inline constexpr double kMaxSceneMagnitude = 1e30;

// Parses the scene's formula with its parameters and checks its constants
// against float range; a ParseError names the file and `key` (surface.f,
// or the flag that gave the formula) before the column. parse_scene calls
// it for surface.f.
void check_formula(const Scene& s, const std::string& key);

// The smallest magnitude a formula must reach over the scene box: the
// device's interval arithmetic widens every bound by float's smallest normal
// number (2^-126), so a formula whose values all lie below 2^-96 is lost
// in that widening, and the whole box would look like surface.
inline constexpr double kMinFormulaScale = 0x1p-96;

// Warnings about a scene that renders but not as meant (docs/spec.md §7):
// a formula too small in magnitude over the bounds for float (the largest
// magnitude of its double enclosure over a split of the box is below
// kMinFormulaScale). Throws the formula's ParseError as parse() does.
std::vector<std::string> formula_warnings(const Scene& s);

// Reads and parses a scene file (ErrorKind::Io if it cannot be read).
Scene load_scene(const std::string& path);

// The built-in default scene: a torus (R = 1, r = 0.4, axis z).
Scene default_scene();

// Re-checks the invariants parse_scene enforces (after command-line overrides
// such as --width). Throws ErrorKind::Scene or Usage.
void validate_scene(const Scene& s);

}  // namespace beamcast
