#include "vibrotriax/contact_kernel.hpp"

#include <algorithm>
#include <cmath>

#include "vibrotriax/thread_share.hpp"

namespace vt {

namespace {

// The new tangential force and the normal force of a slot; its dashpot's
// force c_n v_n (0 where open) and v_n, for the ledger; and mu |F_n| times
// the excess of the trial force over it, |F_trial| - mu |F_n| (N^2), which is
// k_t times the step's slip: what the slider dissipates over k_t.
struct ContactForce {
  double ftx, fty, ftz, fn;
  double dashpot, vn, friction;
};

// The contact law (SPEC 2) once the geometry is known, shared by pair and
// wall slots: the relative velocity at the contact point of "b" with
// respect to "a", the unit normal n from a to b, the overlap. Straight-line
// scalar code with selects instead of branches, so that the compiler
// vectorises the loops that call it.
inline ContactForce contact_force(double nx, double ny, double nz, double overlap,
                                  double vrx, double vry, double vrz, double spin_n,
                                  double kn, double kt, double cn, double friction, double dt,
                                  double ftx, double fty, double ftz) {
  const double vn = vrx * nx + vry * ny + vrz * nz;     // positive when separating
  const double dashpot = cn * vn;
  const double fn = kn * overlap - dashpot;
  // Rotate the stored force with the contact plane: drop its normal part,
  // then turn it by the pair's mean spin about n over the step (Yade's
  // ScGeom::rotate, first order).
  const double ft_n = ftx * nx + fty * ny + ftz * nz;
  ftx -= ft_n * nx;
  fty -= ft_n * ny;
  ftz -= ft_n * nz;
  const double angle = 0.5 * dt * spin_n;
  const double rx = ftx + angle * (ny * ftz - nz * fty);
  const double ry = fty + angle * (nz * ftx - nx * ftz);
  const double rz = ftz + angle * (nx * fty - ny * ftx);
  // Increment by the tangential displacement at the contact point.
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  ftx = rx - kt * dt * vtx;
  fty = ry - kt * dt * vty;
  ftz = rz - kt * dt * vtz;
  // Coulomb: scale back onto mu |F_n| when exceeded (an open slot's F_n is
  // zero, and so its limit: its F_t is dropped below anyway).
  const double touching = overlap > 0.0 ? 1.0 : 0.0;
  const double fn_touching = fn * touching;
  const double ft_sq = ftx * ftx + fty * fty + ftz * ftz;
  const double limit = friction * std::abs(fn_touching);
  const bool sliding = ft_sq > limit * limit;
  const double ft_norm = std::sqrt(ft_sq);
  const double scale = sliding ? limit / ft_norm : 1.0;
  // What the slider dissipates (ContactForce). An opening contact also
  // drops its tangential spring's energy; at |F_t| <= mu |F_n|, with F_n only
  // the dashpot's there, that is some 1e-10 J each, below what the ledger
  // resolves, and left out of the loop.
  const double friction_loss = sliding ? limit * (ft_norm - limit) : 0.0;
  // Multiplying by the mask (not branching) also drops the state of open slots.
  return {ftx * scale * touching, fty * scale * touching, ftz * scale * touching, fn_touching,
          dashpot * touching, vn, friction_loss};
}

// 1 / k, or 0 without that spring or dashpot (then nothing slips, or no
// dashpot force was stored).
inline double inverse(double k) { return k > 0.0 ? 1.0 / k : 0.0; }

// AllAlike: the spheres share one radius and the slots one set of
// constants (contacts.hpp), read as scalars instead of per slot.
// YadeDashpot: the dashpot acts on Yade's incident velocity, v_n scaled by
// (R_a + R_b) / (R_a + R_b - u_n) (ScGeom::getIncidentVel with
// avoidGranularRatcheting, Yade's default). The ledger still reads the
// stored force over c_n as v_n: a bias of that factor minus 1 (below 2 %
// in a fast compaction) on the dashpot's work, in that mode only.
template <bool AllAlike, bool YadeDashpot>
void pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                 double* viscous_blocks, double* friction_blocks) {
  const Index* __restrict a = pc.a.data();
  const Index* __restrict b = pc.b.data();
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data();
  const double *__restrict wx = p.wx.data(), *__restrict wy = p.wy.data(),
               *__restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  const double *__restrict kn = pc.kn.data(), *__restrict cn = pc.cn.data();
  const AlikeConstants alike = pc.alike.value_or(AlikeConstants{});
  const double kt_per_kn = pc.tangential_ratio;
  const double inv_kt = inverse(kt_per_kn * alike.kn);
  const double inv_cn = inverse(alike.cn);
  float* __restrict dashpot = pc.dashpot.data();
  double *__restrict ftx = pc.ftx.data(), *__restrict fty = pc.fty.data(),
         *__restrict ftz = pc.ftz.data();
  double* __restrict overlap_out = pc.overlap.data();
  double *__restrict fx = pc.fx.data(), *__restrict fy = pc.fy.data(), *__restrict fz = pc.fz.data();
  double *__restrict mx_out = pc.mx.data(), *__restrict my_out = pc.my.data(),
         *__restrict mz_out = pc.mz.data();
  constexpr std::size_t block = StepDissipation::kBlock;
  const ItemRange mine = thread_share(pc.size(), block);
  for (std::size_t first = mine.begin; first < mine.end; first += block) {
    const std::size_t last = std::min(mine.end, first + block);
    double viscous = 0.0, friction_loss = 0.0;
#pragma omp simd reduction(+ : viscous, friction_loss)
    for (std::size_t c = first; c < last; ++c) {
      const Index i = a[c], j = b[c];
      const double ra = AllAlike ? alike.radius : radius[i], rb = AllAlike ? alike.radius : radius[j];
      const double kn_c = AllAlike ? alike.kn : kn[c], cn_c = AllAlike ? alike.cn : cn[c];
      const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double inv = 1.0 / distance;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
      const double overlap = ra + rb - distance;
      // Branch lengths from each centre to the contact point.
      const double la = ra - 0.5 * overlap, lb = rb - 0.5 * overlap;
      // Contact-point velocities: v_a + w_a x (la n) and v_b + w_b x (-lb n).
      const double cax = wy[i] * nz - wz[i] * ny, cay = wz[i] * nx - wx[i] * nz,
                   caz = wx[i] * ny - wy[i] * nx;
      const double cbx = wy[j] * nz - wz[j] * ny, cby = wz[j] * nx - wx[j] * nz,
                   cbz = wx[j] * ny - wy[j] * nx;
      const double vrx = (vx[j] - lb * cbx) - (vx[i] + la * cax);
      const double vry = (vy[j] - lb * cby) - (vy[i] + la * cay);
      const double vrz = (vz[j] - lb * cbz) - (vz[i] + la * caz);
      const double spin_n = (wx[i] + wx[j]) * nx + (wy[i] + wy[j]) * ny + (wz[i] + wz[j]) * nz;

      const double kt_c = kt_per_kn * kn_c;
      const double cn_v = YadeDashpot ? cn_c * ((ra + rb) / (ra + rb - overlap)) : cn_c;
      const ContactForce f = contact_force(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, kn_c,
                                           kt_c, cn_v, friction, dt, ftx[c], fty[c], ftz[c]);
      ftx[c] = f.ftx;
      fty[c] = f.fty;
      ftz[c] = f.ftz;
      overlap_out[c] = overlap;
      fx[c] = f.fn * nx + f.ftx;
      fy[c] = f.fn * ny + f.fty;
      fz[c] = f.fn * nz + f.ftz;
      // Torques from the branch vectors: only F_t has a moment; on a the force
      // is -F at la n, on b it is F at -lb n, both giving -l (n x F_t). The
      // per-particle sum multiplies by l.
      mx_out[c] = nz * f.fty - ny * f.ftz;
      my_out[c] = nx * f.ftz - nz * f.ftx;
      mz_out[c] = ny * f.ftx - nx * f.fty;
      // The last step's dashpot against v_n centred on that step, the mean
      // of its v_n (the stored force over c_n) and this step's: the
      // dashpot's work in leapfrog's own terms (energy_ledger.hpp).
      const double previous = dashpot[c];
      viscous += previous * std::fma(previous, AllAlike ? inv_cn : inverse(cn_c), f.vn);
      dashpot[c] = static_cast<float>(f.dashpot);
      // Alike slots share k_t: divided once per block.
      friction_loss += AllAlike ? f.friction : f.friction * inverse(kt_c);
    }
    viscous_blocks[first / block] = 0.5 * dt * viscous;
    friction_blocks[first / block] = AllAlike ? friction_loss * inv_kt : friction_loss;
  }
}

template <bool AllAlike, bool YadeDashpot>
void wall_forces(WallContacts& wc, const Particles& p, const Cell& cell, double friction,
                 double dt, double* viscous_blocks, double* friction_blocks) {
  // The six walls as scalars: the loop picks its wall's with two-way
  // selects, which vectorise. Indexing a small array would be a gather, and
  // without hardware gathers that stops the loop from vectorising at all.
  const auto position = [&](int w) { return cell.wall(w).position; };
  const auto velocity = [&](int w) { return cell.wall(w).velocity; };
  const double x_low = position(0), x_high = position(1), y_low = position(2),
               y_high = position(3), z_low = position(4), z_high = position(5);
  const double vx_low = velocity(0), vx_high = velocity(1), vy_low = velocity(2),
               vy_high = velocity(3), vz_low = velocity(4), vz_high = velocity(5);
  const Index* __restrict particle = wc.particle.data();
  const std::int32_t* __restrict wall = wc.wall.data();
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data();
  const double *__restrict wx = p.wx.data(), *__restrict wy = p.wy.data(),
               *__restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  const double *__restrict kn = wc.kn.data(), *__restrict cn = wc.cn.data();
  const AlikeConstants alike = wc.alike.value_or(AlikeConstants{});
  const double kt_per_kn = wc.tangential_ratio;
  const double inv_kt = inverse(kt_per_kn * alike.kn);
  const double inv_cn = inverse(alike.cn);
  float* __restrict dashpot = wc.dashpot.data();
  double *__restrict ftx = wc.ftx.data(), *__restrict fty = wc.fty.data(),
         *__restrict ftz = wc.ftz.data();
  double *__restrict overlap_out = wc.overlap.data(), *__restrict fn_out = wc.normal_force.data();
  double *__restrict fx = wc.fx.data(), *__restrict fy = wc.fy.data(), *__restrict fz = wc.fz.data();
  double *__restrict mx_out = wc.mx.data(), *__restrict my_out = wc.my.data(),
         *__restrict mz_out = wc.mz.data();

  // The sphere is "b", the wall "a"; n points from the wall into the cell,
  // along the wall's axis, so two of its components are zero.
  constexpr std::size_t block = StepDissipation::kBlock;
  const ItemRange mine = thread_share(wc.size(), block);
  for (std::size_t first = mine.begin; first < mine.end; first += block) {
    const std::size_t last = std::min(mine.end, first + block);
    double viscous = 0.0, friction_loss = 0.0;
#pragma omp simd reduction(+ : viscous, friction_loss)
    for (std::size_t c = first; c < last; ++c) {
      const Index i = particle[c];
      const double r = AllAlike ? alike.radius : radius[i];
      const double kn_c = AllAlike ? alike.kn : kn[c], cn_c = AllAlike ? alike.cn : cn[c];
      // The wall's axis and side in doubles: every mask below then has the
      // doubles' lane count (masks from integer lanes need conversions that
      // stop GCC from vectorising the loop).
      const double w = wall[c];                       // 0..5, exactly
      const bool on_x = w < 1.5, on_z = w > 3.5, on_y = !on_x && !on_z;
      const double axis = (w > 1.5 ? 1.0 : 0.0) + (on_z ? 1.0 : 0.0);
      const double sign = 1.0 - 2.0 * (w - 2.0 * axis);  // +1 low wall, -1 high wall
      const bool high = sign < 0.0;
      const double nx = on_x ? sign : 0.0, ny = on_y ? sign : 0.0, nz = on_z ? sign : 0.0;
      // n . (x - a point of the wall's plane): two of the three terms are
      // exactly zero, so this is sign * (coordinate - wall position) bit for bit.
      const double distance = nx * (x[i] - (high ? x_high : x_low)) +
                              ny * (y[i] - (high ? y_high : y_low)) +
                              nz * (z[i] - (high ? z_high : z_low));
      const double overlap = r - distance;
      const double l = r - 0.5 * overlap;
      // Sphere contact-point velocity v + w x (-l n), minus the wall's velocity.
      const double cx = wy[i] * nz - wz[i] * ny, cy = wz[i] * nx - wx[i] * nz,
                   cz = wx[i] * ny - wy[i] * nx;
      const double vrx = vx[i] - l * cx - (on_x ? (high ? vx_high : vx_low) : 0.0);
      const double vry = vy[i] - l * cy - (on_y ? (high ? vy_high : vy_low) : 0.0);
      const double vrz = vz[i] - l * cz - (on_z ? (high ? vz_high : vz_low) : 0.0);
      const double spin_n = wx[i] * nx + wy[i] * ny + wz[i] * nz;

      const double kt_c = kt_per_kn * kn_c;
      // Yade's wall contact has both radii r.
      const double cn_v = YadeDashpot ? cn_c * ((r + r) / (r + r - overlap)) : cn_c;
      const ContactForce f = contact_force(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, kn_c,
                                           kt_c, cn_v, friction, dt, ftx[c], fty[c], ftz[c]);
      ftx[c] = f.ftx;
      fty[c] = f.fty;
      ftz[c] = f.ftz;
      overlap_out[c] = overlap;
      fn_out[c] = f.fn;
      fx[c] = f.fn * nx + f.ftx;
      fy[c] = f.fn * ny + f.fty;
      fz[c] = f.fn * nz + f.ftz;
      mx_out[c] = nz * f.fty - ny * f.ftz;
      my_out[c] = nx * f.ftz - nz * f.ftx;
      mz_out[c] = ny * f.ftx - nx * f.fty;
      // The last step's dashpot against v_n centred on that step, the mean
      // of its v_n (the stored force over c_n) and this step's: the
      // dashpot's work in leapfrog's own terms (energy_ledger.hpp).
      const double previous = dashpot[c];
      viscous += previous * std::fma(previous, AllAlike ? inv_cn : inverse(cn_c), f.vn);
      dashpot[c] = static_cast<float>(f.dashpot);
      // Alike slots share k_t: divided once per block.
      friction_loss += AllAlike ? f.friction : f.friction * inverse(kt_c);
    }
    viscous_blocks[first / block] = 0.5 * dt * viscous;
    friction_blocks[first / block] = AllAlike ? friction_loss * inv_kt : friction_loss;
  }
}

}  // namespace

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         StepDissipation& dissipation) {
  double* viscous = dissipation.pair_viscous.data();
  double* lost = dissipation.pair_friction.data();
  if (pc.yade_dashpot)
    (pc.alike ? pair_forces<true, true> : pair_forces<false, true>)(pc, p, friction, dt, viscous, lost);
  else if (pc.alike)
    pair_forces<true, false>(pc, p, friction, dt, viscous, lost);
  else
    pair_forces<false, false>(pc, p, friction, dt, viscous, lost);
}

