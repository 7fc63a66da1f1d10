// The test program as a config gives it ([[stage]]): how it is read, what
// each stage's config is, how it reads back, the bad input it refuses (with
// the stage, the key, the file and the line), and which keys a saved state
// of it may still take.
#include "config/test_program.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config/config.hpp"
#include "protocol/fork_points.hpp"
#include "setup/specimen_checks.hpp"

namespace {

using vt::Config;
using vt::ConfigError;
using vt::StageKind;

// Recovery: vibration at 1 %, a rest, the shear resumed to 3 %.
const std::string kRecovery = R"([vibration]
amplitude = 0.5

[[stage]]
kind = "compaction"

[[stage]]
kind = "shear"
axial_strain = 0.01

[[stage]]
kind = "vibration"
periods = 20
frequency = 50.0
friction = 0.4

[[stage]]
kind = "rest"
duration = 0.01

[[stage]]
kind = "shear"
axial_strain = 0.03
)";

std::string parse_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    vt::parse_config(text, "test.toml", sets);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(TestProgram, TheReferenceIsTheDefaultProgram) {
  const Config c;
  const auto program = vt::plan_program(c);
  ASSERT_EQ(program.size(), 3u);
  EXPECT_EQ(program[0].kind, StageKind::compaction);
  EXPECT_EQ(program[1].kind, StageKind::shear);
  EXPECT_TRUE(program[1].ends_at_point_a);
  EXPECT_EQ(program[2].kind, StageKind::vibration);
  EXPECT_EQ(program[2].duration, c.vibration.duration);
  EXPECT_TRUE(program[2].windowed);
  for (const auto& stage : program) EXPECT_EQ(stage.config, c);
  Config still = c;
  still.vibration.enabled = false;
  const auto shear_on = vt::plan_program(still);
  EXPECT_EQ(shear_on[2].kind, StageKind::shear);
  EXPECT_EQ(shear_on[2].label, "shear past A");
  EXPECT_EQ(shear_on[2].duration, c.vibration.duration);
}

TEST(TestProgram, EachStageRunsWithItsOwnKeys) {
  const Config c = vt::parse_config(kRecovery, "test.toml");
  ASSERT_EQ(c.stages.size(), 5u);
  const auto program = vt::plan_program(c);
  ASSERT_EQ(program.size(), 5u);
  std::vector<std::string> labels;
  for (const auto& stage : program) labels.push_back(stage.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"compaction", "shear", "vibration", "rest", "shear 2"}));
  // The vibration: its frequency, 20 periods of it, its friction; the
  // sections' amplitude, which it does not set.
  const Config& vibration = program[2].config;
  EXPECT_EQ(vibration.vibration.frequency, 50.0);
  EXPECT_EQ(program[2].duration, 20.0 / 50.0);
  EXPECT_EQ(vibration.vibration.duration, 20.0 / 50.0);
  EXPECT_EQ(vibration.vibration.amplitude, 0.5);
  EXPECT_EQ(vibration.particles.friction, 0.4);
  EXPECT_TRUE(program[2].windowed);
  // The others keep the sections' friction: a stage's key is its own.
  EXPECT_EQ(program[1].config.particles.friction, c.particles.friction);
  EXPECT_EQ(program[4].config.particles.friction, c.particles.friction);
  EXPECT_EQ(program[3].duration, 0.01);
  EXPECT_FALSE(program[3].windowed);
  EXPECT_TRUE(program[1].ends_at_point_a);
  EXPECT_FALSE(program[4].ends_at_point_a);
  // The resumed shear recovers: a vibration lies between it and the shear to A.
  EXPECT_FALSE(program[1].recovers);
  EXPECT_TRUE(program[4].recovers);
  EXPECT_EQ(program[4].config.shear.axial_strain, 0.03);
  EXPECT_EQ(program[4].duration, 0.0);
}

