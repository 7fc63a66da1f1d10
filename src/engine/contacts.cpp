#include "engine/contacts.hpp"

namespace vt {

namespace {

void size_constants(AlignedVector<double>& kn, AlignedVector<double>& cn, std::size_t n,
                    const std::optional<AlikeConstants>& alike) {
  if (alike) {
    kn = AlignedVector<double>();  // frees them
    cn = AlignedVector<double>();
  } else {
    kn.resize(n, 0.0);
    cn.resize(n, 0.0);
  }
}

}  // namespace

void PairContacts::resize(std::size_t n) {
  a.resize(n);
  b.resize(n);
  size_constants(kn, cn, n, alike);
  for (auto* v : {&ftx, &fty, &ftz, &overlap, &fx, &fy, &fz, &mx, &my, &mz}) v->resize(n, 0.0);
  dashpot.resize(n, 0.0f);
}

void WallContacts::resize(std::size_t n) {
  particle.resize(n);
  wall.resize(n);
  size_constants(kn, cn, n, alike);
  for (auto* v : {&ftx, &fty, &ftz, &overlap, &normal_force, &fx, &fy, &fz, &mx, &my, &mz})
    v->resize(n, 0.0);
  dashpot.resize(n, 0.0f);
}

}  // namespace vt
