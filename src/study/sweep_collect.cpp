#include "study/sweep_collect.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "config/key_registry.hpp"
#include "config/test_program.hpp"
#include "io/atomic_file.hpp"
#include "io/hdf5_archive.hpp"
#include "io/json.hpp"
#include "run/modes.hpp"
#include "study/sweep_layout.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

// The number at a dotted path of summary.json ("vibration_variables.velocity").
// A required one throws JsonError when missing; the others are NaN then
// (absent from summaries of an older version: NaN, not a made-up 0).
double summary_number(const Json& summary, std::string_view dotted, bool required) {
  const Json* node = &summary;
  for (std::size_t start = 0; start <= dotted.size();) {
    const std::size_t end = std::min(dotted.find('.', start), dotted.size());
    const std::string key(dotted.substr(start, end - start));
    if (!node->is_object() || !node->contains(key)) {
      if (required) throw JsonError("no '" + std::string(dotted) + "'");
      return NAN;
    }
    node = &(*node)[key];
    start = end + 1;
  }
  if (node->is_number()) return node->get<double>();
  if (node->is_null()) return NAN;  // written, but without a value (a program without point B)
  if (required) throw JsonError("'" + std::string(dotted) + "' is not a number");
  return NAN;
}

struct TableColumn {
  std::string name, unit, description;
  std::vector<double> values;
  bool integer = false;
  bool is_text = false;           // a column of strings (a varied key's) in `text`
  std::vector<std::string> text = {};
};

// The same columns as a CSV table and as a group of 1-D datasets.
std::string to_csv(const std::vector<TableColumn>& columns) {
  std::string text;
  for (std::size_t k = 0; k < columns.size(); ++k)
    text += (k == 0 ? "" : ",") + columns[k].name;
  text += "\n";
  const std::size_t rows =
      columns.empty() ? 0 : std::max(columns[0].values.size(), columns[0].text.size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      text += k == 0 ? "" : ",";
      if (columns[k].is_text) {
        text += csv_field(columns[k].text[r]);
        continue;
      }
      const double x = columns[k].values[r];
      text += columns[k].integer ? fmt::format("{}", std::llround(x)) : fmt::format("{}", x);
    }
    text += "\n";
  }
  return text;
}

void write_group(const h5::Group& file, const std::string& name,
                 const std::vector<TableColumn>& columns) {
  const auto group = file.create_group(name);
  for (const TableColumn& column : columns) {
    const h5::Meta meta{column.unit, column.description};
    if (column.is_text) {
      group.write_strings(column.name, column.text, &meta);
    } else if (column.integer) {
      const std::vector<std::int64_t> values(column.values.begin(), column.values.end());
      group.write(column.name, values, &meta);
    } else {
      group.write(column.name, column.values, &meta);
    }
  }
}

// The results of every quantity, with the accessor that reads it from a row.
struct Quantity {
  const char* name;
  const char* unit;
  const char* description;
  double SweepRow::*field;
  // Where summary.json holds it ("" for one computed here); a required one
  // makes a summary without it unreadable.
  const char* source = "";
  bool required = false;
};

