#include "vibrotriax/contact_kernel.hpp"

#include <cmath>

namespace vt {

namespace {

// Everything the pair and wall slots share once the geometry is known: the
// relative velocity at the contact point of "b" with respect to "a", the
// unit normal n from a to b, the overlap. Written as straight-line scalar
// code with selects instead of branches, so the compiler vectorises the
// loops that call it.
struct TangentialUpdate {
  double ftx, fty, ftz, fn;
};

inline TangentialUpdate contact_force(double nx, double ny, double nz, double overlap,
                                      double vrx, double vry, double vrz, double spin_n,
                                      double kn, double kt, double cn, double friction,
                                      double dt, double ftx, double fty, double ftz) {
  const double vn = vrx * nx + vry * ny + vrz * nz;     // positive when separating
  const double fn = kn * overlap - cn * vn;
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
  // Coulomb: scale back onto mu |F_n| when exceeded.
  const double ft_sq = ftx * ftx + fty * fty + ftz * ftz;
  const double limit = friction * std::abs(fn);
  const double scale = ft_sq > limit * limit ? limit / std::sqrt(ft_sq) : 1.0;
  const double touching = overlap > 0.0 ? 1.0 : 0.0;
  // Multiplying by the mask (not branching) also drops the state of open slots.
  return {ftx * scale * touching, fty * scale * touching, ftz * scale * touching,
          fn * touching};
}

}  // namespace

void compute_pair_forces(PairContacts& pc, const Particles& p, double friction, double dt) {
  const Index* __restrict a = pc.a.data();
  const Index* __restrict b = pc.b.data();
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data();
  const double *__restrict wx = p.wx.data(), *__restrict wy = p.wy.data(),
               *__restrict wz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  const std::size_t n = pc.size();

#pragma omp parallel for simd schedule(static)
  for (std::size_t c = 0; c < n; ++c) {
    const Index i = a[c], j = b[c];
    const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
    const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv = 1.0 / distance;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
    const double overlap = radius[i] + radius[j] - distance;
    // Branch lengths from each centre to the contact point.
    const double la = radius[i] - 0.5 * overlap, lb = radius[j] - 0.5 * overlap;
    // Contact-point velocities: v_a + w_a x (la n) and v_b + w_b x (-lb n).
    const double cax = wy[i] * nz - wz[i] * ny, cay = wz[i] * nx - wx[i] * nz,
                 caz = wx[i] * ny - wy[i] * nx;
    const double cbx = wy[j] * nz - wz[j] * ny, cby = wz[j] * nx - wx[j] * nz,
                 cbz = wx[j] * ny - wy[j] * nx;
    const double vrx = (vx[j] - lb * cbx) - (vx[i] + la * cax);
    const double vry = (vy[j] - lb * cby) - (vy[i] + la * cay);
    const double vrz = (vz[j] - lb * cbz) - (vz[i] + la * caz);
    const double spin_n = (wx[i] + wx[j]) * nx + (wy[i] + wy[j]) * ny + (wz[i] + wz[j]) * nz;

    const TangentialUpdate f =
        contact_force(nx, ny, nz, overlap, vrx, vry, vrz, spin_n, pc.kn[c], pc.kt[c], pc.cn[c],
                      friction, dt, pc.ftx[c], pc.fty[c], pc.ftz[c]);
    pc.ftx[c] = f.ftx;
    pc.fty[c] = f.fty;
    pc.ftz[c] = f.ftz;
    pc.overlap[c] = overlap;
    pc.normal_force[c] = f.fn;
    pc.fx[c] = f.fn * nx + f.ftx;
    pc.fy[c] = f.fn * ny + f.fty;
    pc.fz[c] = f.fn * nz + f.ftz;
    // Torques from the branch vectors: only F_t has a moment; on a the force
    // is -F at la n, on b it is F at -lb n, both giving -l (n x F_t).
    const double mx = ny * f.ftz - nz * f.fty, my = nz * f.ftx - nx * f.ftz,
                 mz = nx * f.fty - ny * f.ftx;
    pc.tax[c] = -la * mx;
    pc.tay[c] = -la * my;
    pc.taz[c] = -la * mz;
    pc.tbx[c] = -lb * mx;
    pc.tby[c] = -lb * my;
    pc.tbz[c] = -lb * mz;
  }
}

void compute_wall_forces(WallContacts& wc, const Particles& p, Cell& cell, double friction,
                         double dt) {
  const double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
  const std::size_t n = wc.size();
  for (Wall& w : cell.walls) w.normal_force = w.stiffness = w.damping = 0.0;

  // Few slots (the sample's surface), and each adds into its wall: a serial
  // loop in slot order keeps the wall sums deterministic.
  for (std::size_t c = 0; c < n; ++c) {
    const Index i = wc.particle[c];
    const int w = wc.wall[c];
    const int k = Cell::axis_of(w);
    const double sign = Cell::inward_sign(w);       // n from the wall to the sphere
    Wall& wall = cell.walls[w];
    const double distance = sign * (pos[k][i] - wall.position);
    const double overlap = p.radius[i] - distance;
    const double l = p.radius[i] - 0.5 * overlap;
    double n3[3] = {0.0, 0.0, 0.0};
    n3[k] = sign;
    // Sphere contact-point velocity v + w x (-l n) minus the wall's velocity.
    const double cx = p.wy[i] * n3[2] - p.wz[i] * n3[1];
    const double cy = p.wz[i] * n3[0] - p.wx[i] * n3[2];
    const double cz = p.wx[i] * n3[1] - p.wy[i] * n3[0];
    double vr[3] = {p.vx[i] - l * cx, p.vy[i] - l * cy, p.vz[i] - l * cz};
    vr[k] -= wall.velocity;
    const double spin_n = p.wx[i] * n3[0] + p.wy[i] * n3[1] + p.wz[i] * n3[2];

    const TangentialUpdate f =
        contact_force(n3[0], n3[1], n3[2], overlap, vr[0], vr[1], vr[2], spin_n, wc.kn[c],
                      wc.kt[c], wc.cn[c], friction, dt, wc.ftx[c], wc.fty[c], wc.ftz[c]);
    wc.ftx[c] = f.ftx;
    wc.fty[c] = f.fty;
    wc.ftz[c] = f.ftz;
    wc.overlap[c] = overlap;
    wc.normal_force[c] = f.fn;
    wc.fx[c] = f.fn * n3[0] + f.ftx;
    wc.fy[c] = f.fn * n3[1] + f.fty;
    wc.fz[c] = f.fn * n3[2] + f.ftz;
    const double mx = n3[1] * f.ftz - n3[2] * f.fty, my = n3[2] * f.ftx - n3[0] * f.ftz,
                 mz = n3[0] * f.fty - n3[1] * f.ftx;
    wc.tx[c] = -l * mx;
    wc.ty[c] = -l * my;
    wc.tz[c] = -l * mz;
    if (overlap > 0.0) {
      wall.normal_force += f.fn;
      wall.stiffness += wc.kn[c];
      wall.damping += wc.cn[c];
    }
  }
}

}  // namespace vt
