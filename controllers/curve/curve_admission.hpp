// SPDX-License-Identifier: GPL-3.0-or-later
// Admission of robots to closed curves by message passing (thesis §3.3.5, Algorithms 1-2): one
// robot's protocol state machine, as a seeker asking to join a curve of a shared task list and as a
// member answering and forwarding requests around the ring of robots on its curve. Pure logic on
// messages and what the robot knows of each curve this step; no simulator, no clock.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers::curve {

/// thesis: Algorithms 1-2 as written (a free gap > u_d next to some member means "room"), no
/// reservation. counting (the remedy): the request travels once around the ring and counts the
/// members and the places they reserved for admitted robots still approaching; the answer is exact.
enum class AdmissionRule { thesis, counting };

/// Message topics of the protocol (ControlOutput::outbox / ControlInput::inbox), plain integers.
inline constexpr std::uint32_t kRequest = 3301;  ///< [curve, k]   seeker k -> contact j
inline constexpr std::uint32_t kReply =
    3302;  ///< [a, b, curve]   j -> k: [0,0] j not on it, [1,0] full, [1,1] admitted
/// thesis: [curve, k, j, m]; counting: [curve, k, j, t0, nv, visited..., counted...]   around the ring
inline constexpr std::uint32_t kToken = 3303;
inline constexpr std::uint32_t kMember = 3305;  ///< [curve]   broadcast every 0.5 s by an admitted robot (counting)
inline constexpr std::uint32_t kClaim =
    3304;  ///< [curve, founded]   broadcast: claiming (0) or founded (1) an empty curve

/// What a robot knows of one curve this step, from the poses it perceives.
struct RingView {
  bool self_on_curve = false;
  std::optional<RobotId> next;    ///< nearest robot on the curve ahead (counter-clockwise)
  std::optional<RobotId> prev;    ///< nearest robot on the curve behind
  double gap_next_m = 0.0;        ///< curvilinear distance to next (Δ_{j+1}); the length when alone
  double gap_prev_m = 0.0;        ///< to prev (Δ_{j-1})
  std::vector<RobotId> on_curve;  ///< other robots seen on the curve, nearest first (contacts)
};

struct AdmissionConfig {
  AdmissionRule rule = AdmissionRule::counting;
  std::vector<int> capacities;  ///< per curve of the task list: floor(L / u_d)
  double u_d_m = 0.4;
  double reply_timeout_s = 3.0;         ///< a seeker asks again after this
  double token_timeout_s = 2.0;         ///< a member forgets a request it forwarded after this
  double claim_wait_s = 0.5;            ///< how long a founder listens for lower-id claims
  double reservation_hold_s = 3.0;      ///< a reservation is kept this long after its robot is seen on the curve
  double reservation_timeout_s = 60.0;  ///< and dropped after this if its robot never arrives
  double retry_period_s = 10.0;         ///< a robot refused by every curve asks again after this
};

/// One robot's side of the protocol.
class AdmissionAgent {
 public:
  AdmissionAgent(RobotId self, AdmissionConfig config);

  /// One control step at t_s: reads the protocol messages of the inbox (others are ignored) and
  /// returns the messages to send. `views` has one entry per curve of the task list.
  std::vector<control::OutgoingMessage> step(double t_s, const std::vector<control::Message>& inbox,
                                             const std::vector<RingView>& views);

  /// The curve this robot is admitted to, -1 while on none (seeking or refused).
  int curveIndex() const { return admitted_; }
  /// True once every curve of the list refused it (until it retries).
  bool refused() const { return state_ == State::refused; }
  /// Counting rule: whether `id` announced itself as a member of `curve` in the last 1.5 s. The
  /// ring of a curve is its announced members (wherever they are), not the robots its pose test sees.
  bool heardMember(int curve, RobotId id, double t_s) const;
  /// Places this member holds for admitted robots that are not yet on the curve (and tentative ones).
  std::size_t reservations() const { return reservations_.size(); }

 private:
  enum class State { seeking, waiting, claiming, admitted, refused };
  struct Reservation {
    double since_t_s = 0.0;
    bool tentative = true;
    std::optional<double> seen_t_s;  ///< first seen on the curve
  };
  struct Pending {
    double t0_s = 0.0;
  };

  void handle(double t_s, const control::Message& m, const std::vector<RingView>& views,
              std::vector<control::OutgoingMessage>& out);
  void onRequest(double t_s, RobotId k, int curve, const RingView& view, std::vector<control::OutgoingMessage>& out);
  void onToken(double t_s, const control::Message& m, const RingView& view, std::vector<control::OutgoingMessage>& out);
  void onReply(double t_s, const control::Message& m);
  void finishCount(RobotId k, int curve, const std::set<int>& ids, std::vector<control::OutgoingMessage>& out);
  void seek(double t_s, const std::vector<RingView>& views, std::vector<control::OutgoingMessage>& out);
  void maintain(double t_s, const RingView& view, std::vector<control::OutgoingMessage>& out);
  std::optional<RobotId> nextHop(const RingView& view, RobotId origin, const std::set<int>& visited, double t_s) const;
  void addMemberIds(std::set<int>& ids) const;
  void nextCurve(double t_s);

  RobotId self_;
  AdmissionConfig config_;
  State state_ = State::seeking;
  int curve_ = 0;      ///< the curve being sought (seeking, waiting, claiming)
  int admitted_ = -1;  ///< admitted: the curve
  bool founder_ = false;
  RobotId contact_{0};
  double since_t_s_ = 0.0;
  std::map<int, double> excluded_;  ///< contacts that answered [0,0], until when
  struct Claim {
    double t_s = 0.0;
    bool founded = false;
  };
  std::map<int, std::map<int, Claim>> claims_;    ///< curve -> claimer id -> last heard
  std::map<int, std::map<int, double>> members_;  ///< curve -> member id -> last announcement
  double last_announce_t_s_ = -1e9;
  std::map<int, Reservation> reservations_;  ///< robot id -> its place (members)
  std::map<int, Pending> pending_;           ///< requests this member started (counting)
};

}  // namespace morepucks::controllers::curve
