#include "vibrotriax/walls.hpp"

namespace vt {

Cell Cell::cube(double size, WallMode mode) {
  Cell cell;
  for (int w = 0; w < 6; ++w) {
    cell.walls[w].mode = mode;
    cell.walls[w].position = is_high(w) ? size : 0.0;
  }
  return cell;
}

}  // namespace vt
