// The resolved run configuration: every parameter of docs/model.md, in SI units,
// with the reference experiment's values as defaults.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "config/choices.hpp"

namespace vt {

// A length a config may leave to the specimen: "auto" in TOML. Reads as its
// value where a number is expected (then meaningless when automatic).
struct LengthOrAuto {
  double value = 0.0;
  bool automatic = false;
  LengthOrAuto(double v = 0.0) : value(v) {}  // NOLINT: a number is a length
  LengthOrAuto& operator=(double v) {
    value = v;
    automatic = false;
    return *this;
  }
  operator double() const { return value; }  // NOLINT: so is a length
  bool operator==(const LengthOrAuto&) const = default;
  bool operator==(double v) const { return !automatic && value == v; }
};

// One stage of a test program ([[stage]] in TOML): its kind and the keys
// it sets, by their names in the stage ("amplitude"), with their values as
// TOML text. They override the sections' keys for this stage alone
// (config/test_program.hpp says which a kind takes).
struct StageSpec {
  struct Key {
    std::string name, value;
    std::string where;  // "file.toml:14", "--set stage.3.amplitude=1": for messages
    bool operator==(const Key& other) const { return name == other.name && value == other.value; }
  };
  StageKind kind = StageKind::compaction;
  std::vector<Key> keys;  // by name, so that a config compares equal however it was given
  std::string where;      // where the stage was given ("file.toml:12")
  bool operator==(const StageSpec& other) const {
    return kind == other.kind && keys == other.keys;
  }
};

struct Config {
  struct Particles {
    std::int64_t count = 1200;
    double radius = 0.01;               // m, of every sphere with size_distribution "mono"
    // "mono" (radius), "uniform" (diameters uniform by mass between 2
    // radius_min and 2 radius_max) or "gradation" (gradation_file: percent
    // passing by mass against diameter, as a sieve analysis gives it).
    SizeDistribution size_distribution = SizeDistribution::mono;
    double radius_min = 0.0, radius_max = 0.0;  // m
    std::string gradation_file;
    double density = 1000.0;            // kg/m^3
    double young = 1e8;                 // Pa, normal modulus E_N
    double tangential_ratio = 0.3;      // E_T / E_N
    double damping_ratio = 0.3;         // beta_n
    double friction = 0.3;              // mu in shear and vibration
    double compaction_friction = 0.0;   // mu_0 in compaction
    std::string initial_file;           // CSV of x,y,z,r rows; empty: random cloud
    // "linear": the normal dashpot acts on v_n (docs/model.md section 2); "yade": on
    // v_n (R_a + R_b) / (R_a + R_b - u_n), as Yade's ScGeom::getIncidentVel
    // does by default (avoidGranularRatcheting; 2r / (2r - u_n) at a wall).
    Dashpot dashpot = Dashpot::linear;
    // "contact_point": the tangential increment from the contact point's
    // velocity, the stored force projected onto the new contact plane and
    // turned by the pair's spin; "yade": Yade's ScGeom, the increment from
    // alpha (v_b - v_a) and the spins at the full radii, the force turned
    // about n_old x n and the old normal, never projected (needs dashpot
    // "yade": the two are one Yade function).
    ShearGeometry shear_geometry = ShearGeometry::contact_point;
    // "linear": the study's spring-dashpot; "hertz_mindlin": Hertz normal
    // force, Mindlin's no-slip tangential stiffness (the stored force
    // rescaled on unloading unless mindlin_rescale is false), damping from
    // the restitution coefficient (docs/model.md section 2.2).
    ContactLaw contact_law = ContactLaw::linear;
    double poisson = 0.3;               // Poisson ratio nu of the spheres (Hertz-Mindlin)
    // The coefficient of restitution e of a normal impact; 0: from
    // damping_ratio (one or the other, never both).
    double restitution = 0.0;
    bool mindlin_rescale = true;
    // Rolling resistance (docs/model.md section 2.3): mu_r, 0 for none, and
    // the viscous part's damping ratio.
    double rolling_friction = 0.0;
    double rolling_damping = 0.0;
    bool operator==(const Particles&) const = default;
  } particles;