const std::vector<Quantity>& quantities() {
  static const std::vector<Quantity> list = {
      {"phi_A_deg", "deg", "friction angle at point A", &SweepRow::phi_a_deg, "phi_A_deg", true},
      {"phi_B_deg", "deg", "friction angle at point B (windowed mean)",
       &SweepRow::phi_b_deg, "phi_B_deg", true},
      {"delta_phi_deg", "deg", "phi_B - phi_A", &SweepRow::delta_phi_deg, "delta_phi_deg", true},
      {"eps_v_A", "1", "volumetric strain at point A", &SweepRow::eps_v_a, "eps_v_A", true},
      {"eps_v_B", "1", "volumetric strain at point B", &SweepRow::eps_v_b, "eps_v_B", true},
      {"delta_eps_v", "1", "eps_v_B - eps_v_A", &SweepRow::delta_eps_v, "delta_eps_v", true},
      {"permanent_axial_strain", "1", "window mean of eps_z at B minus eps_z at A",
       &SweepRow::permanent_axial_strain, "permanent_axial_strain"},
      {"permanent_volumetric_strain", "1", "window mean of eps_v at B minus eps_v at A",
       &SweepRow::permanent_volumetric_strain, "permanent_volumetric_strain"},
      {"granular_temperature_A", "1", "rho <|v - v_affine|^2> / P at point A",
       &SweepRow::granular_temperature_a, "granular_temperature_A"},
      {"granular_temperature_B", "1", "the same, window mean at point B",
       &SweepRow::granular_temperature_b, "granular_temperature_B"},
      {"contact_strain_A", "1", "mean overlap / (r_a + r_b) of the touching pairs at point A",
       &SweepRow::contact_strain_a, "contact_strain_A"},
      {"strain_amplitude", "1",
       "the vibrated axis's strain amplitude: A_v / omega, or the one delivered (axial_stress)",
       &SweepRow::strain_amplitude, "vibration_variables.strain_amplitude"},
      {"velocity_scaled", "1", "peak wall velocity / sqrt(P / rho)",
       &SweepRow::velocity_scaled, "vibration_variables.velocity"},
      {"acceleration_scaled", "1", "rho d (peak wall acceleration) / P, d the mean diameter",
       &SweepRow::acceleration_scaled, "vibration_variables.acceleration"},
      {"displacement_scaled", "1", "wall displacement amplitude / d",
       &SweepRow::displacement_scaled, "vibration_variables.displacement"},
      {"strain_over_contact_strain", "1", "strain_amplitude / contact_strain_A",
       &SweepRow::strain_over_contact_strain, "vibration_variables.strain_over_contact_strain"},
      {"first_mode", "Hz", "f_1, the first axial mode at point A (vibrotriax modes)",
       &SweepRow::first_mode},
      {"frequency_over_f1", "1", "f_v / f_1", &SweepRow::frequency_over_f1},
      {"cycles", "1", "f_v x vibration.duration: the periods of vibration",
       &SweepRow::cycles, "vibration_variables.cycles"},
      {"dynamic_modulus", "Pa",
       "secant modulus of the vibrated axis, mean of the periods from the third on",
       &SweepRow::dynamic_modulus, "vibration_variables.dynamic_modulus"},
      {"loss_factor", "1", "tan of the loss angle, mean of the periods from the third on",
       &SweepRow::loss_factor, "vibration_variables.loss_factor"},
      {"mechanical_coordination_number_B", "1", "Z_m, window mean at point B",
       &SweepRow::coordination_b, "mechanical_coordination_number_B"},
      {"sliding_fraction_B", "1", "sliding fraction, window mean at point B",
       &SweepRow::sliding_fraction_b, "sliding_fraction_B"},
  };
  return list;
}

// A test program's results by stage (summary.json's `program` and
// `stages`), named "<stage>_phi_B_deg" and "<stage>_recovery_strain" with
// the stage's label's spaces as '_'; none for the reference's stages.
std::vector<std::pair<std::string, double>> stage_results(const Json& summary) {
  std::vector<std::pair<std::string, double>> results;
  if (!summary.contains("program")) return results;
  for (const Json& label : summary["program"]) {
    const Json& stage = summary["stages"][label.get<std::string>()];
    std::string name = label.get<std::string>();
    std::replace(name.begin(), name.end(), ' ', '_');
    if (stage.contains("phi_B_deg"))
      results.emplace_back(name + "_phi_B_deg", summary_number(stage, "phi_B_deg", true));
    if (stage.contains("recovery_strain"))
      results.emplace_back(name + "_recovery_strain",
                           summary_number(stage, "recovery_strain", false));
  }
  return results;
}

