#include "robodance/robot/kinematic_backend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::robot {
namespace {

const char* const kWhat = "kinematic backend";
// Times are sums of beat times: two times this close are the same instant.
constexpr double kTimeEpsilon = 1e-9;

JointVector mid_range(const Model& m) {
  if (m.nq() == 0) throw Error(kWhat, "the model has no joints");
  JointVector q(m.nq());
  for (int i = 0; i < m.nq(); ++i) q[i] = 0.5 * (m.limits(i).lower + m.limits(i).upper);
  return q;
}

}  // namespace

KinematicBackend::KinematicBackend(Model model, const KinematicConfig& cfg)
    : model_(std::move(model)),
      cfg_(cfg),
      law_(model_, cfg_.servo, kWhat),
      q_(mid_range(model_)),
      qdot_(JointVector::Zero(model_.nq())),
      follower_(model_, cfg_.follower, q_),
      q_next_(JointVector::Zero(model_.nq())),
      qdot_next_(JointVector::Zero(model_.nq())) {}

void KinematicBackend::go_to(const JointVector& q) {
  model_.check_within_limits(q, std::string(kWhat) + ": go_to");
  q_ = q;
  qdot_.setZero();
  clock_s_ = 0.0;
  follower_.hold(q);
}

void KinematicBackend::stop() {
  qdot_.setZero();
  follower_.hold(q_);
}

void KinematicBackend::set_recording(double hz) {
  util::require(std::isfinite(hz) && hz >= 0.0, kWhat, "recording rate", "finite and >= 0 Hz", hz);
  record_hz_ = hz;
}

MoveResult KinematicBackend::execute(const MoveCommand& cmd) {
  check_move_command(model_, cmd, clock_s_, kWhat);
  MoveResult res;
  std::vector<JointSample>* trace = record_hz_ > 0.0 ? &res.trace : nullptr;
  std::string fault;
  const Seconds start = std::max(cmd.start_s, clock_s_);
  // The goal in force (or the hold) runs until the new stamp. Where the arms
  // are then must be where the command was checked from; if not, the backend
  // is put back as it was and the command refused.
  // (Kept in members: copying into them allocates nothing after the first move.)
  q_saved_ = q_, qdot_saved_ = qdot_;
  follower_.save(saved_);
  const Seconds clock0 = clock_s_;
  advance_to(start, trace, fault);
  if (const std::string why = from_mismatch(model_, cmd, q_, start, cfg_.follower.from_tolerance_rad); !why.empty()) {
    q_ = q_saved_, qdot_ = qdot_saved_, clock_s_ = clock0;
    follower_.restore(saved_);
    throw Error(kWhat, why);
  }
  // The client computed the goals from the position it measured (cmd.from),
  // with the stamp it asked for: a late start shifts nothing but the stamp.
  follower_.start(model_, q_, cmd, start);
  advance_to(start + cmd.duration_s, trace, fault);

  res.reached = reached(model_, q_, cmd.target, cfg_.follower.reach_tolerance_rad);
  res.q_end = q_;
  res.fault = fault;
  return res;
}

void KinematicBackend::servo_step(double dt, std::string& fault) {
  const auto step = [&] {
    return law_.step(dt, q_.data(), qdot_.data(), q_next_.data(), qdot_next_.data(), follower_.r().data(),
                     follower_.v_ff().data(), follower_.tolerance().data());
  };
  // A joint outside its path tolerance aborts its arm's goal before this
  // step (the arm holds): the rare case, stepped again from the same state.
  if (step() > 0) {
    follower_.check_path(clock_s_, q_.data(), fault);
    step();
  }
  q_.swap(q_next_);
  qdot_.swap(qdot_next_);
}

void KinematicBackend::advance_to(Seconds t_end, std::vector<JointSample>* trace, std::string& fault) {
  const double servo_hz = cfg_.servo.servo_hz;
  while (clock_s_ < t_end - kTimeEpsilon) {
    follower_.update(clock_s_);
    // Nothing moves any more: skip to the end, recording the stillness. (The
    // "+ 0.0" below turns ceil(-1e-9) = -0 into 0: no "-0" in a trace.)
    if (!follower_.active() && qdot_.isZero(0.0) && q_ == follower_.held()) {
      if (trace) {
        for (double k = (std::ceil(clock_s_ * record_hz_ - kTimeEpsilon) + 0.0); k / record_hz_ < t_end - kTimeEpsilon; k += 1.0)
          trace->push_back({k / record_hz_, q_});
      }
      clock_s_ = t_end;
      break;
    }
    double next = t_end;
    if (trace) {
      const double k = (std::ceil(clock_s_ * record_hz_ - kTimeEpsilon) + 0.0);
      const double t_rec = k / record_hz_;
      if (std::abs(t_rec - clock_s_) <= kTimeEpsilon) {
        trace->push_back({clock_s_, q_});
        next = std::min(next, (k + 1.0) / record_hz_);
      } else {
        next = std::min(next, t_rec);
      }
    }
    next = std::min(next, (std::floor(clock_s_ * servo_hz + kTimeEpsilon) + 1.0) / servo_hz);
    next = std::min(next, follower_.next_start_s());
    servo_step(next - clock_s_, fault);
    clock_s_ = next;
  }
  if (clock_s_ < t_end) clock_s_ = t_end;
}

}  // namespace robodance::robot
