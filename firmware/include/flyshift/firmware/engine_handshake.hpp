// Engine torque intervention as a handshake with the ECU (in the manner of J1939's TSC1):
// request, wait for the acknowledgement, hold, ramp out. An ECU that does not acknowledge
// within ack_timeout_s, or withdraws its acknowledgement for longer than that while the
// request stands, is marked unavailable, and the sequencer shifts with the clutch alone until
// the next shift. Requests never leave [engine_request_min_nm, _max_nm].
//
//   idle --request--> requested --acknowledged--> active --not acknowledged > ack_timeout--+
//     ^                   |                         |                                      |
//     +---no request------+------no request---------+      requested > ack_timeout --------+
//     +---rearm (next shift)---------------------------------------- unavailable <---------+
#pragma once

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"

namespace flyshift::firmware {

enum class InterventionMode : std::uint8_t { none = 0, limit = 1, set = 2 };

template <typename Scalar>
struct EngineRequest {
  InterventionMode mode = InterventionMode::none;
  Scalar torque_nm{};
  bool fast_path = false;
};

enum class HandshakeState : std::uint8_t { idle, requested, active, unavailable };

template <typename Scalar>
class EngineHandshake {
 public:
  void configure(const Calibration<Scalar>& c) {
    min_nm_ = c.engine_request_min_nm;
    max_nm_ = c.engine_request_max_nm;
    ack_timeout_ns_ = nanoseconds_of(c.ack_timeout_s);
    reset();
  }
  void reset() {
    state_ = HandshakeState::idle;
    unacknowledged_since_ns_ = 0;
    request_ = {};
  }
  // Called once per step at `now_ns` with what the sequencer wants (mode none: no
  // intervention) and whether the ECU reports an active intervention. The deadlines run on
  // the step's time, so a late or skipped step cannot stretch them.
  void update(const EngineRequest<Scalar>& wanted, bool acknowledged, bool allowed,
              std::int64_t now_ns) {
    if (!allowed || wanted.mode == InterventionMode::none) {
      request_ = {};
      if (state_ != HandshakeState::unavailable) state_ = HandshakeState::idle;
      return;
    }
    if (state_ == HandshakeState::unavailable) {
      request_ = {};
      return;
    }
    request_ = wanted;
    request_.torque_nm = clamp_of(wanted.torque_nm, min_nm_, max_nm_);
    if (acknowledged) {
      state_ = HandshakeState::active;
      unacknowledged_since_ns_ = now_ns;
      return;
    }
    // Not acknowledged: a new request waits for the ECU from this step on; an active one whose
    // acknowledgement is withdrawn (the ECU lags our mode changes briefly, or has ended the
    // intervention on its own) since its last acknowledged step. Either way ack_timeout_s at
    // most, then clutch-only shifting: an ECU that stopped following the request must not
    // leave the sequencer believing it steers the engine.
    if (state_ == HandshakeState::idle) {
      state_ = HandshakeState::requested;
      unacknowledged_since_ns_ = now_ns;
    }
    if (now_ns - unacknowledged_since_ns_ > ack_timeout_ns_) {
      state_ = HandshakeState::unavailable;
      request_ = {};
    }
  }
  // A new shift may try the ECU again.
  void rearm() {
    if (state_ == HandshakeState::unavailable) state_ = HandshakeState::idle;
  }
  [[nodiscard]] HandshakeState state() const { return state_; }
  [[nodiscard]] bool available() const { return state_ != HandshakeState::unavailable; }
  [[nodiscard]] const EngineRequest<Scalar>& request() const { return request_; }

 private:
  Scalar min_nm_{};
  Scalar max_nm_{};
  std::int64_t ack_timeout_ns_ = 0;
  HandshakeState state_ = HandshakeState::idle;
  // Requested: the step the request began; active: the last acknowledged step.
  std::int64_t unacknowledged_since_ns_ = 0;
  EngineRequest<Scalar> request_{};
};

}  // namespace flyshift::firmware
