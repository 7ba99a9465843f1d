// SPDX-License-Identifier: GPL-3.0-or-later
// Data broadcasting with hop counts (thesis §3.4.3): each robot sends the relative positions of the
// teammates it knows, [j, |N_j|, (i, x_i - x_j, y_i - y_j, c_ij) ...] (the 4|N_j| + 2 vector), split
// over several messages when it exceeds kMaxMessageValues; a receiver adds its own measurement of the
// sender to each entry, increments the hop count, and keeps the lowest hop count per teammate. On a
// connected graph every robot so learns every teammate, hop distance h after h - 1 exchanges.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

/// The topic of broadcast packets ("WGB1").
inline constexpr std::uint32_t kBroadcastTopic = 0x57474231u;
/// Entries per message: (kMaxMessageValues - 2) / 4.
inline constexpr std::size_t kBroadcastEntriesPerMessage = (control::kMaxMessageValues - 2) / 4;

struct KnownTeammate {
  Vec2 relative_m;   ///< teammate minus self, arena frame
  int hops = 1;      ///< 1: measured directly; h: relayed over h - 1 robots
  double t_s = 0.0;  ///< when this entry was last refreshed
  RobotId via;       ///< the teammate that relayed it (the teammate itself when measured directly)
};

class BroadcastTable {
 public:
  /// Forgets everything and sets who this robot is and how long an entry lives without refresh.
  void reset(RobotId self, double max_age_s);
  /// This step's direct measurements (teammate minus self): hop 1; drops stale entries first.
  void observe(double t_s, const std::vector<std::pair<RobotId, Vec2>>& measured);
  /// Merges a received packet; ignores other topics and packets from senders whose position is
  /// unknown. A relayed entry is refreshed at an equal hop count only by the relay it came from.
  /// Malformed packets (sender mismatch, a count that is not a non-negative integer matching the
  /// length, non-finite values, hop counts below 1) are dropped and counted in dropped().
  void receive(double t_s, const control::Message& message);
  /// The packets to broadcast this step (every known teammate, at most kMaxMessagesPerStep messages).
  std::vector<control::OutgoingMessage> packets() const;
  /// Malformed packets dropped since reset.
  std::size_t dropped() const { return dropped_; }
  /// Known teammates that do not fit into one step's packets (left out of packets()).
  std::size_t unsent() const;

  const std::map<RobotId, KnownTeammate>& known() const { return known_; }
  std::optional<Vec2> relative(RobotId id) const;

 private:
  RobotId self_;
  double max_age_s_ = 1.0;
  std::map<RobotId, KnownTeammate> known_;
  std::size_t dropped_ = 0;
};

}  // namespace morepucks::controllers
