#include "engine/walls.hpp"

namespace vt {

Cell Cell::cube(double size, WallMode mode) {
  Cell cell;
  for (int w = 0; w < 6; ++w) {
    Wall& wall = cell.walls[static_cast<std::size_t>(w)];
    wall.mode = mode;
    wall.position = is_high(w) ? size : 0.0;
  }
  return cell;
}

}  // namespace vt
