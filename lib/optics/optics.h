// lensmap optics — the whole optics core (GLM and the standard library only).
#pragma once

#include "optics/dispersion.h"
#include "optics/frame.h"
#include "optics/interface.h"
#include "optics/lens.h"
