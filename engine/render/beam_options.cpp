#include "render/beam_options.h"

#include <string>

#include "pass/gpu_types.h"
#include "util/error.h"

namespace beamcast {

// The table cannot see the shaders' constants (it sits below them), so the
// bounds it takes from them are checked here.
static_assert(knob_info(Knob::probe_side).hi == gpu::kMaxProbeSide, "probe_side's range must end at kMaxProbeSide");

namespace {
void check(Knob knob, double v) {
  const KnobInfo& k = knob_info(knob);
  const std::string problem = knob_problem(k, v);
  if (!problem.empty()) throw Error(ErrorKind::Usage, "beam option " + std::string(k.name) + ": " + problem);
}
}  // namespace

void validate(const BeamOptions& bo) {
#define BC_KNOB_CHECK_Beam(name) check(Knob::name, static_cast<double>(bo.name));
#define BC_KNOB_CHECK_Render(name)
#define BC_KNOB(name, owner, ...) BC_KNOB_CHECK_##owner(name)
#include "scene/knobs.def"
#undef BC_KNOB
#undef BC_KNOB_CHECK_Render
#undef BC_KNOB_CHECK_Beam
}

}  // namespace beamcast
