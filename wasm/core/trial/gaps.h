// Gap summary of a Trial: what the page lists beside each marker after a read.
#pragma once
#include <vector>

#include "trial/trial.h"

namespace jointfit {

/// Missing samples per marker: for marker m, the number of frames f where !trial.visible(f, m)
/// (any non-finite coordinate). One pass over the trial, frame-major as it is stored.
std::vector<int> gapSummary(const Trial& trial);

}  // namespace jointfit
