#include "engine/simulation.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <omp.h>

#include "engine/contact_kernel.hpp"
#include "engine/integrator.hpp"
#include "engine/periodic_cell.hpp"

namespace vt {

BlowUp::BlowUp(std::int64_t at_step, std::int64_t id, const std::string& quantity, double value)
    : std::runtime_error(fmt::format("the run blew up at step {}: particle {} has {} = {}",
                                     at_step, id, quantity, value)),
      step(at_step),
      particle_id(id) {}

namespace {

using Clock = std::chrono::steady_clock;

// Adds the time since `since` to `total` and restarts the lap.
inline void lap(double& total, Clock::time_point& since) {
  const auto now = Clock::now();
  total += std::chrono::duration<double>(now - since).count();
  since = now;
}

}  // namespace

void Simulation::blow_up() const {
  const BadParticle bad =
      find_bad_particle(particles, sum_forces(particles, pairs, wall_contacts), cell);
  throw BlowUp(step, particles.id[bad.index], bad.quantity, bad.value);
}

void Simulation::advance_one_step() {
  // One parallel region per step (none on one thread: below). Every loop is
  // work-shared with static ownership (thread_share.hpp), and there are three
  // barriers: after the displacement check (the rebuild decision needs all of
  // it), after the contact kernels (the sums read every slot), and the
  // region's end. A rebuild adds its own, and a periodic cell one, the end
  // of its servo's section (which must see every slot's stress first). Stage times are the master
  // thread's view.
  double moved = 0.0;
  bool moved_is_nan = false, rebuilt = false;
  std::size_t escaped = 0;
  const double serial_before = neighbors.serial_seconds();
  if (cell.periodic) {
    check_periodic_box();
    set_strain_rates(cell, strain_increment, strain_lag, dt, servo.yade_strain_rule);
  }
  // A periodic cell's stretch for the step is decided after its forces
  // (below); the walls' bounds are the cell as it is.
  CellBounds box = CellBounds::of(cell, dt);
  const PeriodicImages images = cell.periodic ? periodic_images(cell, servo, dt) : PeriodicImages{};
  dissipation_.fit(particles.size(), pairs.size(), wall_contacts.size(), pairs.law.rolling(),
                   cell.periodic);
  // Decided before a rebuild may change the slots: both ways give the same
  // bits, and a rebuild keeps the indices a fused step reads.
  const bool fused = fuses();
  if (fused) integrated_.assign(StepDissipation::blocks(particles.size()), 0);
  // The step's body; run by a team, or by this thread alone when one thread
  // is asked for. Every OpenMP barrier costs a futex syscall even in a team
  // of one (libgomp wakes possible sleepers unconditionally): three per step,
  // a measurable part of a small step. Outside a parallel region the same
  // directives are orphaned and cost nothing.
  const auto body = [&] {
    const bool master = omp_get_thread_num() == 0;
    auto t = Clock::now();
    const double mine = neighbors.max_displacement(particles, cell);
#pragma omp critical(vt_displacement)
    {
      moved_is_nan = moved_is_nan || std::isnan(mine);
      moved = std::max(moved, mine);
    }
#pragma omp barrier
    // A position that is not finite stops the run (below, after the region)
    // before the contact kernel spreads it, so the report names its source.
    if (!moved_is_nan) {
      if (neighbors.needs_rebuild(moved, cell)) {
        neighbors.rebuild(particles, cell, material, pairs, wall_contacts);
#pragma omp single
        dissipation_.fit(particles.size(), pairs.size(), wall_contacts.size(), pairs.law.rolling(),
                         cell.periodic);
        if (master) rebuilt = true;
      }
      if (master) lap(times.neighbor_build, t);
      if (fused) {
        compute_wall_forces(wall_contacts, particles, cell, wall_friction, dt, dissipation_);
#pragma omp barrier
        const std::size_t bad = fused_pair_forces_and_integration(
            particles, pairs, wall_contacts, box, friction, dt, local_damping, dissipation_,
            PairLoads::by_size, integrated_.data());
#pragma omp atomic
        escaped += bad;
      } else {
        compute_pair_forces(pairs, particles, friction, dt, dissipation_, PairLoads::by_size,
                            images);
        compute_wall_forces(wall_contacts, particles, cell, wall_friction, dt, dissipation_);
      }
#pragma omp barrier
      if (master) lap(times.contact_kernel, t);
      // A periodic cell reacts to this step's stress within the step, before
      // the spheres move: its faces and the spheres' affine motion then land
      // at t + dt together, as a wall's servo lands its move at t + dt.
      if (cell.periodic) {
#pragma omp single
        {
          steer_periodic_cell();
          box = CellBounds::of(cell, dt);
        }
      }
      const std::size_t bad = sum_and_integrate(
          particles, pairs, wall_contacts, box, dt, local_damping, dissipation_.damping.data(),
          dissipation_.kinetic.data(), fused ? integrated_.data() : nullptr);
#pragma omp atomic
      escaped += bad;
      if (master) lap(times.sum_and_integration, t);
      // The walls react to the forces they felt: one thread, while the others
      // finish integrating (they read the cell only through `box`).
#pragma omp single nowait
      {
        const auto w0 = Clock::now();
        move_walls();
        const double seconds = std::chrono::duration<double>(Clock::now() - w0).count();
        times.walls += seconds;
        times.serial += seconds;
      }
    }
  };
  const bool team = omp_get_max_threads() > 1;
  if (team) {
#pragma omp parallel
    body();
  } else {
    body();
  }
  times.serial += neighbors.serial_seconds() - serial_before;
  if (team) {
    ++times.parallel_regions;
    times.barriers += kBarriersPerStep + (cell.periodic || fused ? 1 : 0) +
                      (rebuilt ? kBarriersPerRebuild : 0);
  }
  ++times.steps;
  if (fused) ++times.fused_steps;
  if (moved_is_nan || escaped != 0) blow_up();
  // Once every thread has integrated (move_walls may run before).
  if (cell.periodic) measure_kinetic_stress(cell, dissipation_);
  dissipation_.add_to(energy);
  ++step;
}

bool Simulation::fuses() const {
  // Fused, the spheres move before the step's last slot is done: a periodic
  // cell's servo must first see every slot's stress. And it needs the
  // slots' indices, which slots built by hand or read from a checkpoint may
  // lack (PairContacts::b_reach).
  const std::size_t n = particles.size();
  if (fusion == StepFusion::never || cell.periodic || pairs.a_begin.size() != n + 1 ||
      pairs.b_reach.size() != StepDissipation::blocks(n) ||
      wall_contacts.particle_begin.size() != n + 1)
    return false;
  return fusion == StepFusion::always || pairs.size() >= kFusedSlots;
}

void Simulation::check_periodic_box() const {
  // Below the cutoff a sphere would meet its own image, or one two boxes
  // away: neither is searched for.
  const double cutoff = 2.0 * neighbors.max_radius() + neighbors.skin();
  for (int axis = 0; axis < 3; ++axis)
    if (!(cell.length(axis) > cutoff))
      throw std::runtime_error(fmt::format(
          "the periodic cell has shrunk to L_{} = {} m at step {}, no longer than the largest "
          "sphere's diameter plus the skin ({} m): start from a larger cell (cell.size)",
          "xyz"[axis], cell.length(axis), step, cutoff));
}

// The servo's velocity limit per axis: the stage's, or Yade's share of it.
std::array<double, 3> Simulation::servo_limits() const {
  std::array<double, 3> limit{servo.max_velocity, servo.max_velocity, servo.max_velocity};
  if (servo.limit_before_filter)
    for (int axis = 0; axis < 3; ++axis)
      limit[static_cast<std::size_t>(axis)] = yade_axis_limit(cell, axis, servo.max_velocity);
  return limit;
}

void Simulation::steer_periodic_cell() {
  const auto w0 = Clock::now();
  measure_contact_stress(cell, dissipation_, servo.refreshes_stiffness(step));
  steer_stress_axes(cell, target_stress, servo_limits(), max_strain_rate, servo, dt);
  const double seconds = std::chrono::duration<double>(Clock::now() - w0).count();
  times.walls += seconds;
  times.serial += seconds;
}

void Simulation::move_walls() {
  if (!cell.periodic) sum_wall_forces(wall_contacts, cell, servo.refreshes_stiffness(step));
  // Where the walls stood a step ago (they have moved at `velocity` since).
  std::array<double, 6> before{};
  for (int w = 0; w < 6; ++w) {
    before[static_cast<std::size_t>(w)] = cell.wall(w).position - cell.wall(w).velocity * dt;
    // A wall that has just stopped (the z walls while x vibrates) moved
    // last step, which `before` has counted; from now on it does not.
    if (cell.wall(w).mode == WallMode::Fixed) cell.wall(w).velocity = 0.0;
  }
  if (cell.periodic) {
    move_periodic_faces(cell, dt);
  } else {
    // Targets from the faces as they are now, before any wall moves.
    move_walls_by_servo(servo_limits(), {cell.area(0), cell.area(1), cell.area(2)});
  }
  // The walls' work on the spheres: this step's force against the wall's
  // displacement centred on the step, (x(t+dt) - x(t-dt)) / 2, inward. (A
  // periodic face's force is the contact stress's, whose work this is:
  // sum over contacts f . (L d) dt = V sigma_c : L dt.)
  for (int w = 0; w < 6; ++w) {
    const auto k = static_cast<std::size_t>(w);
    energy.work_boundary += cell.wall(w).normal_force * Cell::inward_sign(w) * 0.5 *
                            (cell.wall(w).position - before[k]);
  }
}

void Simulation::move_walls_by_servo(const std::array<double, 3>& limit,
                                     const std::array<double, 3>& area) {
  for (int w = 0; w < 6; ++w) {
    const auto axis = static_cast<std::size_t>(Cell::axis_of(w));
    if (cell.wall(w).mode == WallMode::Stress)
      servo_step(cell.wall(w), w, target_stress[axis] * area[axis], limit[axis], servo, dt);
  }
  for (int axis = 0; axis < 3; ++axis)
    if (cell.walls[Cell::low_wall(axis)].mode == WallMode::StrainRate)
      strain_step(cell, axis, strain_increment[static_cast<std::size_t>(axis)], strain_lag, dt,
                  servo.yade_strain_rule);
}

}  // namespace vt
