// The ROS 1 backend: Baxter's JTAS per arm, judged from /robot/joint_states.
// The timeline of a move and the safety rules are in ros_backend.hpp.
#include "robodance/robot_ros/ros_backend.hpp"

#include <actionlib/client/simple_action_client.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot_ros/ros_convert.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::robot {

using Client = actionlib::SimpleActionClient<control_msgs::FollowJointTrajectoryAction>;
using GoalState = actionlib::SimpleClientGoalState;
using SteadyClock = std::chrono::steady_clock;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

// "left_e1 is 0.120 rad away" for the worst joint of `arm` (or of all joints with arm < 0).
std::pair<int, double> worst_joint(const Model& model, const JointVector& a, const JointVector& b, int arm) {
  int begin = 0, end = model.nq();
  if (arm >= 0) {
    begin = model.arm_offset(Arm(arm));
    end = begin + model.arm_dof(Arm(arm));
  }
  std::pair<int, double> worst{begin, 0.0};
  for (int i = begin; i < end; ++i) {
    const double d = std::abs(a[i] - b[i]);
    if (d > worst.second) worst = {i, d};
  }
  return worst;
}

double longest_profile(const MoveCommand& cmd) { return std::max(cmd.profile_s[0], cmd.profile_s[1]); }

}  // namespace

struct RosBackend::Impl {
  Impl(Model m, const RosBackendConfig& c) : model(std::move(m)), cfg(c) {}

  const Model model;
  const RosBackendConfig cfg;

  ros::CallbackQueue queue;
  std::unique_ptr<ros::NodeHandle> nh;
  std::unique_ptr<ros::AsyncSpinner> spinner;
  ros::Subscriber joint_sub;
  std::array<std::unique_ptr<Client>, kArms> clients;

  // Joint state, written by the subscriber.
  mutable std::mutex state_mutex;
  JointVector q_latest;
  bool have_state = false;
  SteadyClock::time_point state_time;
  ros_bridge::JointStateReader reader{cfg.state_limit_margin_rad};
  JointVector q_scratch;
  std::string state_problem;  // the first bad state, "" while none
  std::string state_publisher;  // who sends the arm's joints (the first sender)
  double last_stamp_s = 0.0;
  long skipped_states = 0;  // messages naming no arm joint since the last good state
  std::string topic;  // joint_states_topic, resolved

  // Master liveness, written by the master thread.
  std::atomic<double> master_ok_s{0.0};  // steady seconds of the last answer
  SteadyClock::time_point steady_zero = SteadyClock::now();

  // Fault state.
  mutable std::mutex fault_mutex;
  std::string fault;
  std::atomic<bool> faulted{false};
  std::atomic<bool> in_flight{false};   // goals out whose failure is a fault
  std::atomic<bool> monitoring{false};  // joint states and master watched
  std::atomic<bool> quit{false};
  std::thread monitor_thread, master_thread;

  bool homed = false;
  double epoch_s = 0.0;  // ROS time of clock 0
  std::function<Seconds()> track_clock;  // set_clock(); empty: ROS time since epoch_s
  double track_seen_s = kNaN;            // the last reading of track_clock, and when it changed
  SteadyClock::time_point track_moved;
  double record_hz = 0.0;

  // Lock order: client_mutex, then actionlib's own locks. stats_mutex is
  // taken inside actionlib's callbacks, so it is never held while calling
  // into a client. client_mutex keeps the monitor's polling away from
  // sendGoal(), during which a SimpleActionClient briefly has no goal (LOST).
  mutable std::mutex client_mutex;
  mutable std::mutex stats_mutex;
  bool any_goal = false;  // (client_mutex) getState() is meaningful
  RosStats stats;

  double steady_now() const { return std::chrono::duration<double>(SteadyClock::now() - steady_zero).count(); }
  double clock() const { return track_clock ? track_clock() : ros_bridge::ros_now_s() - epoch_s; }
  Seconds settle() const { return cfg.lead_s + cfg.handover_s + cfg.goal_time_s; }

