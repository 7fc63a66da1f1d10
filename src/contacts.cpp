#include "vibrotriax/contacts.hpp"

namespace vt {

void PairContacts::resize(std::size_t n) {
  a.resize(n);
  b.resize(n);
  for (auto* v : {&kn, &cn, &ftx, &fty, &ftz, &overlap, &fx, &fy, &fz, &mx, &my, &mz})
    v->resize(n, 0.0);
}

void WallContacts::resize(std::size_t n) {
  particle.resize(n);
  wall.resize(n);
  for (auto* v : {&kn, &cn, &ftx, &fty, &ftz, &overlap, &normal_force, &fx, &fy, &fz,
                  &mx, &my, &mz})
    v->resize(n, 0.0);
}

}  // namespace vt