TEST(TestProgram, ReadsBackExactlyFromItsToml) {
  const Config c = vt::parse_config(kRecovery, "test.toml");
  const Config again = vt::parse_config(vt::to_toml(c), "again.toml");
  EXPECT_EQ(again, c);
  EXPECT_EQ(vt::to_toml(again), vt::to_toml(c));
  // A stage key set on the command line reads back the same: the keys are
  // kept by name, however they were given.
  const Config set = vt::parse_config(kRecovery, "test.toml", {"stage.3.amplitude=1.5"});
  EXPECT_EQ(vt::parse_config(vt::to_toml(set), "again.toml"), set);
  EXPECT_TRUE(vt::key_differences(vt::parse_config(vt::to_toml(set), "again.toml"), set).empty());
  // A config without stages writes none: its text is what it was.
  EXPECT_EQ(vt::to_toml(Config{}).find("[[stage]]"), std::string::npos);
}

TEST(TestProgram, AStageKeyIsSetFromTheCommandLine) {
  const Config c = vt::parse_config(kRecovery, "test.toml",
                                    {"stage.3.amplitude=1.5", "stage.4.duration=0.02"});
  const auto program = vt::plan_program(c);
  EXPECT_EQ(program[2].config.vibration.amplitude, 1.5);
  EXPECT_EQ(program[3].duration, 0.02);
  EXPECT_NE(parse_error(kRecovery, {"stage.9.amplitude=1"}).find("there is no stage 9: the test "
                                                                  "program has 5 stages"),
            std::string::npos);
  EXPECT_NE(parse_error(kRecovery, {"stage.x.amplitude=1"}).find("stage.K.name, K from 1"),
            std::string::npos);
  EXPECT_NE(parse_error(kRecovery, {"stage.4.amplitude=1"})
                .find("--set stage.4.amplitude=1: stage 4 (rest): key 'amplitude' is not a rest "
                      "stage's; it takes duration, max_velocity, friction, local_damping"),
            std::string::npos);
}

// Each bad program is refused before any step, naming the stage, the key,
// the file and the line.
TEST(TestProgram, BadProgramsAreRefusedWithTheStageTheKeyAndTheLine) {
  struct Bad {
    const char* what;
    std::string text;
    std::vector<std::string> expected;
  };
  const std::vector<Bad> cases = {
      {"no compaction first", "[[stage]]\nkind = \"shear\"\n",
       {"test.toml:1: stage 1 (shear): a test program begins with a compaction"}},
      {"a second compaction",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"shear\"\n[[stage]]\nkind = "
       "\"compaction\"\n",
       {"test.toml:5: stage 3 (compaction): only the first stage may be a compaction"}},
      {"unknown kind", "[[stage]]\nkind = \"compaction\"\n\n[[stage]]\nkind = \"shaer\"\n",
       {"test.toml:4: stage 2: kind = \"shaer\" must be \"compaction\", \"shear\", \"vibration\" or "
        "\"rest\""}},
      {"no kind", "[[stage]]\naxial_strain = 0.01\n",
       {"test.toml:1: stage 1: a stage needs its kind"}},
      {"a key its kind does not take",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"shear\"\namplitude = 1.0\n",
       {"test.toml:5: stage 2 (shear): key 'amplitude' is not a shear stage's; it takes "
        "axial_strain, inertial_number, max_velocity, friction, local_damping"}},
      {"a target strain already passed",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"shear\"\naxial_strain = 0.02\n"
       "[[stage]]\nkind = \"shear\"\naxial_strain = 0.015\n",
       {"test.toml:8: stage 3 (shear): axial_strain = 0.015 is already passed: an earlier shear "
        "went to 0.02"}},
      {"zero periods",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\nperiods = 0\n",
       {"test.toml:5: stage 2 (vibration): periods = 0 must be > 0"}},
      {"periods and duration",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\nperiods = 3\n"
       "duration = 0.1\n",
       {"test.toml:5: stage 2 (vibration): periods and duration (test.toml:6) both set its length"}},
      {"a negative rest",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"rest\"\nduration = -0.5\n",
       {"test.toml:5: stage 2 (rest): duration = -0.5 s must be > 0"}},
      {"a rest without its time", "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"rest\"\n",
       {"test.toml:3: stage 2 (rest): a rest needs its duration"}},
      {"a section key's range, in a stage",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\nfrequency = -5.0\n",
       {"test.toml:5: stage 2 (vibration): vibration.frequency = -5.0 must be > 0"}},
      {"a section key's type, in a stage",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\naxis = 3\n",
       {"test.toml:5: stage 2 (vibration): key 'vibration.axis' must be one of"}},
      {"a check across a stage's keys",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\nfrequency = 10.0\n"
       "periods = 5\nwindow_periods = 10\n",
       {"test.toml:7: stage 2 (vibration): vibration.window_periods = 10.0 at vibration.frequency"}},
      {"a stage that is not a table", "stage = 3\n",
       {"test.toml:1: key 'stage' must be a list of tables", "got integer"}},
      {"a value that is a table",
       "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\namplitude = { a = 1 }\n",
       {"test.toml:5: key 'amplitude' must be a number, a string or a boolean, got table"}},
  };
  for (const Bad& bad : cases) {
    const std::string message = parse_error(bad.text);
    ASSERT_FALSE(message.empty()) << bad.what << ": accepted";
    for (const std::string& part : bad.expected)
      EXPECT_NE(message.find(part), std::string::npos) << bad.what << ": " << message;
  }
}

