#include "spoutdem/grid/field.hpp"

#include <algorithm>

namespace spoutdem::grid {

Field::Field(std::array<int, 3> interior, double value) : interior_(interior) {
  for (int a = 0; a < 3; ++a) extent_[a] = interior[a] + 2 * ghosts;
  stride_ = {1, extent_[0], static_cast<std::ptrdiff_t>(extent_[0]) * extent_[1]};
  data_.assign(static_cast<std::size_t>(extent_[0]) * extent_[1] * extent_[2], value);
}

void Field::fill(double value) {
  std::fill(data_.begin(), data_.end(), value);
}

}  // namespace spoutdem::grid
