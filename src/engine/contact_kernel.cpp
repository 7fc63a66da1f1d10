#include "engine/contact_kernel.hpp"

#include <algorithm>
#include <cmath>

#include "base/thread_share.hpp"
#include "engine/detail/pair_loop.hpp"

namespace vt {

namespace {

template <bool AllAlike, LawKind Law, bool Rolling>
void wall_forces(WallContacts& wc, const Particles& p, const Cell& cell, double friction,
                 double dt, double* viscous_blocks, double* friction_blocks,
                 double* rolling_blocks) {
  constexpr bool kHertz = Law == LawKind::hertz_mindlin;
  // Yade's wall contact (Ig2_Box_Sphere_ScGeom) takes its shear increment at
  // the contact point, as ours does; of ScGeom's rotation only the twist
  // about the fixed normal is left, unprojected.
  constexpr bool kScGeom = Law == LawKind::yade_scgeom;
  constexpr bool kYadeDashpot = Law == LawKind::yade_linear || kScGeom;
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
  const double kt_per_kn = wc.law.tangential_ratio;
  const double inv_kt = inverse(kt_per_kn * alike.kn);
  const double inv_cn = inverse(alike.cn);
  const SlotLaw law = wc.law;
  // The slot arrays as restrict locals, and their stores written out below
  // as in pair_forces: gathered into a struct with a store method (so both
  // loops share it), the step was 2 % slower at 10^3 spheres and on the
  // reference specimen, since GCC does not apply restrict to struct members.
  float* __restrict dashpot = wc.dashpot.data();
  double *__restrict ftx = wc.ftx.data(), *__restrict fty = wc.fty.data(),
         *__restrict ftz = wc.ftz.data();
  double *__restrict tdx = wc.tdx.data(), *__restrict tdy = wc.tdy.data(),
         *__restrict tdz = wc.tdz.data();
  double *__restrict mrx = wc.mrx.data(), *__restrict mry = wc.mry.data(),
         *__restrict mrz = wc.mrz.data();
  double *__restrict rdx = wc.rdx.data(), *__restrict rdy = wc.rdy.data(),
         *__restrict rdz = wc.rdz.data();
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
    double viscous = 0.0, friction_loss = 0.0, rolling_loss = 0.0;
#pragma omp simd reduction(+ : viscous, friction_loss, rolling_loss)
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

      ContactForce f;
      double kt_c;
      if constexpr (kHertz) {
        const double before = overlap_out[c];
        HertzExtras h;
        f = hertz_force(nx, ny, nz, overlap, before, vrx, vry, vrz, spin_n, kn_c, kt_per_kn, cn_c,
                        law.tangential_damping_ratio, law.mindlin_rescale, friction, dt, ftx[c],
                        fty[c], ftz[c], tdx[c], tdy[c], tdz[c], h);
        kt_c = h.kt;
        tdx[c] = h.tdx;
        tdy[c] = h.tdy;
        tdz[c] = h.tdz;
        viscous += dashpot_work(dashpot[c], inverse(damping_now(law, cn_c, before)), f.vn) +
                   2.0 * h.tangential_viscous;
        friction_loss += f.friction * inverse(kt_c);
      } else {
        kt_c = kt_per_kn * kn_c;
        // Yade's wall contact has both radii r.
        const double cn_v = kYadeDashpot ? cn_c * ((r + r) / (r + r - overlap)) : cn_c;
        double tfx = ftx[c], tfy = fty[c], tfz = ftz[c];
        if constexpr (kScGeom) {
          const double angle = dt * 0.5 * spin_n;
          const Turned t =
              scgeom_turn(tfx, tfy, tfz, 0.0, 0.0, 0.0, angle * nx, angle * ny, angle * nz);
          tfx = t.x;
          tfy = t.y;
          tfz = t.z;
        }
        f = contact_force<kScGeom>(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, kn_c, kt_c, cn_v,
                                   friction, dt, tfx, tfy, tfz);
        viscous += dashpot_work(dashpot[c], AllAlike ? inv_cn : inverse(cn_c), f.vn);
        // Alike slots share k_t: divided once per block.
        friction_loss += AllAlike ? f.friction : f.friction * inverse(kt_c);
      }
      if constexpr (Rolling) {
        // The wall does not turn, and is a plane of infinite radius. The
        // sphere is the "a" of this torque: the slot keeps the one on it.
        const RollingTorque m =
            rolling_torque(nx, ny, nz, wx[i], wy[i], wz[i], spin_n, kt_c, r,
                           1.4 * p.density * kSphereVolume * r * r * r * r * r, f.fn,
                           law.rolling_friction, law.rolling_damping, dt, mrx[c], mry[c], mrz[c],
                           rdx[c], rdy[c], rdz[c]);
        mrx[c] = m.mx;
        mry[c] = m.my;
        mrz[c] = m.mz;
        rdx[c] = m.dx;
        rdy[c] = m.dy;
        rdz[c] = m.dz;
        rolling_loss += m.plastic + m.viscous * dt;
      }
      ftx[c] = f.ftx;
      fty[c] = f.fty;
      ftz[c] = f.ftz;
      overlap_out[c] = overlap;
      fn_out[c] = f.fn;
      fx[c] = f.fx;
      fy[c] = f.fy;
      fz[c] = f.fz;
      mx_out[c] = f.mx;
      my_out[c] = f.my;
      mz_out[c] = f.mz;
      dashpot[c] = static_cast<float>(f.dashpot);
    }
    viscous_blocks[first / block] = 0.5 * dt * viscous;
    friction_blocks[first / block] =
        AllAlike && !kHertz ? friction_loss * inv_kt : friction_loss;
    if constexpr (Rolling) rolling_blocks[first / block] = rolling_loss;
  }
}

}  // namespace

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         StepDissipation& dissipation, PairLoads loads,
                         const PeriodicImages& images) {
  compute_pair_forces(pc, p, friction, dt, dissipation, loads, images,
                      thread_share(pc.size(), StepDissipation::kBlock));
}

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         StepDissipation& dissipation, PairLoads loads,
                         const PeriodicImages& images, ItemRange mine) {
  if (loads == PairLoads::by_size)
    loads = pc.size() >= kPrefetchSlots ? PairLoads::gathers_prefetching
            : pc.size() >= kGatherSlots ? PairLoads::gathers
                                        : PairLoads::scalar;
  (loads == PairLoads::scalar ? pair_loop : pair_loop_with_gathers)(
      pc, p, friction, dt, mine, loads == PairLoads::gathers_prefetching,
      PairLoopSums{dissipation.pair_viscous.data(), dissipation.pair_friction.data(),
                   dissipation.pair_rolling.data(), dissipation.pair_stress.data()},
      images);
}