TEST(TestProgram, AProgramThatWouldNeverEndIsRefused) {
  const Config endless = vt::parse_config(
      "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"rest\"\nduration = 1e9\n", "test.toml");
  try {
    vt::check_specimen(endless, vt::SpecimenFiles::to_read, "test.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("the test program could take"), std::string::npos)
        << error.what();
  }
  EXPECT_NO_THROW(vt::check_specimen(vt::parse_config(kRecovery, "test.toml"),
                                     vt::SpecimenFiles::to_read, "test.toml"));
}

TEST(TestProgram, AStageKeyMattersFromItsStage) {
  using vt::ProtocolPoint;
  const Config c = vt::parse_config(kRecovery, "test.toml");
  EXPECT_EQ(vt::shared_fork_point({"stage.3.amplitude"}, c), ProtocolPoint::PointA);
  EXPECT_EQ(vt::shared_fork_point({"stage.5.axial_strain", "stage.4.duration"}, c),
            ProtocolPoint::PointA);
  EXPECT_EQ(vt::shared_fork_point({"vibration.amplitude"}, c), ProtocolPoint::PointA);
  EXPECT_EQ(vt::shared_fork_point({"stage.2.axial_strain"}, c), ProtocolPoint::EndOfCompaction);
  EXPECT_EQ(vt::shared_fork_point({"stage.1.friction"}, c), ProtocolPoint::Start);
  // A vibration straight after the compaction: its keys matter from there.
  const Config early = vt::parse_config(
      "[[stage]]\nkind = \"compaction\"\n[[stage]]\nkind = \"vibration\"\n[[stage]]\nkind = "
      "\"shear\"\n",
      "early.toml");
  EXPECT_EQ(vt::shared_fork_point({"vibration.amplitude"}, early), ProtocolPoint::EndOfCompaction);
  EXPECT_EQ(vt::shared_fork_point({"stage.3.axial_strain"}, early), ProtocolPoint::EndOfCompaction);
}

TEST(TestProgram, AStageKeySweepForksAtTheEndOfTheStageBeforeIt) {
  const Config c = vt::parse_config(kRecovery, "test.toml");
  // The resumed shear (stage 5) changes: the cases share everything to the
  // end of the rest (stage 4, index 3).
  EXPECT_EQ(vt::shared_fork_stage({"stage.5.axial_strain"}, c), 3);
  EXPECT_EQ(vt::shared_fork_stage({"stage.5.axial_strain", "output.sample_every"}, c), 3);
  EXPECT_EQ(vt::shared_fork_stage({"stage.4.duration", "stage.5.axial_strain"}, c), 2);
  // At A or before, the two points say it; a section key may touch any stage.
  EXPECT_EQ(vt::shared_fork_stage({"stage.3.amplitude"}, c), -1);
  EXPECT_EQ(vt::shared_fork_stage({"stage.5.axial_strain", "vibration.amplitude"}, c), -1);
  EXPECT_EQ(vt::shared_fork_stage({"stage.5.axial_strain"}, Config{}), -1);
}

TEST(TestProgram, ASavedStateTakesTheKeysOfStagesNotBegun) {
  const Config saved = vt::parse_config(kRecovery, "test.toml");
  vt::ProtocolState at_a;
  at_a.stage = vt::Stage::Shear;
  at_a.stage_index = 1;
  at_a.next_stage_pending = true;
  const Config later = vt::parse_config(kRecovery, "test.toml", {"stage.3.amplitude=2.0"});
  EXPECT_NO_THROW(vt::check_fork_config(saved, later, at_a));
  // A stage added after those not begun is a change of theirs, too.
  Config longer = saved;
  longer.stages.push_back(longer.stages[3]);
  EXPECT_NO_THROW(vt::check_fork_config(saved, longer, at_a));
  const Config earlier = vt::parse_config(kRecovery, "test.toml", {"stage.2.axial_strain=0.012"});
  try {
    vt::check_fork_config(saved, earlier, at_a);
    ADD_FAILURE() << "a shear already run took a new target";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("stage.2.axial_strain = 0.012 differs from the "
                                             "checkpoint's stage.2.axial_strain = 0.01"),
              std::string::npos)
        << error.what();
  }
  // In the rest (stage 4), the vibration is behind: its keys are fixed.
  vt::ProtocolState resting;
  resting.stage = vt::Stage::Rest;
  resting.stage_index = 3;
  EXPECT_THROW(vt::check_fork_config(saved, later, resting), ConfigError);
  const Config resumed = vt::parse_config(kRecovery, "test.toml", {"stage.5.axial_strain=0.04"});
  EXPECT_NO_THROW(vt::check_fork_config(saved, resumed, resting));
  // The stage it is in has begun: its keys are fixed too.
  const Config longer_rest = vt::parse_config(kRecovery, "test.toml", {"stage.4.duration=0.02"});
  EXPECT_THROW(vt::check_fork_config(saved, longer_rest, resting), ConfigError);
  // A finished run runs no stage any more: nothing of the program may change.
  vt::ProtocolState done = resting;
  done.stage_index = 4;
  done.stage = vt::Stage::Shear;
  done.finished = true;
  EXPECT_THROW(vt::check_fork_config(saved, longer, done), ConfigError);
}

// A stage key's section key depends on its stage's kind (sweep-collect's
// units, types and descriptions).
TEST(TestProgram, AStageKeySetsTheSectionKeyOfItsKind) {
  using vt::StageKind;
  EXPECT_EQ(vt::stage_key_section_key(StageKind::compaction, "friction"),
            "particles.compaction_friction");
  EXPECT_EQ(vt::stage_key_section_key(StageKind::shear, "friction"), "particles.friction");
  EXPECT_EQ(vt::stage_key_section_key(StageKind::rest, "max_velocity"), "shear.max_velocity");
  EXPECT_EQ(vt::stage_key_section_key(StageKind::vibration, "duration"), "vibration.duration");
  EXPECT_EQ(vt::stage_key_section_key(StageKind::rest, "duration"), "");  // the rest's own
  EXPECT_EQ(vt::stage_key_section_key(StageKind::vibration, "periods"), "");
  EXPECT_EQ(vt::stage_key_section_key(StageKind::shear, "amplitude"), "");  // not a shear's
}

}  // namespace