void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt, StepDissipation& dissipation) {
  double* viscous = dissipation.wall_viscous.data();
  double* lost = dissipation.wall_friction.data();
  if (wc.yade_dashpot)
    (wc.alike ? wall_forces<true, true> : wall_forces<false, true>)(wc, p, cell, friction, dt,
                                                                     viscous, lost);
  else if (wc.alike)
    wall_forces<true, false>(wc, p, cell, friction, dt, viscous, lost);
  else
    wall_forces<false, false>(wc, p, cell, friction, dt, viscous, lost);
}

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt) {
  StepDissipation unused;
  unused.fit(0, pc.size(), 0);
  compute_pair_forces(pc, p, friction, dt, unused);
}

void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt) {
  StepDissipation unused;
  unused.fit(0, 0, wc.size());
  compute_wall_forces(wc, p, cell, friction, dt, unused);
}

void sum_wall_forces(const WallContacts& wc, Cell& cell) {
  // In slot order, so the sums do not depend on anything else.
  for (Wall& w : cell.walls) w.normal_force = w.stiffness = w.damping = 0.0;
  for (std::size_t c = 0; c < wc.size(); ++c)
    if (wc.overlap[c] > 0.0) {
      Wall& w = cell.wall(wc.wall[c]);
      w.normal_force += wc.normal_force[c];
      w.stiffness += wc.normal_stiffness(c);
      w.damping += wc.normal_damping(c);
    }
}

}  // namespace vt
