#include "render/beam_options.h"

#include <string>

#include "util/error.h"

namespace beamcast {

void validate(const BeamOptions& bo) {
  if (bo.tile == 0 || (bo.tile & (bo.tile - 1)) != 0 || bo.tile > 1024)
    throw Error(ErrorKind::Usage, "beam tile size must be a power of two from 1 to 1024, got " + std::to_string(bo.tile));
  if (!(bo.precision > 0.0f) || !(bo.window >= 0.0f) || !(bo.coarse_precision > 0.0f))
    throw Error(ErrorKind::Usage, "beam precision and coarse precision must be > 0 and window >= 0");
}

}  // namespace beamcast