// A varied key's column: numbers for a number key, else its values' text.
// `stages`: the kinds of a test program's stages, in order.
TableColumn key_column(const std::string& key, std::size_t k, const std::vector<SweepCase>& cases,
                       const std::vector<StageKind>& stages) {
  using config_keys::KeyKind;
  // A test program's stage key (stage.3.amplitude) is typed as the section
  // key it sets in that stage's kind; a stage's own (periods) is a number.
  const bool stage_key = key.starts_with("stage.");
  const std::size_t stage = stage_number(key);
  const std::string section_key =
      !stage_key ? key
      : stage >= 1 && stage <= stages.size()
          ? std::string(stage_key_section_key(stages[stage - 1], key.substr(key.rfind('.') + 1)))
          : std::string();
  const KeyKind kind = section_key.empty() ? KeyKind::Number : config_keys::key_kind(section_key);
  const bool number = kind == KeyKind::Number || kind == KeyKind::Integer;
  TableColumn column{key, "", "", {}, kind == KeyKind::Integer, !number, {}};
  Config config;
  config_keys::for_each_key(config, [&](const config_keys::KeyInfo& info, auto&) {
    if (info.name == section_key) {
      column.unit = info.unit == "path" ? "" : std::string(info.unit);
      column.description = (stage_key ? key.substr(0, key.rfind('.')) + ": " : std::string()) +
                           std::string(info.description);
    }
  });
  for (const SweepCase& c : cases) {
    const std::string text = k < c.values.size() ? value_text(c.values[k].value) : "";
    if (number)
      column.values.push_back(std::strtod(text.c_str(), nullptr));
    else
      column.text.push_back(text);
  }
  return column;
}

// The varied keys and the vibration parameters of a list of cases.
std::vector<TableColumn> parameter_columns(const std::vector<std::string>& keys,
                                           const std::vector<SweepCase>& cases,
                                           const std::vector<StageKind>& stages) {
  std::vector<TableColumn> columns;
  for (std::size_t k = 0; k < keys.size(); ++k)
    columns.push_back(key_column(keys[k], k, cases, stages));
  const std::vector<TableColumn> vibration = {
      {"A_v", "1/s", "axial strain-rate amplitude", {}, false},
      {"f_v", "Hz", "vibration frequency", {}, false},
      {"A_d", "1", "strain amplitude A_v / (2 pi f_v)", {}, false},
      {"A_a", "1/s^2", "acceleration amplitude A_v 2 pi f_v", {}, false},
  };
  const std::size_t first = columns.size();
  columns.insert(columns.end(), vibration.begin(), vibration.end());
  for (const SweepCase& c : cases) {
    columns[first + 0].values.push_back(c.amplitude);
    columns[first + 1].values.push_back(c.frequency);
    columns[first + 2].values.push_back(c.strain_amplitude());
    columns[first + 3].values.push_back(c.acceleration_amplitude());
  }
  return columns;
}

// Every result as a column with a value per row: the quantities, then a
// test program's stage results (NaN in a row without one).
std::vector<TableColumn> result_columns(const std::vector<SweepRow>& rows) {
  std::vector<TableColumn> columns;
  for (const Quantity& q : quantities()) {
    TableColumn column{q.name, q.unit, q.description, {}, false};
    for (const SweepRow& row : rows) column.values.push_back(row.*q.field);
    columns.push_back(std::move(column));
  }
  std::vector<std::string> names;
  for (const SweepRow& row : rows)
    for (const auto& [name, value] : row.stage_results)
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  for (const std::string& name : names) {
    const bool angle = name.ends_with("_phi_B_deg");
    const std::string stage = name.substr(0, name.rfind(angle ? "_phi_B_deg" : "_recovery_strain"));
    TableColumn column{name, angle ? "deg" : "1",
                       angle ? "friction angle at the point B of stage " + stage
                             : "axial strain stage " + stage +
                                   " took to bring sigma_z back to A's (NaN: it never did)",
                       {}, false};
    for (const SweepRow& row : rows) {
      const auto found = std::find_if(row.stage_results.begin(), row.stage_results.end(),
                                      [&](const auto& entry) { return entry.first == name; });
      column.values.push_back(found == row.stage_results.end() ? NAN : found->second);
    }
    columns.push_back(std::move(column));
  }
  return columns;
}

