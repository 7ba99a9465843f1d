// SPDX-License-Identifier: GPL-3.0-or-later
// Typed events: the kind names of events.csv and the one writer of the file.
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/log/event_log.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

TEST(EventKinds, NamesAreTheKindColumnOfEarlierRunsAndReadBack) {
  // The kind names events.csv files had before events were typed (runtime, control loop, simulator).
  const std::set<std::string> expected = {"started",
                                          "stopped",
                                          "emergency_stop",
                                          "capture_failed",
                                          "vision_reconfigured",
                                          "camera_settings",
                                          "link_state",
                                          "link_timeout",
                                          "safety_stop",
                                          "safety_clear",
                                          "halted",
                                          "resumed",
                                          "manual",
                                          "automatic",
                                          "robot_added",
                                          "robot_removed",
                                          "robot_joined",
                                          "join_delayed",
                                          "robot_left",
                                          "controller_changed",
                                          "controller_error",
                                          "non_finite_command",
                                          "non_finite_message",
                                          "refused_command",
                                          "message_dropped"};
  for (const std::string& name : expected) {
    const auto kind = eventKindNamed(name);
    ASSERT_TRUE(kind.has_value()) << name;
    EXPECT_EQ(toString(*kind), name);
  }
  EXPECT_FALSE(eventKindNamed("no_such_kind").has_value());
}

TEST(EventLog, WritesTheHeaderAndOneEscapedRowPerEvent) {
  test::TempDir dir;
  const std::string path = dir.file("events.csv");
  {
    log::EventLog events(path);
    events.write({fromSeconds(1.25), RobotId{3}, EventKind::safety_stop, "robot 3 stopped: stale_pose (a, b)",
                  "stale_pose (a, b)"});
    events.write({Timestamp{0}, RobotId{0}, EventKind::started, "experiment \"x\" started"});
  }
  EXPECT_EQ(test::readFile(path),
            "t,robot,kind,message\n"
            "1.250000,3,safety_stop,\"robot 3 stopped: stale_pose (a, b)\"\n"
            "0.000000,0,started,\"experiment \"\"x\"\" started\"\n");
}

}  // namespace
}  // namespace morepucks