  struct Cell {
    // "walls": six servo-controlled walls; "periodic": a periodic box whose
    // faces the same servo and strains drive (docs/model.md section 8).
    Boundary boundary = Boundary::walls;
    // m, initial cube side L0; "auto": the one that holds the cloud at the
    // reference's initial solid fraction (docs/model.md section 7).
    LengthOrAuto size = 0.3;
    double wall_friction = 0.0;
    // "wall": wall_friction in every stage; "yade": the smaller of it and
    // the stage's sphere friction (compaction_friction, then friction), as
    // Yade's contacts take the smaller of their materials' angles.
    WallFrictionRule wall_friction_rule = WallFrictionRule::wall;
    double wall_young = 1e8;            // Pa
    double wall_poisson = 0.3;          // Poisson ratio of the walls (Hertz-Mindlin)
    bool operator==(const Cell&) const = default;
  } cell;

  struct Compaction {
    double pressure = 40e3;             // Pa, confining stress P (all stages)
    double stress_tolerance = 1e-3;     // |sigma_i - P| / P on every axis
    double unbalanced_tolerance = 0.01;
    double max_time = 5.0;              // s of simulated time before giving up
    double max_velocity = 0.0;          // m/s, the servo's limit here; 0: servo.max_velocity
    // A Yade script's second cap: from the step at which every axis is
    // within approach_within P of P, the limit is approach_max_velocity
    // (0: no second cap), to the end of the compaction.
    double approach_max_velocity = 0.0;  // m/s
    double approach_within = 0.1;       // of P
    bool operator==(const Compaction&) const = default;
  } compaction;

  // Stress-controlled walls (docs/model.md section 4). Yade's rule with the dashpots counted in
  // the effective stiffness and the velocity limit on the filtered motion.
  struct Servo {
    double stress_damping = 0.25;       // T = (1 - stress_damping) delta + memory T_prev
    double memory = 0.8;
    double max_velocity = 1.0;          // m/s, the velocity limit (each stage may set its own)
    bool count_dashpots = true;         // K_eff = K_w + C_w / dt
    // "after_filter": the limit applies to the filtered translation (ours);
    // "before_filter": to the raw correction, per axis 3 l_k / (l_x + l_y +
    // l_z) times the limit, the filtered motion unlimited (Yade's
    // TriaxialStressController: up to 3.75 times the limit in steady motion).
    ServoLimit limit = ServoLimit::after_filter;
    // Steps between refreshes of the wall stiffness the servo divides by
    // (Yade's stiffnessUpdateInterval, 10 there; every step also in the
    // first 100, as Yade does); 1: every step.
    std::int64_t stiffness_interval = 1;
    // The strain-controlled walls (shear, vibration): "exact", l(t + dt) =
    // l(t) exp(-strain over the step); "yade", l(t + dt) = l(t) (1 - strain),
    // each wall at half the rate times the length, as Yade moves them.
    StrainRule strain_rule = StrainRule::exact;
    // Periodic cell: a cap on the stress-controlled axes' strain rate |L_kk|,
    // 1/s, besides the faces' velocity limit; 0: that limit alone.
    double max_strain_rate = 0.0;
    bool operator==(const Servo&) const = default;
  } servo;

  struct Integrator {
    double dt_fraction = 0.5;           // dt = f dt_cr
    double local_damping = 0.2;         // Cundall non-viscous damping d
    // Verlet skin, in units of the smallest radius: few slots that are not
    // contacts, against a rebuild every few hundred steps (perf/README.md,
    // "Measured choices").
    double skin = 0.1;
    std::int64_t reorder_every = 20;    // neighbour builds between spatial reorderings; 0: never
    bool operator==(const Integrator&) const = default;
  } integrator;

  struct Shear {
    double inertial_number = 3.16e-5;   // I = eps_dot (2 r) / sqrt(P / rho)
    double axial_strain = 0.02;         // |eps_z| at point A
    double max_velocity = 0.0;          // m/s, the lateral servo's limit; 0: servo.max_velocity
    bool operator==(const Shear&) const = default;
  } shear;

