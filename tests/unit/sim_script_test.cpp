// ftsmc-sim --script: the parser's errors (each with its line) and a
// scripted in-process run that gives the supervisor's transitions.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "closed_loop.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/task/controller_od.hpp"
#include "script.hpp"

namespace ftsmc::sim {
namespace {

ScriptError parse_error(const std::string& text) {
  Script s;
  ScriptError e;
  EXPECT_FALSE(parse_script(text, s, e)) << text;
  return e;
}

TEST(ScriptParser, ReadsEveryCommandWithItsCycleAndLine) {
  Script s;
  ScriptError e;
  ASSERT_TRUE(parse_script("# header\n\n10 move 0.3 -0.2 1.5  # a move\n10 hold\n20 stop\n30 reset\n"
                           "40 set law-parameters.v 18.5\n41 set law-parameters.beta-p1 5\n50 end\n",
                           s, e))
      << e.line << ": " << e.reason;
  ASSERT_EQ(s.commands.size(), 6u);
  EXPECT_EQ(s.commands[0].op, ScriptOp::kMove);
  EXPECT_EQ(s.commands[0].k, 10u);
  EXPECT_EQ(s.commands[0].line, 3);
  EXPECT_EQ(s.commands[0].q_rad[0], 0.3f);
  EXPECT_EQ(s.commands[0].q_rad[1], -0.2f);
  EXPECT_EQ(s.commands[0].D_s, 1.5f);
  EXPECT_EQ(s.commands[1].op, ScriptOp::kHold);
  EXPECT_EQ(s.commands[2].op, ScriptOp::kStop);
  EXPECT_EQ(s.commands[3].op, ScriptOp::kFaultReset);
  EXPECT_EQ(s.commands[4].op, ScriptOp::kSet);
  EXPECT_EQ(s.commands[4].index, task::od::kLawParametersIndex);
  EXPECT_EQ(s.commands[4].sub, 8);  // v: field 7
  EXPECT_EQ(s.commands[4].raw, task::od::bits_of(18.5f));
  EXPECT_EQ(s.commands[5].sub, 4);  // beta_p1: an INTEGER32
  EXPECT_EQ(s.commands[5].raw, 5u);
  EXPECT_TRUE(s.has_end);
  EXPECT_EQ(s.end_k, 50u);
}

TEST(ScriptParser, FormatsEachCommandAsALineThatParsesBackToIt) {
  const std::string text =
      "7 move 0.1 0.15 1\n7 hold\n8 stop\n9 reset\n10 set limits.arrival-tolerance-rad 0.005\n"
      "11 set law-parameters.ntsmc-layer 1\n";
  Script s;
  ScriptError e;
  ASSERT_TRUE(parse_script(text, s, e)) << e.reason;
  std::string again;
  for (const ScriptCommand& c : s.commands) again += format_command(c) + "\n";
  EXPECT_EQ(again, text);
}

TEST(ScriptParser, RefusesEachMalformedLineWithItsLineNumberAndReason) {
  const struct {
    const char* text;
    int line;
    const char* reason;
  } kCases[] = {
      {"x move 1 2 3\n", 1, "cycle index 'x'"},
      {"-1 hold\n", 1, "cycle index '-1'"},
      {"4294967296 hold\n", 1, "cycle index '4294967296'"},
      {"5 hold\n4 hold\n", 2, "must not decrease"},
      {"5\n", 1, "without a command"},
      {"1 move 0.1 0.2\n", 1, "move: expected 3 arguments, got 2"},
      {"1 move 0.1 0.2 nan\n", 1, "'nan': expected a finite float32"},
      {"1 move 0.1 1e39 1\n", 1, "'1e39': expected a finite float32"},
      {"1 hold now\n", 1, "hold: expected 0 arguments, got 1"},
      {"1 jump\n", 1, "unknown command 'jump'"},
      {"1 set law-parameters.w 1\n", 1, "'law-parameters.w' is no writable object"},
      {"1 set motion-status.statusword 1\n", 1, "is no writable object"},
      {"1 set law-parameters.v\n", 1, "set: expected 2 arguments"},
      {"1 set law-parameters.v fast\n", 1, "expected a finite float32"},
      {"1 set law-parameters.beta-p1 1.5\n", 1, "expected an integer"},
      {"1 set law-parameters.ntsmc-layer 256\n", 1, "outside the object's type range [0, 255]"},
      {"1 waypoint 20000 100 200\n", 1, "reserved for the waypoint RPDO"},
      {"5 hold\n5 end\n", 2, "never applied"},
      {"0 end\n", 1, "at least one cycle"},
      {"5 end\n6 hold\n", 2, "after the end line"},
  };
  for (const auto& c : kCases) {
    const ScriptError e = parse_error(c.text);
    EXPECT_EQ(e.line, c.line) << c.text;
    EXPECT_NE(e.reason.find(c.reason), std::string::npos) << c.text << " -> " << e.reason;
  }
}

TEST(ScriptParser, NamesAreTheClientsSlugsOfTheControllersConfigurationObjects) {
  uint16_t index = 0;
  uint8_t sub = 0;
  canopen::od::DataType type{};
  ASSERT_TRUE(config_object("limits.joint-0-max-rad", index, sub, type));
  EXPECT_EQ(index, task::od::kLimitsIndex);
  EXPECT_EQ(sub, 2);
  EXPECT_EQ(config_name(index, sub), "limits.joint-0-max-rad");
  // Every writable field of both records has a name that leads back to it.
  int n = 0;
  for (const auto& e : task::od::kDictionary) {
    if ((e.index != task::od::kLawParametersIndex && e.index != task::od::kLimitsIndex) || e.sub == 0) continue;
    ASSERT_TRUE(config_object(config_name(e.index, e.sub), index, sub, type)) << e.name;
    EXPECT_EQ(index, e.index);
    EXPECT_EQ(sub, e.sub);
    ++n;
  }
  EXPECT_EQ(n, 21 + 8);
}

// A scripted run of the rig's shape (delay 1, wire units, the bus tuning):
// the samples and the outcomes, per cycle.
struct ScriptedRunResult {
  Summary sum;
  std::vector<Sample> samples;
};

ScriptedRunResult run_script(const std::string& text) {
  Script script;
  ScriptError e;
  EXPECT_TRUE(parse_script(text, script, e)) << e.line << ": " << e.reason;
  static Script keep;
  keep = script;
  Config c;
  c.law = law::kBusTuning;
  c.delay_samples = 1;
  c.wire = true;
  c.script = &keep;
  c.samples = script.end_k;
  ScriptedRunResult r;
  r.sum = run(c, [&](const Sample& s) { r.samples.push_back(s); });
  return r;
}

TEST(ScriptedRun, AMoveArrivesARefusedMoveIsRefusedWithItsCodeAndARetargetRearms) {
  // tf of a move: D after the cycle that accepts it (its torque check takes
  // a few cycles after the command's).
  const ScriptedRunResult r = run_script(
      "0 hold\n"
      "100 move 0.3 -0.2 1\n"
      "400 move -0.2 0.3 1\n"   // re-target mid-move
      "1600 move 4 0 1\n"       // q1 above joint[0].max_rad
      "1700 move 0.1 0.15 1\n"
      "2900 end\n");
  ASSERT_EQ(r.samples.size(), 2900u);
  EXPECT_EQ(r.sum.first_fault, law::Fault::kNone);
  // Armed on the start pose and holding from the first cycle.
  EXPECT_EQ(r.samples[0].motion_state, motion::MotionState::kHolding);
  ASSERT_EQ(r.sum.outcomes.size(), 5u);
  for (int i : {0, 1, 2, 4}) {
    EXPECT_TRUE(r.sum.outcomes[i].answered) << i;
    EXPECT_EQ(r.sum.outcomes[i].abort, 0u) << r.sum.outcomes[i].text;
  }
  EXPECT_EQ(r.sum.outcomes[3].abort, 0x06090031u);  // docs/motion.md: outside the joint limits
  EXPECT_EQ(r.samples[1600].refusal, motion::CommandRefusal::kMoveRefused);
  EXPECT_EQ(r.samples[1600].move_refusal, motion::MoveRefusal::kTargetOutsideJointLimits);
  EXPECT_EQ(r.samples[1600].motion_state, motion::MotionState::kArrived);  // unchanged by the refusal
  // Moving from the first move's acceptance; the re-target re-arms: its
  // time left to tf jumps back up to its D and counts down to its own tf.
  const uint32_t k1 = r.sum.outcomes[2].k_answer;  // the re-target's acceptance
  EXPECT_GT(k1, 400u);
  EXPECT_EQ(r.samples[k1 - 1].motion_state, motion::MotionState::kMoving);
  EXPECT_LT(r.samples[k1 - 1].time_to_tf_s, 0.8f);
  EXPECT_EQ(r.samples[k1].motion_state, motion::MotionState::kMoving);
  EXPECT_FLOAT_EQ(r.samples[k1].time_to_tf_s, 1.0f);
  // Arrived at the re-target's tf (the first move's tf never came).
  const uint32_t k_tf = k1 + 1000u;
  EXPECT_EQ(r.samples[k_tf - 1].motion_state, motion::MotionState::kMoving);
  EXPECT_EQ(r.samples[k_tf].motion_state, motion::MotionState::kArrived);
  // The last move arrives too, at its own tf.
  const uint32_t k3 = r.sum.outcomes[4].k_answer;
  EXPECT_EQ(r.samples[k3 + 999].motion_state, motion::MotionState::kMoving);
  EXPECT_EQ(r.samples[k3 + 1000].motion_state, motion::MotionState::kArrived);
  EXPECT_EQ(r.samples[1700].command, static_cast<uint16_t>(motion::Command::kMove));
  EXPECT_EQ(r.samples[1701].command, 0);
}

TEST(ScriptedRun, AStopEndsTheRunBeforeTheRowOfItsCycleAndAConfigurationWriteIsValidated) {
  const ScriptedRunResult r = run_script(
      "10 set law-parameters.v -1\n"  // refused by law::validate
      "11 set law-parameters.v 18\n"
      "50 stop\n"
      "100 end\n");
  EXPECT_TRUE(r.sum.stopped);
  EXPECT_EQ(r.samples.size(), 50u);
  ASSERT_EQ(r.sum.outcomes.size(), 3u);
  EXPECT_NE(r.sum.outcomes[0].abort, 0u);
  EXPECT_EQ(r.sum.outcomes[1].abort, 0u);
  EXPECT_EQ(r.sum.outcomes[2].abort, 0u);
  EXPECT_EQ(r.sum.outcomes[2].k_answer, 50u);
}

}  // namespace
}  // namespace ftsmc::sim
