// lensmap optics — the single-lens models in one include: dispersion, the interfaces, a lens
// and its models in the lens frame, the frame to world space (GLM and the standard library
// only). The astigmatic and quadric surfaces, the batched traces and the stability sweep have
// their own headers (astigmatic.h, quadric.h, batch.h, stability.h).
#pragma once

#include "optics/dispersion.h"
#include "optics/frame.h"
#include "optics/interface.h"
#include "optics/lens.h"
