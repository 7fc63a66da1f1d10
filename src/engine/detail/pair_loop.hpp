// The contact law's per-slot arithmetic and the pair-slot loop, shared by
// the two builds of that loop (contact_kernel.cpp, pair_loop_gathers.cpp)
// and by the wall loop.
//
// Everything here has internal linkage on purpose: each including file gets
// its own copy, compiled with that file's flags. As ordinary inline
// functions the linker would keep one of the two and silently drop the
// other build.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "base/thread_share.hpp"
#include "engine/contact_kernel.hpp"
#include "engine/detail/sorted_gather.hpp"

namespace vt {

namespace {

// The new tangential force and the normal force of a slot, the total force
// F on "b" and its torque per lever arm -n x F_t (what the slot stores);
// its dashpot's force c_n v_n (0 where open) and v_n, for the ledger; and
// mu |F_n| times the excess of the trial force over it, |F_trial| - mu |F_n|
// (N^2), which is k_t times the step's slip: what the slider dissipates
// over k_t.
struct ContactForce {
  double ftx, fty, ftz, fn;
  double fx, fy, fz, mx, my, mz;
  double dashpot, vn, friction;
};

// The contact law (docs/model.md section 2) once the geometry is known, shared by pair and
// wall slots: the relative velocity at the contact point of "b" with
// respect to "a", the unit normal n from a to b, the overlap. Straight-line
// scalar code with selects instead of branches, so that the compiler
// vectorises the loops that call it. YadeTurned: the stored force comes
// already turned by Yade's rotation (scgeom_turn; spin_n is not read), and
// the increment is taken in Yade's order, k_t (v_t dt).
template <bool YadeTurned = false>
inline ContactForce contact_force(double nx, double ny, double nz, double overlap,
                                  double vrx, double vry, double vrz, double spin_n,
                                  double kn, double kt, double cn, double friction, double dt,
                                  double ftx, double fty, double ftz) {
  const double vn = vrx * nx + vry * ny + vrz * nz;     // positive when separating
  const double dashpot = cn * vn;
  const double fn = kn * overlap - dashpot;
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  if constexpr (YadeTurned) {
    ftx -= kt * (vtx * dt);
    fty -= kt * (vty * dt);
    ftz -= kt * (vtz * dt);
  } else {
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
    ftx = rx - kt * dt * vtx;
    fty = ry - kt * dt * vty;
    ftz = rz - kt * dt * vtz;
  }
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
  const double gx = ftx * scale * touching, gy = fty * scale * touching,
               gz = ftz * scale * touching;
  // Torques from the branch vectors: only F_t has a moment; on a the force
  // is -F at la n, on b it is F at -lb n, both giving -l (n x F_t). The
  // per-particle sum multiplies by l.
  return {gx, gy, gz, fn_touching,
          fn_touching * nx + gx, fn_touching * ny + gy, fn_touching * nz + gz,
          nz * gy - ny * gz, nx * gz - nz * gx, ny * gx - nx * gy,
          dashpot * touching, vn, friction_loss};
}

// Yade's ScGeom::rotate of a stored force F, in its order of operations:
// F - F x o, then that minus itself x t, with o = n_old x n (the plane's
// tilt over the step, first order) and t = (dt / 2) (n_old . (w_a + w_b))
// n_old (the twist about the old normal); never projected onto the new
// plane. A new contact (n_old = 0) is not turned; a wall's o is 0.
struct Turned {
  double x, y, z;
};
inline Turned scgeom_turn(double fx, double fy, double fz, double ox, double oy, double oz,
                          double tx, double ty, double tz) {
  const double gx = fx - (fy * oz - fz * oy), gy = fy - (fz * ox - fx * oz),
               gz = fz - (fx * oy - fy * ox);
  return {gx - (gy * tz - gz * ty), gy - (gz * tx - gx * tz), gz - (gx * ty - gy * tx)};
}

// 1 / k, or 0 without that spring or dashpot (then nothing slips, or no
// dashpot force was stored).
inline double inverse(double k) { return k > 0.0 ? 1.0 / k : 0.0; }

// Hertz-Mindlin (docs/model.md section 2.2) once the geometry is known:
// F_n = K u^(3/2) - c_n v_n with c_n = D u^(1/4); the tangential spring S
// (k_t = T u^(1/2), incremental) rotated with the contact plane, scaled by
// a / a_prev = (u / u_prev)^(1/2) on unloading (mindlin_rescale), and capped
// at mu |F_n|; while it sticks its dashpot c_t = ratio D u^(1/4) acts too,
// F_t = S - c_t v_t, and while it slides F_t = S (LIGGGHTS's history model:
// then the spring alone holds the energy the ledger counts). The slot keeps
// the applied F_t (ft) and the dashpot's part (td), next step's spring
// being ft + td. What it needs besides the ContactForce comes back in
// HertzExtras: as a member of a returned struct, the ContactForce would be
// copied out of it, and GCC then leaves the loop unvectorised.
struct HertzExtras {
  double tdx, tdy, tdz;
  double kt;                  // the tangential stiffness now, N/m
  double tangential_viscous;  // c_t |v_t|^2, W: the tangential dashpot's power
};

inline ContactForce hertz_force(double nx, double ny, double nz, double overlap,
                              double overlap_before, double vrx, double vry, double vrz,
                              double spin_n, double stiffness, double tangential_ratio,
                              double damping, double tangential_damping_ratio, bool rescale,
                              double friction, double dt, double ftx, double fty, double ftz,
                              double tdx, double tdy, double tdz, HertzExtras& extras) {
  const double root = std::sqrt(std::max(overlap, 0.0)), quarter = std::sqrt(root);
  const double vn = vrx * nx + vry * ny + vrz * nz;  // positive when separating
  const double cn = damping * quarter;
  const double dashpot = cn * vn;
  const double fn = stiffness * root * overlap - dashpot;
  // The spring as the last step left it, rotated with the contact plane as
  // the linear law's force is (contact_force), then shrunk on unloading.
  double sx = ftx + tdx, sy = fty + tdy, sz = ftz + tdz;
  const double s_n = sx * nx + sy * ny + sz * nz;
  sx -= s_n * nx;
  sy -= s_n * ny;
  sz -= s_n * nz;
  const double angle = 0.5 * dt * spin_n;
  const double ux = sx + angle * (ny * sz - nz * sy), uy = sy + angle * (nz * sx - nx * sz),
               uz = sz + angle * (nx * sy - ny * sx);
  const double root_before = std::sqrt(std::max(overlap_before, 0.0));
  const double shrink =
      rescale && overlap < overlap_before && root_before > 0.0 ? root / root_before : 1.0;
  const double kt = tangential_ratio * stiffness * root;
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  const double tx = shrink * ux - kt * dt * vtx, ty = shrink * uy - kt * dt * vty,
               tz = shrink * uz - kt * dt * vtz;
  const double touching = overlap > 0.0 ? 1.0 : 0.0;
  const double fn_touching = fn * touching;
  const double t_sq = tx * tx + ty * ty + tz * tz;
  const double limit = friction * std::abs(fn_touching);
  const bool sliding = t_sq > limit * limit;
  const double t_norm = std::sqrt(t_sq);
  const double scale = sliding ? limit / t_norm : 1.0;
  const double ct = sliding ? 0.0 : tangential_damping_ratio * cn;
  const double dx = ct * vtx * touching, dy = ct * vty * touching, dz = ct * vtz * touching;
  const double gx = tx * scale * touching - dx, gy = ty * scale * touching - dy,
               gz = tz * scale * touching - dz;
  // What the slider dissipates, times k_t (as contact_force's), and what
  // the rescale takes from the spring at this stiffness, |S|^2 (1 -
  // shrink^2) / 2 times k_t: Mindlin's microslip on unloading.
  const double loss = (sliding ? limit * (t_norm - limit) : 0.0) +
                      0.5 * (ux * ux + uy * uy + uz * uz) * (1.0 - shrink * shrink);
  extras = {dx, dy, dz, kt, ct * (vtx * vtx + vty * vty + vtz * vtz) * touching};
  return {gx, gy, gz, fn_touching,
          fn_touching * nx + gx, fn_touching * ny + gy, fn_touching * nz + gz,
          nz * gy - ny * gz, nx * gz - nz * gx, ny * gx - nx * gy,
          dashpot * touching, vn, loss * touching};
}

// Rolling resistance (docs/model.md section 2.3; Ai et al. 2011's type C,
// the elastic-plastic spring-dashpot): a torque on "a" (minus on "b") whose
// spring k_r = k_t R*^2 is incremented by -k_r w_r dt, w_r the relative
// rolling velocity (w_a - w_b without its part along n), rotated with the
// contact plane, and capped at mu_r R* |F_n|; below the cap a dashpot
// -C_r w_r, C_r = eta_r 2 sqrt(I_r k_r), adds to it. As for F_t, the slot
// keeps the applied torque (mr) and the dashpot's part (rd): the spring is
// their sum.
struct RollingTorque {
  double mx, my, mz, dx, dy, dz;
  double plastic;  // |M_trial| - limit, times the limit, over k_r: the cap's loss, J
  double viscous;  // the last step's dashpot torque times its mean w_r, W
};

inline RollingTorque rolling_torque(double nx, double ny, double nz, double wrx, double wry,
                                    double wrz, double spin_n, double kt, double r_star,
                                    double inertia, double fn_touching, double rolling_friction,
                                    double rolling_damping, double dt, double mrx, double mry,
                                    double mrz, double rdx, double rdy, double rdz) {
  const double w_n = wrx * nx + wry * ny + wrz * nz;
  const double wx = wrx - w_n * nx, wy = wry - w_n * ny, wz = wrz - w_n * nz;
  double sx = mrx + rdx, sy = mry + rdy, sz = mrz + rdz;
  const double s_n = sx * nx + sy * ny + sz * nz;
  sx -= s_n * nx;
  sy -= s_n * ny;
  sz -= s_n * nz;
  const double angle = 0.5 * dt * spin_n;
  const double kr = kt * r_star * r_star;
  const double tx = sx + angle * (ny * sz - nz * sy) - kr * dt * wx;
  const double ty = sy + angle * (nz * sx - nx * sz) - kr * dt * wy;
  const double tz = sz + angle * (nx * sy - ny * sx) - kr * dt * wz;
  const double t_sq = tx * tx + ty * ty + tz * tz;
  const double limit = rolling_friction * r_star * std::abs(fn_touching);
  const bool capped = t_sq > limit * limit;
  const double t_norm = std::sqrt(t_sq);
  const double scale = capped ? limit / t_norm : 1.0;
  const double c_free = rolling_damping * 2.0 * std::sqrt(inertia * kr);
  const double cr = capped ? 0.0 : c_free;
  const double dx = -cr * wx, dy = -cr * wy, dz = -cr * wz;
  // The last step's dashpot torque against w_r centred on that step, as
  // dashpot_work does for the normal dashpot: the mean of its w_r (the
  // stored torque over C_r, at this step's k_r) and this step's.
  const double viscous = 0.5 * (rdx * std::fma(rdx, inverse(c_free), wx) +
                                rdy * std::fma(rdy, inverse(c_free), wy) +
                                rdz * std::fma(rdz, inverse(c_free), wz));
  return {tx * scale + dx, ty * scale + dy, tz * scale + dz, -dx, -dy, -dz,
          capped ? limit * (t_norm - limit) * inverse(kr) : 0.0, viscous};
}

// The last step's dashpot force against v_n centred on that step, the mean
// of its v_n (the stored force over c_n) and this step's, times 2: the
// dashpot's work in leapfrog's own terms (energy_ledger.hpp), summed per
// block and halved with dt there.
inline double dashpot_work(double previous, double inv_cn, double vn) {
  return previous * std::fma(previous, inv_cn, vn);
}

// GCC deletes calls to a function it finds pure, and to GCC a function of
// prefetches is pure: noipa keeps it from looking (clang keeps the calls).
#if defined(__GNUC__) && !defined(__clang__)
#define VT_KEEP_CALLS __attribute__((noipa))
#else
#define VT_KEEP_CALLS __attribute__((noinline))
#endif

// Into the cache ahead of the pair loop (PairLoads::gathers_prefetching):
// the first Members of the arrays the loop reads per particle (`values`,
// the kinematics and, unless all alike, the radii) for the farthest partner
// of particles [from, to), the "b" of each one's last slot (its slots are
// sorted by b). In cell order that partner is a layer of cells ahead: in a
// large specimen a stream the hardware prefetchers lose among the loop's
// thirty others, so each of its loads waited on memory. One call per block
// of slots; test Build.PairLoopKeepsItsPrefetches checks that the prefetch
// instructions are in the library.
template <std::size_t Members>
VT_KEEP_CALLS void prefetch_farthest_partners(const PairContacts& pc, std::size_t particles,
                                              const double* const* values, std::size_t from,
                                              std::size_t to) {
  if (pc.a_begin.size() != particles + 1) return;  // no CSR (slots built by hand)
  const Index *__restrict a_begin = pc.a_begin.data(), *__restrict b = pc.b.data();
  to = std::min(to, particles);
  for (std::size_t i = from; i < to; ++i) {
    if (a_begin[i + 1] == a_begin[i]) continue;
    const std::size_t j = as_size(b[a_begin[i + 1] - 1]);
    for (std::size_t m = 0; m < Members; ++m) __builtin_prefetch(values[m] + j, 0, 3);
  }
}

// How far ahead of the loop prefetch_farthest_partners works: about 64
// slots (10 to 40 particles measured the same at 10^6).
constexpr std::size_t kPrefetchAhead = 21;

// The laws a loop is built for (one instantiation each): the linear law,
// the linear law with Yade's dashpot, with Yade's dashpot and shear
// geometry (ScGeom), Hertz-Mindlin.
enum class LawKind { linear, yade_linear, yade_scgeom, hertz_mindlin };

// The 4/3 pi of a sphere's volume, for the rolling dashpot's inertia.
constexpr double kSphereVolume = 4.0 / 3.0 * std::numbers::pi;

// Ai et al.'s rolling inertia of a pair, 1 / (1/(I_a + m_a r_a^2) + 1/(I_b +
// m_b r_b^2)) = 1.4 rho 4/3 pi r_a^5 r_b^5 / (r_a^5 + r_b^5); against a wall
// (r_b infinite), 1.4 rho 4/3 pi r^5.
inline double rolling_inertia(double density, double ra, double rb) {
  const double a5 = ra * ra * ra * ra * ra, b5 = rb * rb * rb * rb * rb;
  return 1.4 * density * kSphereVolume * (a5 * b5 / (a5 + b5));
}

// AllAlike: the spheres share one radius and the slots one set of
// constants (contacts.hpp), read as scalars instead of per slot.
// yade_linear: the dashpot acts on Yade's incident velocity, v_n scaled by
// (R_a + R_b) / (R_a + R_b - u_n) (ScGeom::getIncidentVel with
// avoidGranularRatcheting, Yade's default). The ledger still reads the
// stored force over c_n as v_n: a bias of that factor minus 1 (below 2 %
// in a fast compaction) on the dashpot's work, in Yade's modes only.
// yade_scgeom: that incident velocity for the tangential spring too, alpha
// (v_b - v_a) with the spins at the full radii, and the stored force turned
// as ScGeom::rotate does (scgeom_turn) about the last step's normal.
// Rolling: rolling resistance, with its state and its losses.
// Periodic: the slots touch images (PairContacts::sx), the branch is x_b +
// H s - x_a, the relative velocity has the affine field's L d besides the
// fluctuations', and each block sums the contact stress and the network's
// affine stiffness (StepDissipation::pair_stress).
template <bool AllAlike, LawKind Law, bool Rolling, bool Periodic>
void pair_forces(PairContacts& pc, const Particles& p, double friction, double dt,
                 ItemRange slots, bool prefetch, const PairLoopSums& sums,
                 const PeriodicImages& images) {
  constexpr bool kHertz = Law == LawKind::hertz_mindlin;
  double* const viscous_blocks = sums.viscous;
  double* const friction_blocks = sums.friction;
  double* const rolling_blocks = sums.rolling;
  const float *__restrict sxs = pc.sx.data(), *__restrict sys = pc.sy.data(),
              *__restrict szs = pc.sz.data();
  const double box_x = images.length[0], box_y = images.length[1], box_z = images.length[2];
  const double rate_x = images.rate[0], rate_y = images.rate[1], rate_z = images.rate[2];
  const double dashpot_weight = images.dashpot_weight;
  constexpr bool kScGeom = Law == LawKind::yade_scgeom;
  const Index* __restrict a = pc.a.data();
  const Index* __restrict b = pc.b.data();
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data();
  const double *__restrict wx = p.wx.data(), *__restrict wy = p.wy.data(),
               *__restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  constexpr std::size_t block = StepDissipation::kBlock;
  // The "a" ends' kinematics (and radii), read through the sorted index a
  // block at a time (sorted_gather.hpp) where that is faster: then slot c's
  // are at a_end[m][c - first], and the loop loads them as vectors.
  constexpr std::size_t a_members = AllAlike ? 9 : 10;  // the radius last
  alignas(64) double a_end[a_members][block];
  const double* const a_values[10] = {x, y, z, vx, vy, vz, wx, wy, wz, radius};
  const auto a_side = [&](std::size_t m) -> const double* {
    return kSortedGatherPermutes ? a_end[m] : a_values[m];
  };
  const double *__restrict xa = a_side(0), *__restrict ya = a_side(1), *__restrict za = a_side(2);
  const double *__restrict vxa = a_side(3), *__restrict vya = a_side(4), *__restrict vza = a_side(5);
  const double *__restrict wxa = a_side(6), *__restrict wya = a_side(7), *__restrict wza = a_side(8);
  const double* __restrict radius_a = AllAlike ? radius : a_side(9);
  // Slot c's "a" end: its place in a_end, or its particle.
  using AEnd = std::conditional_t<kSortedGatherPermutes, std::size_t, Index>;
  const double *__restrict kn = pc.kn.data(), *__restrict cn = pc.cn.data();
  const AlikeConstants alike = pc.alike.value_or(AlikeConstants{});
  const double kt_per_kn = pc.law.tangential_ratio;
  const double inv_kt = inverse(kt_per_kn * alike.kn);
  const double inv_cn = inverse(alike.cn);
  float* __restrict dashpot = pc.dashpot.data();
  double *__restrict ftx = pc.ftx.data(), *__restrict fty = pc.fty.data(),
         *__restrict ftz = pc.ftz.data();
  double *__restrict tdx = pc.tdx.data(), *__restrict tdy = pc.tdy.data(),
         *__restrict tdz = pc.tdz.data();
  double *__restrict mrx = pc.mrx.data(), *__restrict mry = pc.mry.data(),
         *__restrict mrz = pc.mrz.data();
  double *__restrict rdx = pc.rdx.data(), *__restrict rdy = pc.rdy.data(),
         *__restrict rdz = pc.rdz.data();
  double *__restrict nox = pc.nox.data(), *__restrict noy = pc.noy.data(),
         *__restrict noz = pc.noz.data();
  const SlotLaw law = pc.law;
  double* __restrict overlap_out = pc.overlap.data();
  double *__restrict fx = pc.fx.data(), *__restrict fy = pc.fy.data(), *__restrict fz = pc.fz.data();
  double *__restrict mx_out = pc.mx.data(), *__restrict my_out = pc.my.data(),
         *__restrict mz_out = pc.mz.data();
  for (std::size_t first = slots.begin; first < slots.end; first += block) {
    const std::size_t last = std::min(slots.end, first + block);
    double viscous = 0.0, friction_loss = 0.0, rolling_loss = 0.0;
    double stress_x = 0.0, stress_y = 0.0, stress_z = 0.0, stiff_x = 0.0, stiff_y = 0.0,
           stiff_z = 0.0;
    if (prefetch)
      prefetch_farthest_partners<a_members>(pc, p.size(), a_values,
                                            as_size(a[first]) + kPrefetchAhead,
                                            as_size(a[last - 1]) + 1 + kPrefetchAhead);
    if constexpr (kSortedGatherPermutes) gather_sorted(a, first, last, p.size(), a_values, a_end);
#pragma omp simd reduction(+ : viscous, friction_loss, rolling_loss, stress_x, stress_y, \
                               stress_z, stiff_x, stiff_y, stiff_z)
    for (std::size_t c = first; c < last; ++c) {
      const AEnd i = kSortedGatherPermutes ? static_cast<AEnd>(c - first) : static_cast<AEnd>(a[c]);
      const Index j = b[c];
      const double ra = AllAlike ? alike.radius : radius_a[i], rb = AllAlike ? alike.radius : radius[j];
      const double kn_c = AllAlike ? alike.kn : kn[c], cn_c = AllAlike ? alike.cn : cn[c];
      double dx = x[j] - xa[i], dy = y[j] - ya[i], dz = z[j] - za[i];
      if constexpr (Periodic) {
        dx += static_cast<double>(sxs[c]) * box_x;
        dy += static_cast<double>(sys[c]) * box_y;
        dz += static_cast<double>(szs[c]) * box_z;
      }
      const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double inv = 1.0 / distance;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
      const double overlap = ra + rb - distance;
      // Branch lengths from each centre to the contact point.
      const double la = ra - 0.5 * overlap, lb = rb - 0.5 * overlap;
      // Contact-point velocities: v_a + w_a x (la n) and v_b + w_b x (-lb n).
      const double cax = wya[i] * nz - wza[i] * ny, cay = wza[i] * nx - wxa[i] * nz,
                   caz = wxa[i] * ny - wya[i] * nx;
      const double cbx = wy[j] * nz - wz[j] * ny, cby = wz[j] * nx - wx[j] * nz,
                   cbz = wx[j] * ny - wy[j] * nx;
      double vrx = (vx[j] - lb * cbx) - (vxa[i] + la * cax);
      double vry = (vy[j] - lb * cby) - (vya[i] + la * cay);
      double vrz = (vz[j] - lb * cbz) - (vza[i] + la * caz);
      // The affine field's velocity difference across the branch.
      const double affine_x = Periodic ? rate_x * dx : 0.0, affine_y = Periodic ? rate_y * dy : 0.0,
                   affine_z = Periodic ? rate_z * dz : 0.0;
      if constexpr (Periodic) {
        vrx += affine_x;
        vry += affine_y;
        vrz += affine_z;
      }
      const double spin_n = (wxa[i] + wx[j]) * nx + (wya[i] + wy[j]) * ny + (wza[i] + wz[j]) * nz;
      double tfx = ftx[c], tfy = fty[c], tfz = ftz[c];  // the stored force, turned
      if constexpr (kScGeom) {
        // Yade's incident velocity, alpha (v_b - v_a) + w_b x (-r_b n) - w_a x (r_a n),
        // in its order of operations.
        const double alpha = (ra + rb) / (ra + rb - overlap);
        const double sbx = -rb * nx, sby = -rb * ny, sbz = -rb * nz;
        const double sax = ra * nx, say = ra * ny, saz = ra * nz;
        const double relx = Periodic ? (vx[j] - vxa[i]) + affine_x : vx[j] - vxa[i];
        const double rely = Periodic ? (vy[j] - vya[i]) + affine_y : vy[j] - vya[i];
        const double relz = Periodic ? (vz[j] - vza[i]) + affine_z : vz[j] - vza[i];
        vrx = relx * alpha + (wy[j] * sbz - wz[j] * sby) - (wya[i] * saz - wza[i] * say);
        vry = rely * alpha + (wz[j] * sbx - wx[j] * sbz) - (wza[i] * sax - wxa[i] * saz);
        vrz = relz * alpha + (wx[j] * sby - wy[j] * sbx) - (wxa[i] * say - wya[i] * sax);
        const double n0x = nox[c], n0y = noy[c], n0z = noz[c];  // last step's normal
        const double angle =
            dt * 0.5 * (n0x * (wxa[i] + wx[j]) + n0y * (wya[i] + wy[j]) + n0z * (wza[i] + wz[j]));
        const Turned t = scgeom_turn(tfx, tfy, tfz, n0y * nz - n0z * ny, n0z * nx - n0x * nz,
                                     n0x * ny - n0y * nx, angle * n0x, angle * n0y, angle * n0z);
        tfx = t.x;
        tfy = t.y;
        tfz = t.z;
        nox[c] = nx;
        noy[c] = ny;
        noz[c] = nz;
      }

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
        // The last step's dashpot force over its c_n (at the last overlap).
        viscous += dashpot_work(dashpot[c], inverse(damping_now(law, cn_c, before)), f.vn) +
                   2.0 * h.tangential_viscous;
        friction_loss += f.friction * inverse(kt_c);
      } else {
        kt_c = kt_per_kn * kn_c;
        const double cn_v =
            Law == LawKind::yade_linear ? cn_c * ((ra + rb) / (ra + rb - overlap)) : cn_c;
        f = contact_force<kScGeom>(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, kn_c, kt_c, cn_v,
                                   friction, dt, tfx, tfy, tfz);
        viscous += dashpot_work(dashpot[c], AllAlike ? inv_cn : inverse(cn_c), f.vn);
        // Alike slots share k_t: divided once per block.
        friction_loss += AllAlike ? f.friction : f.friction * inverse(kt_c);
      }
      if constexpr (Rolling) {
        const double r_star = ra * rb / (ra + rb);
        const RollingTorque m = rolling_torque(
            nx, ny, nz, wxa[i] - wx[j], wya[i] - wy[j], wza[i] - wz[j], spin_n, kt_c, r_star,
            rolling_inertia(p.density, ra, rb), f.fn, law.rolling_friction, law.rolling_damping,
            dt, mrx[c], mry[c], mrz[c], rdx[c], rdy[c], rdz[c]);
        mrx[c] = m.mx;
        mry[c] = m.my;
        mrz[c] = m.mz;
        rdx[c] = m.dx;
        rdy[c] = m.dy;
        rdz[c] = m.dz;
        rolling_loss += m.plastic + m.viscous * dt;
      }
      if constexpr (Periodic) {
        // Love-Weber's f_k d_k, and the stress's effective stiffness against
        // an affine strain of axis k, |d|^2 n_k^2 ((k_n - k_t + w c_n) n_k^2 +
        // k_t): the springs' and, weighted by w (1/dt when the servo counts
        // them), the dashpots' (periodic_cell.hpp).
        const double touching = overlap > 0.0 ? 1.0 : 0.0;
        const double kn_now = kHertz ? 1.5 * kn_c * std::sqrt(std::max(overlap, 0.0)) : kn_c;
        const double cn_now = kHertz ? damping_now(law, cn_c, overlap) : cn_c;
        const double d2 = touching * (distance * distance);
        const double qx = nx * nx, qy = ny * ny, qz = nz * nz;
        const double spread = kn_now - kt_c + dashpot_weight * cn_now;
        stress_x += f.fx * dx;
        stress_y += f.fy * dy;
        stress_z += f.fz * dz;
        stiff_x += d2 * qx * (spread * qx + kt_c);
        stiff_y += d2 * qy * (spread * qy + kt_c);
        stiff_z += d2 * qz * (spread * qz + kt_c);
      }
      ftx[c] = f.ftx;
      fty[c] = f.fty;
      ftz[c] = f.ftz;
      overlap_out[c] = overlap;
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
    if constexpr (Periodic) {
      double* out = sums.stress + kStressSums * (first / block);
      const double block_sums[kStressSums] = {stress_x, stress_y, stress_z,
                                              stiff_x,  stiff_y,  stiff_z};
      std::copy(block_sums, block_sums + kStressSums, out);
    }
  }
}

// The pair loop for these slots, with the template arguments the slots ask for.
void pair_loop(PairContacts& pc, const Particles& p, double friction, double dt, ItemRange slots,
               bool prefetch, const PairLoopSums& sums, const PeriodicImages& images) {
  const auto pick_images = [&]<LawKind Law, bool Rolling>() {
    return pc.periodic
               ? (pc.alike ? pair_forces<true, Law, Rolling, true>
                           : pair_forces<false, Law, Rolling, true>)
               : (pc.alike ? pair_forces<true, Law, Rolling, false>
                           : pair_forces<false, Law, Rolling, false>);
  };
  const auto pick = [&]<LawKind Law>() {
    return pc.law.rolling() ? pick_images.template operator()<Law, true>()
                            : pick_images.template operator()<Law, false>();
  };
  const auto loop = pc.law.hertz_mindlin ? pick.template operator()<LawKind::hertz_mindlin>()
                    : pc.law.yade_shear   ? pick.template operator()<LawKind::yade_scgeom>()
                    : pc.law.yade_dashpot ? pick.template operator()<LawKind::yade_linear>()
                                          : pick.template operator()<LawKind::linear>();
  loop(pc, p, friction, dt, slots, prefetch, sums, images);
}

}  // namespace

// The same loop built with hardware gathers (pair_loop_gathers.cpp).
void pair_loop_with_gathers(PairContacts& pc, const Particles& p, double friction, double dt,
                            ItemRange slots, bool prefetch, const PairLoopSums& sums,
                            const PeriodicImages& images);

}  // namespace vt