  void on_joint_state(const ros::MessageEvent<sensor_msgs::JointState const>& event) {
    const sensor_msgs::JointState& msg = *event.getMessage();
    std::lock_guard<std::mutex> lock(state_mutex);
    if (!state_problem.empty()) return;  // the first problem is the fault; nothing after it counts
    auto bad = [&](const std::string& why) { state_problem = topic + ": " + why; };
    const auto outcome = reader.read(model, msg, q_scratch);
    if (outcome == ros_bridge::JointStateReader::Outcome::skipped) {
      ++skipped_states;
      return;
    }
    if (outcome == ros_bridge::JointStateReader::Outcome::bad) return bad(reader.problem());
    const std::string& from = event.getPublisherName();
    if (state_publisher.empty()) state_publisher = from;
    if (from != state_publisher)
      return bad("arm joints from " + from + " as well as " + state_publisher + " (two robots on one topic?)");
    const double stamp = msg.header.stamp.toSec(), now = ros_bridge::ros_now_s();
    if (stamp == 0.0) return bad("a state with no header.stamp");
    if (now - stamp > cfg.state_timeout_s)
      return bad("a state stamped " + util::fixed(now - stamp, 2) + " s ago (stale, or the robot's clock is behind)");
    if (stamp - now > cfg.state_timeout_s)
      return bad("a state stamped " + util::fixed(stamp - now, 2) + " s ahead (is the robot's clock synchronised?)");
    if (stamp < last_stamp_s)
      return bad("stamps went back " + util::fixed(last_stamp_s - stamp, 4) + " s (out of order)");
    last_stamp_s = stamp;
    skipped_states = 0;
    q_latest = q_scratch;
    have_state = true;
    state_time = SteadyClock::now();
  }

  std::string state_fault() const {
    std::lock_guard<std::mutex> lock(state_mutex);
    return state_problem;
  }

