// pbd/core/format.h -- the one number formatter of the reports and messages.
#pragma once

#include <string>

namespace pbd {

// `value` in fixed notation with `digits` digits after the point ("0.125" for
// fixed(0.1249, 3)), rounded as printf's "%.*f" rounds.
std::string fixed(double value, int digits);

}  // namespace pbd