  struct Vibration {
    bool enabled = true;
    double amplitude = 0.735;           // 1/s, A_v
    double frequency = 125.0;           // Hz, f_v
    double duration = 0.4;              // s
    double window_periods = 10.0;       // moving-window length for point B
    double strain_damping = 0.0;        // Yade's first-order lag; 0 = exact
    Axis axis = Axis::z;                // the wall pair that vibrates
    // "strain_rate": eps_dot = A_v sin(2 pi f_v t) on `axis` (docs/model.md section 5);
    // "axial_stress": sigma_z = sigma_z,A + stress_amplitude sin(2 pi f_v t);
    // "pulse": the strain-rate law for its first period, then the pair held
    // (the ring-down `vibrotriax modes` reads).
    VibrationMode mode = VibrationMode::strain_rate;
    double stress_amplitude = 0.0;      // Pa
    double max_velocity = 0.0;          // m/s, the servo's limit here; 0: servo.max_velocity
    bool operator==(const Vibration&) const = default;
  } vibration;

  struct Output {
    std::int64_t sample_every = 0;      // steps; 0: about 20 samples per period
    double log_interval = 5.0;          // s of wall time between plain log lines
    // ParaView snapshots (DIR/snapshots.h5 + .xdmf): every N steps (0: off),
    // at each stage end, and optionally with the contact network.
    std::int64_t snapshot_every = 0;
    bool snapshot_stage_ends = false;
    bool snapshot_contacts = false;
    bool operator==(const Output&) const = default;
  } output;

  struct Random {
    std::int64_t seed = 1;
    bool operator==(const Random&) const = default;
  } random;

  // The test program, in order; empty: the reference's compaction, shear
  // to point A and vibration (or shear past A) of the sections' keys.
  std::vector<StageSpec> stages;

  // Exact, field by field: a config read back from to_toml must compare equal.
  bool operator==(const Config&) const = default;
};

// Bad input: the message names the key (and the file and line where known).
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads a TOML file, applies `key=value` overrides (values in TOML syntax,
// bare strings allowed), validates, and returns the resolved config.
// Throws ConfigError on an unknown key, a wrong type or an invalid value.
// What only the specimen can tell (its files, whether it fits its cell) is
// checked by setup/specimen_checks.hpp: load_run_config reads and checks both.
Config load_config(const std::string& path, const std::vector<std::string>& overrides = {});

// The same from TOML text (for tests and for configs stored in outputs).
Config parse_config(const std::string& toml_text, const std::string& source_name,
                    const std::vector<std::string>& overrides = {});

// The checks of keys against each other (a window that fits the vibration,
// an axis the mode can drive, ...), as the functions above apply them.
void validate(const Config& config);

// One key set to a value in TOML syntax (a bare word is a string), as
// `--set key=value` does; `where` begins its error messages ("--set ...",
// "sweep.toml:4: sweep.grid").
struct Setting {
  std::string key, value, where;
};

// `base` with the settings applied in order, checked and validated as a
// config with those `--set` overrides would be: the same messages.
Config apply_settings(const Config& base, const std::vector<Setting>& settings);

// The resolved config as TOML, every key present, with units as comments.
std::string to_toml(const Config& config);

// Every key with its value as TOML text, in registry order (for diffs).
std::vector<std::pair<std::string, std::string>> key_values(const Config& config);

// The keys whose values differ between two configs, in key order, with
// both values ("(not set)" for a stage's key only one of them has).
struct KeyDifference {
  std::string key, before, after;
};
std::vector<KeyDifference> key_differences(const Config& before, const Config& after);

// One line per key: `key = value  [unit]  description`, for --dry-run and docs.
std::string describe(const Config& config);

// Every key as a Markdown table: key, default, unit, the values it takes and
// what it means (`vibrotriax keys --markdown`, docs/configuration.md).
std::string keys_markdown();

}  // namespace vt