std::vector<TableColumn> case_table(const std::vector<std::string>& keys,
                                    const std::vector<SweepRow>& rows,
                                    const std::vector<StageKind>& stages) {
  std::vector<SweepCase> cases;
  TableColumn index{"case", "1", "case index (DIR/case-<k>)", {}, true};
  TableColumn seed{"seed", "1", "random.seed of the packing", {}, true};
  for (const SweepRow& row : rows) {
    cases.push_back(row.c);
    index.values.push_back(row.c.index);
    seed.values.push_back(static_cast<double>(row.c.seed));
  }
  std::vector<TableColumn> columns = {index, seed};
  for (TableColumn& column : parameter_columns(keys, cases, stages))
    columns.push_back(std::move(column));
  for (TableColumn& column : result_columns(rows)) columns.push_back(std::move(column));
  TableColumn wall{"wall_seconds", "s", "wall-clock time of the case's vibration stage", {}, false};
  for (const SweepRow& row : rows) wall.values.push_back(row.wall_seconds);
  columns.push_back(std::move(wall));
  return columns;
}

// Mean and sample standard deviation over the seeds, per parameter point.
std::vector<TableColumn> stats_table(const std::vector<std::string>& keys,
                                     const std::vector<SweepRow>& rows,
                                     const std::vector<StageKind>& stages) {
  std::vector<std::vector<std::size_t>> groups;  // row indices per parameter point
  std::vector<int> value_of_group;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    auto it = std::find(value_of_group.begin(), value_of_group.end(), rows[r].c.point);
    if (it == value_of_group.end()) {
      value_of_group.push_back(rows[r].c.point);
      groups.emplace_back();
      it = value_of_group.end() - 1;
    }
    groups[static_cast<std::size_t>(it - value_of_group.begin())].push_back(r);
  }
  std::vector<SweepCase> first_of_group;
  TableColumn seeds{"seeds", "1", "number of seeds averaged", {}, true};
  for (const auto& group : groups) {
    first_of_group.push_back(rows[group.front()].c);
    seeds.values.push_back(static_cast<double>(group.size()));
  }
  std::vector<TableColumn> columns = parameter_columns(keys, first_of_group, stages);
  columns.push_back(seeds);
  for (const TableColumn& result : result_columns(rows)) {
    TableColumn mean{result.name + "_mean", result.unit,
                     "mean over the seeds of " + result.description, {}, false};
    TableColumn std_dev{result.name + "_std", result.unit,
                        "sample standard deviation over the seeds of " + result.description,
                        {}, false};
    for (const auto& group : groups) {
      double sum = 0.0;
      for (const std::size_t r : group) sum += result.values[r];
      const double m = sum / static_cast<double>(group.size());
      double squares = 0.0;
      for (const std::size_t r : group) squares += (result.values[r] - m) * (result.values[r] - m);
      mean.values.push_back(m);
      std_dev.values.push_back(group.size() > 1
                                   ? std::sqrt(squares / static_cast<double>(group.size() - 1))
                                   : NAN);
    }
    columns.push_back(std::move(mean));
    columns.push_back(std::move(std_dev));
  }
  return columns;
}

void write_sweep_h5(const std::string& path, const CaseList& list,
                    const std::vector<TableColumn>& cases, const std::vector<TableColumn>* stats) {
  // Written beside and renamed, so a reader never sees a half-written file.
  const std::string temporary = path + ".tmp";
  {
    h5::File file = h5::File::create(temporary, {.unsieved = false});
    file.set_attribute("vary", std::string(name_of(list.vary)));
    // What the figures and the report need to know (a list of an older
    // version names no keys: its sweep varies A_v or f_v, as `vary` says).
    if (!list.keys.empty()) {
      std::string keys;
      for (const std::string& key : list.keys) keys += key + "\n";
      file.set_attribute("varied_keys", keys);
      file.set_attribute("layout", layout_name(list.vary));
      file.set_attribute("fork_point", list.fork_point);
    }
    write_group(file, "cases", cases);
    if (stats != nullptr) write_group(file, "stats", *stats);
    file.close();
  }
  fs::rename(temporary, path);
}

}  // namespace

