// The keys that name one of a few choices, as enum classes, each with the
// names TOML uses for it in the enum's order. A name is parsed once, where
// its key is read (an unknown one is refused there, with the key, the file
// and the line); everywhere else the choice is compared as a value.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace vt {

enum class SizeDistribution { mono, uniform, gradation };
// The normal dashpot on v_n (docs/model.md section 2), or Yade's on
// v_n (R_a + R_b) / (R_a + R_b - u_n).
enum class Dashpot { linear, yade };
// The tangential spring's kinematics (docs/model.md section 2.1): the
// contact point's velocity and the stored force projected onto the new
// contact plane, or Yade's ScGeom (its shear increment with
// avoidGranularRatcheting and its first-order rotation, unprojected).
enum class ShearGeometry { contact_point, yade };
// The servo's velocity limit on the filtered motion, or (Yade's) on the raw
// correction.
enum class ServoLimit { after_filter, before_filter };
// How a strain-controlled wall pair moves: the length changed by the exact
// exponential of the step's strain, or (Yade's TriaxialStressController) by
// the rate times the length at the step's start, forward Euler.
enum class StrainRule { exact, yade };
// The friction of a sphere-wall contact: the wall's own coefficient in
// every stage, or (Yade's Ip2, updated by setContactFriction) the smaller
// of it and the spheres' coefficient of the stage.
enum class WallFrictionRule { wall, yade };
// A coordinate axis; its value is the axis' index.
enum class Axis { x, y, z };
enum class VibrationMode { strain_rate, axial_stress, pulse };
// The contact law (docs/model.md section 2): the linear spring-dashpot of
// the study, or Hertz-Mindlin with restitution damping.
enum class ContactLaw { linear, hertz_mindlin };
// The specimen's boundary: six walls, or a periodic cell (docs/model.md section 8).
enum class Boundary { walls, periodic };
// The kinds of stage a test program is made of (docs/model.md section 5.4).
enum class StageKind { compaction, shear, vibration, rest };

template <class T>
struct ChoiceNames;
template <>
struct ChoiceNames<SizeDistribution> {
  static constexpr std::array<std::string_view, 3> names{"mono", "uniform", "gradation"};
};
template <>
struct ChoiceNames<Dashpot> {
  static constexpr std::array<std::string_view, 2> names{"linear", "yade"};
};
template <>
struct ChoiceNames<ShearGeometry> {
  static constexpr std::array<std::string_view, 2> names{"contact_point", "yade"};
};
template <>
struct ChoiceNames<ServoLimit> {
  static constexpr std::array<std::string_view, 2> names{"after_filter", "before_filter"};
};
template <>
struct ChoiceNames<StrainRule> {
  static constexpr std::array<std::string_view, 2> names{"exact", "yade"};
};
template <>
struct ChoiceNames<WallFrictionRule> {
  static constexpr std::array<std::string_view, 2> names{"wall", "yade"};
};
template <>
struct ChoiceNames<Axis> {
  static constexpr std::array<std::string_view, 3> names{"x", "y", "z"};
};
template <>
struct ChoiceNames<VibrationMode> {
  static constexpr std::array<std::string_view, 3> names{"strain_rate", "axial_stress", "pulse"};
};
template <>
struct ChoiceNames<Boundary> {
  static constexpr std::array<std::string_view, 2> names{"walls", "periodic"};
};
template <>
struct ChoiceNames<ContactLaw> {
  static constexpr std::array<std::string_view, 2> names{"linear", "hertz_mindlin"};
};

template <>
struct ChoiceNames<StageKind> {
  static constexpr std::array<std::string_view, 4> names{"compaction", "shear", "vibration",
                                                         "rest"};
};

// An enum class with names.
template <class T>
concept Choice = requires { ChoiceNames<T>::names; };

template <Choice C>
constexpr std::string_view name_of(C choice) {
  return ChoiceNames<C>::names[static_cast<std::size_t>(choice)];
}

template <Choice C>
constexpr std::optional<C> choice_named(std::string_view name) {
  for (std::size_t k = 0; k < ChoiceNames<C>::names.size(); ++k)
    if (ChoiceNames<C>::names[k] == name) return static_cast<C>(k);
  return std::nullopt;
}

// The names for a message: "\"x\", \"y\" or \"z\"".
template <Choice C>
std::string choice_list() {
  const auto& names = ChoiceNames<C>::names;
  std::string text;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) text += k + 1 == names.size() ? " or " : ", ";
    text += '"' + std::string(names[k]) + '"';
  }
  return text;
}

constexpr int axis_index(Axis axis) { return static_cast<int>(axis); }

}  // namespace vt
