// The triaxial cell: six frictionless axis-aligned planar walls, as data.
// Wall w sits on axis w / 2, on the low (w even) or high (w odd) side.
//
// Or a periodic cell (docs/model.md section 8): then the six "walls" are the
// faces of the orthogonal box H = diag(L_x, L_y, L_z), touched by no
// sphere. A face's normal force is the force the contacts transmit across
// it (the contact stress times the face's area), its stiffness and damping
// the contact network's affine ones (periodic_cell.hpp); the modes, the
// servo memory and the positions mean what they mean for walls, so the
// protocol drives both boundaries alike.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace vt {

enum class WallMode : std::uint8_t {
  Fixed,       // does not move (tests, benchmarks)
  Stress,      // servo-controlled to a target stress (docs/model.md section 4)
  StrainRate,  // driven at an imposed strain rate, opposite walls symmetric
};

struct Wall {
  WallMode mode = WallMode::Fixed;
  double position = 0.0;          // m, along the wall's axis
  double velocity = 0.0;          // m/s, of the last step's motion
  // Sums over the wall's touching contacts, refreshed every step.
  double normal_force = 0.0;      // N, pushed outward by the particles
  double stiffness = 0.0;         // N/m, sum of k_n
  double damping = 0.0;           // N s/m, sum of c_n
  // Servo memory: the filtered translation of the previous step.
  double translation = 0.0;       // m, positive outward
};

struct Cell {
  std::array<Wall, 6> walls;
  bool periodic = false;
  // Periodic only: the box's velocity gradient over the coming step, L_kk
  // (1/s): H(t + dt) = (1 + dt L) H(t), and every sphere is carried by the
  // affine field L (x - centre) besides its own (fluctuating) velocity.
  std::array<double, 3> velocity_gradient{};
  // Periodic only: the kinetic part of the stress, sum m u_k^2 / V (Pa),
  // from the fluctuating velocities; stress() includes it.
  std::array<double, 3> kinetic_stress{};
  // Wall w (0..5: x low, x high, y low, ...), for code that numbers them by int.
  Wall& wall(int w) { return walls[static_cast<std::size_t>(w)]; }
  const Wall& wall(int w) const { return walls[static_cast<std::size_t>(w)]; }

  static constexpr int axis_of(int wall) { return wall / 2; }
  // Indices into `walls` of the low and the high wall of an axis.
  static constexpr std::size_t low_wall(int axis) { return 2 * static_cast<std::size_t>(axis); }
  static constexpr std::size_t high_wall(int axis) { return low_wall(axis) + 1; }
  static constexpr bool is_high(int wall) { return wall % 2 == 1; }
  // Unit normal of the wall pointing into the cell, along its axis.
  static constexpr double inward_sign(int wall) { return is_high(wall) ? -1.0 : 1.0; }

  double low(int axis) const { return walls[low_wall(axis)].position; }
  double high(int axis) const { return walls[high_wall(axis)].position; }
  double length(int axis) const { return high(axis) - low(axis); }
  // Area of the faces normal to `axis`: the product of the other two lengths.
  double area(int axis) const { return length((axis + 1) % 3) * length((axis + 2) % 3); }
  double volume() const { return length(0) * length(1) * length(2); }
  double centre(int axis) const { return 0.5 * (low(axis) + high(axis)); }
  // The axis's strain rate (1/s, extension positive) of the last step's
  // motion: its walls' (or faces') velocities over its length.
  double strain_rate(int axis) const {
    return (walls[high_wall(axis)].velocity - walls[low_wall(axis)].velocity) / length(axis);
  }
  // Compression-positive stress on an axis: mean wall force over face area
  // (periodic: the contact stress and the kinetic one).
  double stress(int axis) const {
    const double contact =
        0.5 * (walls[low_wall(axis)].normal_force + walls[high_wall(axis)].normal_force) /
        area(axis);
    return periodic ? contact + kinetic_stress[static_cast<std::size_t>(axis)] : contact;
  }

  // A cube [0, size]^3 with every wall in `mode`.
  static Cell cube(double size, WallMode mode);
};

}  // namespace vt
