/// \file servo.hpp
/// The joint servo law of every simulated plant that has no physics (the
/// kinematic backend and `robodance sim-robot`): ideal position servos
/// limited in velocity and acceleration, following the trajectory server's
/// commands with a saturated tracker, stepped with exact integration of a
/// constant acceleration per step:
///     e      = commanded - q
///     v_fb   = sign(e) min(k_p |e|, sqrt(2 a |e|))    (can always brake in time)
///     v_des  = clamp(v_ff + v_fb, +-v_max), also braking before the joint limits
///     a_step = clamp((v_des - qdot) / dt, +-a_max)
/// so the simulated joints never exceed their velocity, acceleration or
/// position limits.
#pragma once
#include <vector>

#include "robodance/robot/model.hpp"

namespace robodance::robot {

namespace detail {
/// The law over n joints (servo.cpp); ServoLaw::step is the way in.
int servo_joints(int n, double kp, double dt, const double* q, const double* qd, double* q_out, double* qd_out,
                 const double* r, const double* ff, const double* am, const double* vm, const double* lo,
                 const double* hi, const double* tol);
}  // namespace detail

struct ServoConfig {
  double servo_hz = 100.0;              ///< steps per second (kinematic_backend.hpp says why 100)
  double position_gain_per_s = 20.0;    ///< k_p of the tracker [1/s]
  /// [rad/s^2] for joints whose Model::limits().acceleration is 0: what Baxter's
  /// shoulder can give with an outstretched arm (see robot::baxter()).
  double default_acceleration = 5.0;
  void validate(const char* what) const;  ///< throws Error(what, ...)
};

/// The law for one model's joints (immutable): its limits, read once.
class ServoLaw {
 public:
  /// Throws Error(what, ...) for a bad config or a joint without a positive
  /// velocity limit or with reversed limits.
  ServoLaw(const Model& model, const ServoConfig& cfg, const char* what);

  /// One step of dt seconds of every joint from (q, qd) to (q_out, qd_out)
  /// towards the commands r and v_ff. Returns how many joints start the step
  /// at least their tolerance tol[i] away from their command (the path
  /// tolerance check, fused in: it reads the same error; +inf: unchecked).
  /// No allocation. The outputs must not alias the inputs.
  int step(double dt, const double* q, const double* qd, double* q_out, double* qd_out, const double* r,
           const double* v_ff, const double* tol) const {
    // Inline: the servo loop calls it every step, straight through to the law.
    return detail::servo_joints(size(), cfg_.position_gain_per_s, dt, q, qd, q_out, qd_out, r, v_ff, a_max_.data(),
                                v_max_.data(), lower_.data(), upper_.data(), tol);
  }

  int size() const { return int(v_max_.size()); }
  const ServoConfig& config() const { return cfg_; }

 private:
  ServoConfig cfg_;
  std::vector<double> v_max_, a_max_, lower_, upper_;
};

}  // namespace robodance::robot
