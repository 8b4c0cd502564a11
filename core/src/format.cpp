#include "pbd/core/format.h"

#include <ios>
#include <sstream>

namespace pbd {

std::string fixed(double value, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed, std::ios::floatfield);
  out.precision(digits);
  out << value;
  return out.str();
}

}  // namespace pbd