SweepCollection collect_sweep(const std::string& out) {
  const CaseList list = read_case_list(out);
  SweepCollection collection;
  collection.cases = static_cast<int>(list.cases.size());
  std::set<std::int64_t> seeds;
  // A test program's stage kinds, from a finished case's labels ("shear 2").
  std::vector<StageKind> stages;
  for (const SweepCase& c : list.cases) {
    seeds.insert(c.seed);
    const std::string summary_path = (fs::path(sweep_case_dir(out, c.index)) / "summary.json").string();
    if (!fs::exists(summary_path)) {
      collection.missing.push_back(c.name() + ": not run (no summary.json)");
      continue;
    }
    try {
      const Json summary = read_json_file(summary_path);
      const std::string status = string_or_empty(summary, "status");
      if (status != "completed") {
        const std::string error = string_or_empty(summary, "error");
        collection.missing.push_back(fmt::format("{}: {}{}", c.name(),
                                                 status.empty() ? "no status" : status,
                                                 error.empty() ? "" : ": " + error));
        continue;
      }
      if (stages.empty() && summary.contains("program"))
        for (const Json& label : summary["program"]) {
          const std::string text = label.get<std::string>();
          const auto kind = choice_named<StageKind>(text.substr(0, text.find(' ')));
          if (!kind) throw JsonError(fmt::format("'{}' names no kind of stage", text));
          stages.push_back(*kind);
        }
      SweepRow row;
      row.c = c;
      for (const Quantity& q : quantities())
        if (*q.source != '\0') row.*q.field = summary_number(summary, q.source, q.required);
      row.first_mode = measured_first_mode(
          (fs::path(sweep_case_dir(out, c.index)) / "modes-point-A").string());
      // Else the base's: measured only where its cases share its point A
      // (`study`), which a fork past A does too.
      if (std::isnan(row.first_mode))
        row.first_mode = measured_first_mode(
            (fs::path(sweep_base_dir(out, c.seed)) / "modes-point-A").string());
      row.frequency_over_f1 = c.frequency / row.first_mode;
      // The case's own stage (a case forks before it); a case without
      // vibration continues the shear past A instead; a test program's
      // last stage (the one a sweep's keys change last).
      if (summary.contains("program") && !summary["program"].empty())
        row.wall_seconds = summary_number(
            summary["stages"][summary["program"].back().get<std::string>()], "wall_seconds", false);
      else
        try {
          row.wall_seconds = number_at(summary, {"stages", "vibration", "wall_seconds"});
        } catch (const JsonError&) {
          row.wall_seconds = number_at(summary, {"stages", "shear past A", "wall_seconds"});
        }
      row.stage_results = stage_results(summary);
      collection.rows.push_back(row);
    } catch (const JsonError& e) {
      collection.missing.push_back(fmt::format("{}: unreadable summary: {}", c.name(),
                                               e.what()));
    }
  }
  const std::vector<TableColumn> cases = case_table(list.keys, collection.rows, stages);
  write_file_atomically((fs::path(out) / "sweep.csv").string(), to_csv(cases));
  if (seeds.size() > 1) {
    const std::vector<TableColumn> stats = stats_table(list.keys, collection.rows, stages);
    write_file_atomically((fs::path(out) / "sweep_stats.csv").string(), to_csv(stats));
    write_sweep_h5((fs::path(out) / "sweep.h5").string(), list, cases, &stats);
  } else {
    write_sweep_h5((fs::path(out) / "sweep.h5").string(), list, cases, nullptr);
  }
  return collection;
}

}  // namespace vt
