#include "inconclusive.hpp"

namespace bearnav::detail {

double InconclusiveSlowdown::pace(bool inconclusive) {
  run_ = inconclusive ? run_ + 1 : 0;
  return streak_ > 0 && run_ >= streak_ ? speed_ : 1.0;
}

}  // namespace bearnav::detail
