// SPDX-License-Identifier: GPL-3.0-or-later
// Emulation of decentralised sensing and communication: what each robot may perceive of the others
// (sensing range, delay, loss) and the messages they exchange (communication range, delay, loss).
#pragma once

#include <deque>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/sim/spatial_grid.hpp"

namespace morepucks {
class JsonNode;
}

namespace morepucks::sim {

struct ChannelConfig {
  double sensing_range_m = std::numeric_limits<double>::infinity();
  double communication_range_m = std::numeric_limits<double>::infinity();
  double delay_s = 0.0;           ///< applied to both perceived poses and messages
  double loss_probability = 0.0;  ///< per (receiver, sender, step) for poses, per delivery for messages
  /// Loss per link instead: the pair {i, j} is cut at a step in both directions, for poses and for
  /// messages sent then (an undirected graph, as the lambda_2 estimator of chapter 4 assumes).
  bool symmetric_loss = false;
  /// Delta of chapter 4's weighted graph: the weight exp(-d^2 / 2 sigma^2) falls to it at the
  /// sensing range (control::weightedAdjacency).
  double weight_threshold = 0.1;
};

/// Reads {"sensing_range_m", "communication_range_m" (default: the sensing range), "delay_s",
/// "loss_probability", "weight_threshold"}; absent ranges are unlimited. @throws ConfigError
ChannelConfig channelConfigFromJson(const JsonNode& node);
/// The config as channelConfigFromJson reads it back (unlimited ranges are left out).
/// @throws InvalidArgument for an unlimited communication range with a limited sensing range (JSON
/// cannot say it: an absent communication range is the sensing range).
nlohmann::json channelConfigToJson(const ChannelConfig& config);

/// Deterministic for a given seed and call sequence. Not thread-safe.
///
/// With finite ranges, neighbourhoods are looked up in a spatial grid rebuilt once per step, so a
/// step costs about O(N) for N robots at a given density; the answers, their order (by id) and the
/// random draws for losses are those of testing every pair (one draw per pair in range, in id order).
///
/// Per control step the owner calls, in this order: publish() with every robot's measured state,
/// then for each robot view() and inbox(), then send() with what the robots emitted. Messages sent at
/// step k arrive at step k+1 at the earliest (plus the configured delay), so the outcome does not
/// depend on the order in which robots are stepped.
class Channel {
 public:
  Channel(const ChannelConfig& config, std::uint64_t seed);

  const ChannelConfig& config() const { return config_; }
  void setConfig(const ChannelConfig& config);

  /// Records the measured state of every robot at time t_s.
  void publish(double t_s, const std::vector<RobotObservation>& measured);
  /// The neighbours robot `self` perceives at t_s: the states published delay_s ago, within the
  /// sensing range of its own current state (any range for ViewScope::whole_group), minus losses.
  std::vector<control::Neighbour> view(RobotId self, double t_s, control::ViewScope scope);
  /// Whether views of robots with a local scope may be taken from several threads at once
  /// (sharedView): losses draw nothing from the channel's generator (none, or symmetric loss).
  bool viewsShareable() const { return !(config_.loss_probability > 0.0) || config_.symmetric_loss; }
  /// Builds the index the views at t_s look at (after publish(), before sharedView()).
  void prepareViews(double t_s) { viewIndex(t_s); }
  /// view() of a robot with ViewScope::neighbourhood for any thread, once prepareViews(t_s) ran and while
  /// viewsShareable(): the same neighbours, with the caller's scratch.
  std::vector<control::Neighbour> sharedView(RobotId self, double t_s, std::vector<std::size_t>& scratch) const;
  /// What robot `own.id` perceives at t_s, as a ControlInput: its own measured state, view(),
  /// inbox() and the channel's ranges (the closed loops add time, step, arena, group and model).
  control::ControlInput perceive(const RobotObservation& own, double t_s, control::ViewScope scope);
  /// perceive() without the neighbours, which sharedView() adds (from another thread) later.
  control::ControlInput perceiveAllButView(const RobotObservation& own, double t_s);
  /// Messages for `self` that have arrived by t_s.
  std::vector<control::Message> inbox(RobotId self, double t_s);
  /// Queues messages sent by `sender` at t_s to every robot in communication range (or to the
  /// addressed one, if in range). Drops messages beyond the size limits.
  void send(RobotId sender, double t_s, const std::vector<control::OutgoingMessage>& messages);
  /// Forgets a robot (removed from the experiment).
  void remove(RobotId id);

  std::uint64_t messagesSent() const { return sent_; }
  std::uint64_t messagesDelivered() const { return delivered_; }
  std::uint64_t messagesLost() const { return lost_; }

 private:
  struct Sample {
    double t_s;
    RobotObservation state;
  };
  struct InFlight {
    double deliver_t_s;
    control::Message message;
  };
  /// The robots' states a step's queries look at, indexed by position: the samples views see at
  /// one time (visible ones) or the latest ones (for messages). Rebuilt after publish() or remove().
  struct Index {
    bool valid = false;
    double t_s = 0.0;
    std::vector<RobotId> ids;  ///< ascending
    std::vector<const Sample*> samples;
    std::vector<Vec2> positions;  ///< the samples' positions, as the grid holds them
    SpatialGrid grid;
  };
  const RobotObservation* latestState(RobotId id) const;
  static const Sample* sampleAt(const std::deque<Sample>& samples, double when_s);
  /// Whether what goes between a and b at t_s is lost (an independent draw, or the pair's shared
  /// draw with symmetric_loss).
  bool lose(RobotId a, RobotId b, double t_s);
  /// Symmetric loss's draw for the link {a, b} at t_s (a hash: no generator).
  bool linkDown(RobotId a, RobotId b, double t_s) const;
  /// The local view from the step's index, with `lost` deciding each neighbour's loss.
  template <typename Lost>
  std::vector<control::Neighbour> localView(const RobotObservation& me, RobotId self, const Index& index, double t_s,
                                            std::vector<std::size_t>& hits, Lost&& lost) const;
  void invalidate();
  const Index& viewIndex(double t_s);
  const Index& latestIndex();
  std::vector<control::Neighbour> viewEveryRobot(RobotId self, double t_s, control::ViewScope scope);
  void broadcastInRange(RobotId sender, const RobotObservation& from, double t_s, const control::OutgoingMessage& m);
  /// Counts a delivery attempt to `to`; delivers it unless out of range or lost.
  void offer(RobotId sender, const RobotObservation& from, RobotId to, const RobotObservation& to_state, double t_s,
             const control::OutgoingMessage& m);
  void enqueue(RobotId sender, RobotId to, double t_s, const control::OutgoingMessage& m);

  ChannelConfig config_;
  std::mt19937_64 rng_;
  std::uint64_t seed_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::map<RobotId, std::deque<Sample>> history_;
  std::map<RobotId, std::deque<InFlight>> queues_;
  std::uint64_t sent_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t lost_ = 0;
  Index view_index_;
  Index latest_index_;
  std::vector<std::size_t> hits_;  ///< scratch for grid queries
};

}  // namespace morepucks::sim