void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt, StepDissipation& dissipation) {
  const auto pick = [&]<LawKind Law>() {
    return wc.law.rolling()
               ? (wc.alike ? wall_forces<true, Law, true> : wall_forces<false, Law, true>)
               : (wc.alike ? wall_forces<true, Law, false> : wall_forces<false, Law, false>);
  };
  const auto loop = wc.law.hertz_mindlin ? pick.template operator()<LawKind::hertz_mindlin>()
                    : wc.law.yade_shear   ? pick.template operator()<LawKind::yade_scgeom>()
                    : wc.law.yade_dashpot ? pick.template operator()<LawKind::yade_linear>()
                                          : pick.template operator()<LawKind::linear>();
  loop(wc, p, cell, friction, dt, dissipation.wall_viscous.data(),
       dissipation.wall_friction.data(), dissipation.wall_rolling.data());
}

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                         const PeriodicImages& images) {
  StepDissipation unused;
  unused.fit(0, pc.size(), 0, pc.law.rolling(), pc.periodic);
  compute_pair_forces(pc, p, friction, dt, unused, PairLoads::by_size, images);
}

void compute_wall_forces(WallContacts& wc, const Particles& p, const Cell& cell,
                         double friction, double dt) {
  StepDissipation unused;
  unused.fit(0, 0, wc.size(), wc.law.rolling());
  compute_wall_forces(wc, p, cell, friction, dt, unused);
}

void sum_wall_forces(const WallContacts& wc, Cell& cell, bool stiffness) {
  // In slot order, so the sums do not depend on anything else.
  for (Wall& w : cell.walls) {
    w.normal_force = 0.0;
    if (stiffness) w.stiffness = w.damping = 0.0;
  }
  const bool hertz = wc.law.hertz_mindlin;
  for (std::size_t c = 0; c < wc.size(); ++c)
    if (const double u = wc.overlap[c]; u > 0.0) {
      Wall& w = cell.wall(wc.wall[c]);
      w.normal_force += wc.normal_force[c];
      if (!stiffness) continue;
      if (hertz) {  // normal_stiffness_now and normal_damping_now, one root shared
        const double root = std::sqrt(u);
        w.stiffness += 1.5 * (wc.normal_stiffness(c) * root);
        w.damping += wc.normal_damping(c) * std::sqrt(root);
      } else {
        w.stiffness += wc.normal_stiffness(c);
        w.damping += wc.normal_damping(c);
      }
    }
}

}  // namespace vt
