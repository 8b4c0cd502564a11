// pbd/datasets/bop_eval_svg.h -- the plot of `pbd eval-localization --bop ... --svg FILE`:
// per landmark, the multi-view spread of the box centre (the paper) against ICP's,
// median and p90 of the position (mm) and, where scored, of the yaw (deg).
#pragma once

#include <string>

#include "pbd/datasets/bop_eval.h"

namespace pbd::datasets {

std::string spreadSvg(const BopEvalReport& report, const std::string& title);

}  // namespace pbd::datasets
