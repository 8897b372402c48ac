// Engine torque intervention as a handshake with the ECU (in the manner of J1939's TSC1):
// request, wait for the acknowledgement, hold, ramp out. An ECU that does not acknowledge
// within ack_timeout_s is marked unavailable, and the sequencer shifts with the clutch
// alone until the next shift. Requests never leave [engine_request_min_nm, _max_nm].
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
    ack_timeout_s_ = c.ack_timeout_s;
    step_s_ = c.step_s;
    reset();
  }
  void reset() {
    state_ = HandshakeState::idle;
    waited_s_ = Scalar{};
    request_ = {};
  }
  // Called once per step with what the sequencer wants (mode none: no intervention) and
  // whether the ECU reports an active intervention.
  void update(const EngineRequest<Scalar>& wanted, bool acknowledged, bool allowed) {
    if (!allowed || wanted.mode == InterventionMode::none) {
      request_ = {};
      if (state_ != HandshakeState::unavailable) state_ = HandshakeState::idle;
      waited_s_ = Scalar{};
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
      return;
    }
    if (state_ == HandshakeState::active) return;  // the ECU lags our mode changes briefly
    state_ = HandshakeState::requested;
    waited_s_ += step_s_;
    if (ack_timeout_s_ < waited_s_) {
      state_ = HandshakeState::unavailable;  // fall back to clutch-only shifting
      request_ = {};
    }
  }
  // A new shift may try the ECU again.
  void rearm() {
    if (state_ == HandshakeState::unavailable) state_ = HandshakeState::idle;
    waited_s_ = Scalar{};
  }
  [[nodiscard]] HandshakeState state() const { return state_; }
  [[nodiscard]] bool available() const { return state_ != HandshakeState::unavailable; }
  [[nodiscard]] const EngineRequest<Scalar>& request() const { return request_; }

 private:
  Scalar min_nm_{};
  Scalar max_nm_{};
  Scalar ack_timeout_s_{};
  Scalar step_s_{};
  HandshakeState state_ = HandshakeState::idle;
  Scalar waited_s_{};
  EngineRequest<Scalar> request_{};
};

}  // namespace flyshift::firmware
