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

// An array of the state only some laws have: sized with the slots, or freed.
template <class T>
void size_or_free(AlignedVector<T>& v, bool kept, std::size_t n) {
  if (kept)
    v.resize(n, T{});
  else
    v = AlignedVector<T>();
}

}  // namespace

void PairContacts::resize(std::size_t n) {
  a.resize(n);
  b.resize(n);
  size_constants(kn, cn, n, alike);
  for (auto* v : {&ftx, &fty, &ftz, &overlap, &fx, &fy, &fz, &mx, &my, &mz}) v->resize(n, 0.0);
  dashpot.resize(n, 0.0f);
  for (auto* v : {&tdx, &tdy, &tdz}) size_or_free(*v, law.hertz_mindlin, n);
  for (auto* v : {&mrx, &mry, &mrz, &rdx, &rdy, &rdz}) size_or_free(*v, law.rolling(), n);
  for (auto* v : {&nox, &noy, &noz}) size_or_free(*v, law.yade_shear, n);
  for (auto* v : {&sx, &sy, &sz}) size_or_free(*v, periodic, n);
}

void WallContacts::resize(std::size_t n) {
  particle.resize(n);
  wall.resize(n);
  size_constants(kn, cn, n, alike);
  for (auto* v : {&ftx, &fty, &ftz, &overlap, &normal_force, &fx, &fy, &fz, &mx, &my, &mz})
    v->resize(n, 0.0);
  dashpot.resize(n, 0.0f);
  for (auto* v : {&tdx, &tdy, &tdz}) size_or_free(*v, law.hertz_mindlin, n);
  for (auto* v : {&mrx, &mry, &mrz, &rdx, &rdy, &rdz}) size_or_free(*v, law.rolling(), n);
}

}  // namespace vt