  // Refuses to send on a state older than state_max_age_s (a fault).
  void require_fresh_state(const char* what) {
    double age;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      age = seconds_since(state_time);
    }
    if (age > cfg.state_max_age_s) {
      fail(std::string(what) + ": the latest " + topic + " is " + util::fixed(age, 2) + " s old (more than " +
           util::fixed(cfg.state_max_age_s, 2) + " s); nothing sent");
      throw_fault();
    }
  }

  // Records a fault and stops the robot: cancels every goal on both servers.
  // Safe from any thread; the first reason wins.
  void fail(const std::string& reason) {
    {
      std::lock_guard<std::mutex> lock(fault_mutex);
      if (faulted) return;
      fault = reason;
      faulted = true;
    }
    cancel_all();
    ROS_ERROR_STREAM("robodance ros backend: " << reason << "; goals cancelled, arms holding");
  }

  void cancel_all() {
    in_flight = false;  // first: the PREEMPTED states that follow are ours
    std::lock_guard<std::mutex> lock(client_mutex);
    for (auto& c : clients)
      if (c) c->cancelAllGoals();
  }

  [[noreturn]] void throw_fault() const {
    std::lock_guard<std::mutex> lock(fault_mutex);
    throw Error("ros backend", fault);
  }

  void check_usable() const {
    if (faulted) throw_fault();
  }

  // What is wrong now, or "" (joint states, master, SIGINT, goal states).
  std::string check_health() {
    if (ros_bridge::sigint_requested()) return "interrupted (SIGINT)";
    if (std::string bad = state_fault(); !bad.empty()) return bad;
    if (!ros_bridge::node_ok())
      return "ROS shut this node (" + ros_bridge::node_name() + ") down (did another node take its name?)";
    if (monitoring) {
      double age;
      long skipped;
      {
        std::lock_guard<std::mutex> lock(state_mutex);
        age = have_state ? seconds_since(state_time) : 0.0;
        skipped = skipped_states;
      }
      if (age > cfg.state_timeout_s && skipped > 0)
        return topic + ": no state naming the arm joints for " + util::fixed(age, 2) + " s (" +
               std::to_string(skipped) + " messages named none of them)";
      if (age > cfg.state_timeout_s)
        return topic + " silent for " + util::fixed(age, 2) + " s (the robot stopped reporting)";
      const double master_age = steady_now() - master_ok_s.load();
      if (master_age > cfg.master_timeout_s)
        return "lost the ROS master at " + ros_bridge::master_uri() + " (no answer for " + util::fixed(master_age, 2) +
               " s)";
    }
    if (in_flight) {
      std::lock_guard<std::mutex> lock(client_mutex);
      for (int a = 0; a < kArms && in_flight; ++a) {
        const GoalState st = clients[std::size_t(a)]->getState();
        if (st == GoalState::PENDING || st == GoalState::ACTIVE || st == GoalState::SUCCEEDED) continue;
        std::string detail;
        if (auto r = clients[std::size_t(a)]->getResult()) {
          if (r->error_code == control_msgs::FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED)
            detail = " (PATH_TOLERANCE_VIOLATED)";
          else if (r->error_code != 0)
            detail = " (error_code " + std::to_string(r->error_code) + ")";
          if (!r->error_string.empty()) detail += ": " + r->error_string;
        }
        if (detail.empty() && !st.getText().empty()) detail = ": " + st.getText();
        return std::string(to_string(Arm(a))) + " arm's goal " + st.toString() + " by the robot" + detail;
      }
    }
    return "";
  }

  void monitor_loop() {
    while (!quit) {
      if (!faulted) {
        const std::string problem = check_health();
        if (!problem.empty()) fail(problem);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  void master_loop() {
    while (!quit) {
      if (ros_bridge::master_alive()) master_ok_s = steady_now();
      const auto until = SteadyClock::now() + std::chrono::duration<double>(cfg.master_check_period_s);
      while (!quit && SteadyClock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  JointVector latest_state() const {
    std::lock_guard<std::mutex> lock(state_mutex);
    return q_latest;
  }

  // Sleeps until the backend clock reaches t, watching for faults (throws)
  // and recording the trace.
  void wait_until(double t, std::vector<JointSample>* trace, double& next_sample) {
    while (true) {
      if (faulted) throw_fault();
      const double now = clock();
      if (track_clock) {
        if (now != track_seen_s) {
          track_seen_s = now;
          track_moved = SteadyClock::now();
        } else if (seconds_since(track_moved) > cfg.clock_timeout_s) {
          fail("the dance clock stopped at " + util::fixed(now) + " s for " + util::fixed(cfg.clock_timeout_s, 2) +
               " s (the music stopped?)");
          throw_fault();
        }
      }
      if (trace && record_hz > 0.0 && now >= next_sample) {
        trace->push_back({now, latest_state()});
        next_sample += 1.0 / record_hz;
        if (next_sample < now) next_sample = now + 1.0 / record_hz;
      }
      if (now >= t) return;
      double step = std::min(t - now, 0.002);
      if (trace && record_hz > 0.0) step = std::min(step, std::max(next_sample - now, 0.0));
      std::this_thread::sleep_for(std::chrono::duration<double>(std::max(step, 1e-4)));
    }
  }

  // Sends both arms' goals for `cmd` from `from`, stamped at backend clock start_s.
  void send(const JointVector& from, const MoveCommand& cmd, double start_s) {
    check_usable();
    // Never a stamp in the past (the JTAS would jump): a thread that woke up
    // this late starts the move late instead.
    if (start_s - clock() < 0.5 * cfg.min_lead_s) {
      start_s = clock() + cfg.lead_s;
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++stats.late_starts;
    }
    // An outside clock: stamp where ROS time will be when it reads start_s.
    if (track_clock) epoch_s = ros_bridge::ros_now_s() - track_clock();
    const double stamp = epoch_s + start_s;
    record_outcomes();
    std::size_t move;
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      RosMoveTiming t;
      t.stamp_s = stamp;
      t.sent_s = ros_bridge::ros_now_s();
      t.start_lag_s = {kNaN, kNaN};
      t.accept_latency_s = {kNaN, kNaN};
      stats.moves.push_back(t);
      move = stats.moves.size() - 1;
    }
    std::array<control_msgs::FollowJointTrajectoryGoal, kArms> goals;
    for (int a = 0; a < kArms; ++a)
      goals[std::size_t(a)] = ros_bridge::make_goal(
          model, Arm(a), goal_points(model, from, cmd, Arm(a), cfg.goal_points), stamp, cfg.goal_time_s);
    std::lock_guard<std::mutex> clients_lock(client_mutex);
    for (int a = 0; a < kArms; ++a) {
      const auto& goal = goals[std::size_t(a)];
      const auto sent = SteadyClock::now();
      clients[std::size_t(a)]->sendGoal(
          goal, Client::SimpleDoneCallback(),
          [this, move, a, sent]() {
            std::lock_guard<std::mutex> lock(stats_mutex);
            stats.moves[move].accept_latency_s[std::size_t(a)] = seconds_since(sent);
          },
          [this, move, a, stamp](const control_msgs::FollowJointTrajectoryFeedbackConstPtr& fb) {
            std::lock_guard<std::mutex> lock(stats_mutex);
            double& lag = stats.moves[move].start_lag_s[std::size_t(a)];
            if (std::isnan(lag)) lag = fb->header.stamp.toSec() - stamp;
          });
      std::lock_guard<std::mutex> stats_lock(stats_mutex);
      ++stats.goals_sent;
    }
    any_goal = true;
    in_flight = true;
  }

  // The latest move's goal states into its stats.
  void record_outcomes() {
    std::array<std::string, kArms> states;
    {
      std::lock_guard<std::mutex> lock(client_mutex);
      if (!any_goal) return;
      for (int a = 0; a < kArms; ++a) states[std::size_t(a)] = clients[std::size_t(a)]->getState().toString();
    }
    std::lock_guard<std::mutex> lock(stats_mutex);
    if (!stats.moves.empty()) stats.moves.back().outcome = states;
  }

  bool goals_succeeded() const {
    std::lock_guard<std::mutex> lock(client_mutex);
    for (const auto& c : clients)
      if (c->getState() != GoalState::SUCCEEDED) return false;
    return true;
  }
};

RosBackend::RosBackend(Model model, const RosBackendConfig& cfg)
    : impl_(std::make_unique<Impl>(std::move(model), cfg)) {
  Impl& m = *impl_;
  if (cfg.lead_s <= 0.0 || cfg.min_lead_s <= 0.0 || cfg.min_lead_s > cfg.lead_s || cfg.handover_s < 0.0 ||
      cfg.goal_time_s < 0.0 || cfg.state_timeout_s <= 0.0 || cfg.home_velocity_rad_s <= 0.0 || cfg.goal_points < 2)
    throw Error("ros backend",
                "invalid configuration (needs 0 < min_lead_s <= lead_s, state_timeout_s and "
                "home_velocity_rad_s > 0, goal_points >= 2)");
  ros_bridge::ensure_node(cfg.node_name, cfg.anonymous_name, cfg.ros_args, cfg.connect_timeout_s);
  if (cfg.handle_sigint) ros_bridge::install_sigint_handler();

  m.nh = std::make_unique<ros::NodeHandle>();
  m.nh->setCallbackQueue(&m.queue);
  m.spinner = std::make_unique<ros::AsyncSpinner>(1, &m.queue);
  m.spinner->start();
  m.topic = m.nh->resolveName(cfg.joint_states_topic);
  // A short queue: a flood of states is dropped in roscpp (the oldest
  // first), so it costs neither memory nor the actions' callbacks their turn.
  ros::SubscribeOptions sub;
  sub.initByFullCallbackType<const ros::MessageEvent<sensor_msgs::JointState const>&>(
      cfg.joint_states_topic, 20,
      [&m](const ros::MessageEvent<sensor_msgs::JointState const>& e) { m.on_joint_state(e); });
  sub.transport_hints = ros::TransportHints().tcpNoDelay();
  m.joint_sub = m.nh->subscribe(sub);
  for (int a = 0; a < kArms; ++a)
    m.clients[std::size_t(a)] =
        std::make_unique<Client>(*m.nh, ros_bridge::action_name(cfg.action_namespace, Arm(a)), false);

  const auto give_up = SteadyClock::now() + std::chrono::duration<double>(cfg.connect_timeout_s);
  auto remaining = [&] { return std::max(0.0, std::chrono::duration<double>(give_up - SteadyClock::now()).count()); };
  for (int a = 0; a < kArms; ++a)
    if (!m.clients[std::size_t(a)]->waitForServer(ros::Duration(std::max(remaining(), 0.01))))
      throw Error("ros backend", "no action server " +
                                     m.nh->resolveName(ros_bridge::action_name(cfg.action_namespace, Arm(a))) +
                                     " within " + util::fixed(cfg.connect_timeout_s, 1) + " s (is the robot enabled?)");
  while (true) {
    {
      std::lock_guard<std::mutex> lock(m.state_mutex);
      if (m.have_state) break;
      if (!m.state_problem.empty()) throw Error("ros backend", m.state_problem);
    }
    if (remaining() <= 0.0)
      throw Error("ros backend", "no message on " + m.topic + " naming all " +
                                     std::to_string(m.model.nq()) + " arm joints within " +
                                     util::fixed(cfg.connect_timeout_s, 1) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  m.epoch_s = ros_bridge::ros_now_s();
  m.master_ok_s = m.steady_now();
  m.monitoring = true;
  m.master_thread = std::thread([&m] { m.master_loop(); });
  m.monitor_thread = std::thread([&m] { m.monitor_loop(); });
}

RosBackend::~RosBackend() {
  Impl& m = *impl_;
  m.quit = true;
  if (m.monitor_thread.joinable()) m.monitor_thread.join();
  if (m.master_thread.joinable()) m.master_thread.join();
  if (m.spinner) m.spinner->stop();
  for (auto& c : m.clients) c.reset();
  m.joint_sub.shutdown();
  if (m.cfg.handle_sigint) ros_bridge::release_sigint_handler();
}

const Model& RosBackend::model() const { return impl_->model; }
const RosBackendConfig& RosBackend::config() const { return impl_->cfg; }
Seconds RosBackend::clock_s() const { return impl_->clock(); }
Seconds RosBackend::settle_s() const { return impl_->settle(); }

bool RosBackend::interrupted() const { return impl_->cfg.handle_sigint && ros_bridge::sigint_requested(); }

void RosBackend::set_clock(std::function<Seconds()> track_time_s) {
  Impl& m = *impl_;
  m.track_clock = std::move(track_time_s);
  m.track_seen_s = kNaN;
  m.track_moved = SteadyClock::now();
}

std::string RosBackend::fault() const {
  std::lock_guard<std::mutex> lock(impl_->fault_mutex);
  return impl_->fault;
}

RosStats RosBackend::stats() const {
  impl_->record_outcomes();
  std::lock_guard<std::mutex> lock(impl_->stats_mutex);
  return impl_->stats;
}

void RosBackend::set_recording(double hz) { impl_->record_hz = hz > 0.0 ? hz : 0.0; }

JointVector RosBackend::observe() {
  Impl& m = *impl_;
  m.check_usable();
  return m.latest_state();
}

void RosBackend::go_to(const JointVector& q) {
  Impl& m = *impl_;
  m.check_usable();
  m.track_clock = nullptr;  // homing runs on ROS time; the clock restarts at 0
  m.model.check_within_limits(q, "ros backend: go_to pose");
  m.require_fresh_state("go_to");
  const JointVector from = m.latest_state();
  // A quintic over T peaks at 1.875 |dq| / T: slow enough for every joint.
  double T = m.cfg.home_min_duration_s;
  for (int i = 0; i < m.model.nq(); ++i)
    T = std::max(T, kMinJerkPeakVelocity * std::abs(q[i] - from[i]) / m.cfg.home_velocity_rad_s);
  const double start = m.clock() + m.cfg.lead_s;
  const MoveCommand cmd = make_move_command(m.model, from, q, start, T, m.cfg.command);
  m.send(from, cmd, start);

  // Wait for both goals to finish (or a fault), with room for a slow robot.
  const double give_up = start + longest_profile(cmd) + m.cfg.goal_time_s + 2.0;
  double no_sample = std::numeric_limits<double>::infinity();
  while (!m.goals_succeeded()) {
    if (m.clock() > give_up) {
      m.fail("go_to: the goals did not finish within " + util::fixed(give_up - start, 1) + " s");
      m.throw_fault();
    }
    m.wait_until(m.clock() + 0.005, nullptr, no_sample);
  }
  const JointVector reached = m.latest_state();
  const auto [j, err] = worst_joint(m.model, reached, q, -1);
  if (err > m.cfg.reach_tolerance_rad) {
    m.fail("go_to: the arms stopped " + util::fixed(err) + " rad from the pose (" + m.model.joint(j).name + ")");
    m.throw_fault();
  }
  m.homed = true;
  m.epoch_s = ros_bridge::ros_now_s();
}

MoveResult RosBackend::execute(const MoveCommand& cmd) {
  Impl& m = *impl_;
  m.check_usable();
  if (!m.homed)
    throw Error("ros backend", "go_to() the dance's start pose before the first move (arms at unknown speed)");
  if (cmd.target.size() != m.model.nq() || cmd.from.size() != m.model.nq())
    throw Error("ros backend", "command of " + std::to_string(cmd.target.size()) + " joints for a model of " +
                                   std::to_string(m.model.nq()) + " (use make_move_command)");
  if (!(cmd.duration_s > 0.0))
    throw Error("ros backend", "command with duration " + util::fixed(cmd.duration_s) + " s");

  const double deadline = cmd.start_s + cmd.duration_s;
  double start = cmd.start_s;
  if (start - m.cfg.min_lead_s < m.clock()) {
    start = m.clock() + m.cfg.lead_s;
    std::lock_guard<std::mutex> lock(m.stats_mutex);
    ++m.stats.late_starts;
  }
  // The profile ends settle_s() before the deadline (ros_backend.hpp, step 2),
  // checked by the gate again on that timing; a refusal sends nothing.
  const double window = std::max(deadline - m.settle() - start, 0.1);
  const MoveCommand sent = make_move_command(m.model, cmd.from, cmd.target, start, window, m.cfg.command);
  const double judge = std::max(deadline - m.cfg.lead_s - m.cfg.handover_s, start);

  MoveResult result;
  double next_sample = m.clock();
  std::vector<JointSample>* trace = m.record_hz > 0.0 ? &result.trace : nullptr;
  m.wait_until(start - m.cfg.lead_s, trace, next_sample);

  m.require_fresh_state("execute");
  const JointVector now_q = m.latest_state();
  const auto [j, off] = worst_joint(m.model, now_q, cmd.from, -1);
  if (off > m.cfg.from_tolerance_rad) {
    m.fail("refused a move checked from elsewhere: " + m.model.joint(j).name + " is " + util::fixed(off) +
           " rad from the command's start");
    m.throw_fault();
  }
  m.send(cmd.from, sent, start);

  m.wait_until(judge, trace, next_sample);
  result.q_end = m.latest_state();
  for (int a = 0; a < kArms; ++a)
    result.reached[std::size_t(a)] =
        worst_joint(m.model, result.q_end, cmd.target, a).second <= m.cfg.reach_tolerance_rad;
  // A goal still running here is taken over by the next move's goals; until
  // then the monitor still watches it.
  return result;
}

void RosBackend::stop() {
  Impl& m = *impl_;
  m.cancel_all();
  m.homed = false;
}

}  // namespace robodance::robot
