// SPDX-License-Identifier: GPL-3.0-or-later
// runControlStep: every way a control function can misbehave halts its robot with a line naming
// it, and over-limit messages are dropped with a line each (never silently).
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "morepucks/control/control_step.hpp"

namespace morepucks::control {
namespace {

/// A control function whose step is the given lambda.
class Scripted final : public ControlFunction {
 public:
  explicit Scripted(std::function<ControlOutput()> f) : f_(std::move(f)) {}
  ControlOutput step(const ControlInput&) override { return f_(); }

 private:
  std::function<ControlOutput()> f_;
};

OutgoingMessage message(std::size_t values, double v = 1.0) {
  OutgoingMessage m;
  m.topic = 7;
  m.data.assign(values, v);
  return m;
}

StepOutcome run(std::function<ControlOutput()> f) {
  Scripted s(std::move(f));
  return runControlStep(s, ControlInput{}, "scripted");
}

TEST(ControlStep, AWellBehavedStepPassesThrough) {
  const StepOutcome o = run([] {
    ControlOutput out;
    out.command = Command::velocity({0.1, -0.2});
    out.outbox = {message(3)};
    out.diagnostics = {{"err", 0.5}};
    return out;
  });
  EXPECT_EQ(o.fault, StepFault::none);
  EXPECT_TRUE(o.detail.empty());
  EXPECT_EQ(o.output.command.kind, CommandKind::velocity);
  EXPECT_DOUBLE_EQ(o.output.command.planar.y, -0.2);
  ASSERT_EQ(o.output.outbox.size(), 1U);
  EXPECT_EQ(o.output.diagnostics.size(), 1U);
  EXPECT_TRUE(o.dropped_messages.empty());
}

TEST(ControlStep, AStdExceptionIsAFaultNamingTheController) {
  const StepOutcome o = run([]() -> ControlOutput { throw std::runtime_error("singular matrix"); });
  EXPECT_EQ(o.fault, StepFault::threw);
  EXPECT_EQ(o.detail, "controller \"scripted\" threw: singular matrix");
  EXPECT_EQ(o.output.command.kind, CommandKind::wheel_speeds);
  EXPECT_EQ(o.output.command.left_steps_s, 0.0);
}

TEST(ControlStep, AThrowThatIsNotAStdExceptionIsCaughtToo) {
  const StepOutcome o = run([]() -> ControlOutput { throw 42; });
  EXPECT_EQ(o.fault, StepFault::threw);
  EXPECT_EQ(o.detail, "controller \"scripted\" threw something that is not a std::exception");
}

TEST(ControlStep, ANonFiniteCommandIsAFault) {
  const StepOutcome o = run([] {
    ControlOutput out;
    out.command = Command::velocity({std::nan(""), 0.0});
    out.outbox = {message(2)};
    return out;
  });
  EXPECT_EQ(o.fault, StepFault::non_finite_command);
  EXPECT_TRUE(o.output.command.isFinite());
  EXPECT_TRUE(o.output.outbox.empty()) << "nothing leaves a faulted step";
}

TEST(ControlStep, ANonFiniteMessageIsAFaultAndNothingIsSent) {
  const StepOutcome o = run([] {
    ControlOutput out;
    out.command = Command::velocity({0.1, 0.0});
    out.outbox = {message(4), message(2, std::numeric_limits<double>::infinity())};
    return out;
  });
  EXPECT_EQ(o.fault, StepFault::non_finite_message);
  EXPECT_EQ(o.detail, "controller \"scripted\" sent a non-finite number in message 1 (topic 7)");
  EXPECT_TRUE(o.output.outbox.empty());
  EXPECT_EQ(o.output.command.left_steps_s, 0.0);
}

TEST(ControlStep, OverLimitMessagesAreDroppedWithALineEach) {
  const StepOutcome o = run([] {
    ControlOutput out;
    out.command = Command::velocity({0.1, 0.0});
    out.outbox.push_back(message(kMaxMessageValues + 1));
    for (std::size_t k = 0; k < kMaxMessagesPerStep; ++k) out.outbox.push_back(message(kMaxMessageValues));
    return out;
  });
  EXPECT_EQ(o.fault, StepFault::none);
  EXPECT_EQ(o.output.outbox.size(), kMaxMessagesPerStep - 1);  // the first too long, the ninth too many
  ASSERT_EQ(o.dropped_messages.size(), 2U);
  EXPECT_EQ(o.dropped_messages[0], "controller \"scripted\": message 0 (topic 7) dropped: 65 numbers, at most 64");
  EXPECT_EQ(o.dropped_messages[1],
            "controller \"scripted\": message 8 (topic 7) dropped: more than 8 messages in one step");
}

}  // namespace
}  // namespace morepucks::control
