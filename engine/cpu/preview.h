// A quick image of a formula on the CPU, for the viewer's first frames after
// an edit while the new surface's pipelines compile (viewer/surface_editor.h).
// Image-space subdivision as in fidget's renderer: a region of the image
// (tiles of kPreviewTile², then quadrants, down to pixels) is a frustum of
// rays (cpu/frustum.h); its depth range is split into pieces, and a piece
// whose interval enclosure of F (cpu/preview_tape.h) excludes 0 is dropped.
// A region keeps the pieces that may hold surface and hands them to its
// quadrants, with its tape pruned on their hull. A pixel with any piece left
// is covered.
//
// Coverage is conservative: every pixel a ray of the CPU reference hits is
// covered (the enclosures are sound, a piece test that runs out of budget
// keeps the rest, and pruning never removes surface), so the preview can
// show a little more surface than there is, never less. Depth is approximate
// (the centre ray's first short piece that keeps 0; a pixel whose centre ray
// finds none is shown half covered), the normal is F's gradient there in double, and the
// shading is the device's (shaders/common/ray_common.glsl shade()).
#pragma once
#include <atomic>

#include "cpu/preview_tape.h"
#include "image/image_io.h"
#include "scene/scene.h"

namespace beamcast {

inline constexpr int kPreviewTile = 16;

struct PreviewOptions {
  // Checked in every region: when set, render_preview stops and returns false
  // (the viewer sets it when the compiled renderer arrives or a new edit does).
  const std::atomic<bool>* cancel = nullptr;
  // Pieces one frustum test may split before it keeps the rest (sound: a kept
  // piece only costs its pixels' time).
  long piece_budget = 48;
  bool prune = true;  // per-region pruning of min/max (cpu/preview_tape.h)
};

struct PreviewStats {
  long interval_evals = 0;  // enclosures of F computed
  long ops = 0;             // instructions they ran (after pruning)
  long covered = 0;         // pixels covered
};

// The cost model of render_preview on one core, for choosing a size: the
// predicted milliseconds per pixel of `tape` (about twenty enclosures a
// pixel, each instruction weighted by its rule's cost: a library function
// several times an addition). Pruning makes CSG models cheaper than this.
double preview_ms_per_pixel(const PreviewTape& tape);

// The size of preview number `level` (0: the first) of a w x h view: the
// first at the pixel count predicted to take `budget_ms` (at least 64),
// each next one twice the side, none above w x h; w x h's aspect.
void preview_size(double ms_per_pixel, double budget_ms, int w, int h, int level, int& pw, int& ph);

// Renders `scene`'s view at scene.image's size (beams_per_pixel ignored)
// with e's surface: A (0, or 1 or 0.5 where covered), Z (view distance, +inf where A = 0), N and
// the shaded, composited colour. `tape` is make_preview_tape(e) (built once
// per surface). Returns false, leaving `out` partly written, if cancelled.
bool render_preview(const Expr& e, const PreviewTape& tape, const Scene& scene, Frame& out,
                    const PreviewOptions& opts = {}, PreviewStats* stats = nullptr);

}  // namespace beamcast
