// The simulated Baxter on ROS: two JTAS action servers and the joint states
// of a real-time servo model (ros_sim_robot.hpp).
#include "robodance/sim_robot/ros_sim_robot.hpp"

#include <actionlib/server/simple_action_server.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>
#include <mutex>
#include <thread>

#include "robodance/error.hpp"
#include "robodance/robot/follower.hpp"
#include "robodance/robot/servo.hpp"
#include "robodance/robot/trajectory.hpp"
#include "robodance/robot_ros/ros_convert.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "robodance/sim_robot/goal_check.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::robot {

using Server = actionlib::SimpleActionServer<control_msgs::FollowJointTrajectoryAction>;
using Result = control_msgs::FollowJointTrajectoryResult;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

struct RosSimRobot::Impl {
  Impl(Model m, const RosSimRobotConfig& c) : model(std::move(m)), cfg(c) {}

  const Model model;
  const RosSimRobotConfig cfg;

  ros::CallbackQueue queue;
  std::unique_ptr<ros::NodeHandle> nh;
  std::unique_ptr<ros::AsyncSpinner> spinner;
  ros::Publisher joint_pub;
  std::array<std::unique_ptr<Server>, kArms> servers;
  std::thread servo_thread;
  std::atomic<bool> quit{false};
  std::atomic<bool> publishing{true};
  bool shut_down = false;
  std::mutex shutdown_mutex;

  // Servo state and the trajectory server (mutex).
  mutable std::mutex mutex;
  std::unique_ptr<ServoLaw> law;
  std::unique_ptr<TrajectoryFollower> follower;
  JointVector q, qdot, q_next, qdot_next;
  std::vector<char> jammed;
  std::array<std::string, kArms> path_fault;  ///< set by the servo thread when an arm's goal aborts
  std::vector<SimGoalRecord> records;

  JointVector arm_q(Arm arm) const {
    std::lock_guard<std::mutex> lock(mutex);
    return q.segment(model.arm_offset(arm), model.arm_dof(arm));
  }

  void hold(Arm arm) {
    std::lock_guard<std::mutex> lock(mutex);
    follower->hold(arm, q);
  }

  std::size_t add_record(Arm arm, double stamp) {
    std::lock_guard<std::mutex> lock(mutex);
    SimGoalRecord rec;
    rec.arm = arm;
    rec.received_s = ros_bridge::ros_now_s();
    rec.stamp_s = stamp;
    rec.started_s = kNaN;
    rec.ended_s = kNaN;
    rec.outcome = "ACTIVE";
    records.push_back(rec);
    return records.size() - 1;
  }

  void end_record(std::size_t i, const std::string& outcome, int code, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex);
    records[i].ended_s = ros_bridge::ros_now_s();
    records[i].outcome = outcome;
    records[i].error_code = code;
    records[i].error_string = text;
  }

  void abort(Server& server, std::size_t rec, int code, const std::string& text) {
    Result res;
    res.error_code = code;
    res.error_string = text;
    end_record(rec, "ABORTED", code, text);
    server.setAborted(res, text);
  }

  // True when the goal must end now: preempted by a new goal, cancelled, or shutting down.
  bool interrupted(Server& server) const { return quit || server.isPreemptRequested() || !ros::ok(); }

  // Sleeps until ROS time t; false when interrupted first.
  bool sleep_until(Server& server, double t) {
    while (true) {
      if (interrupted(server)) return false;
      const double left = t - ros_bridge::ros_now_s();
      if (left <= 0.0) return true;
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(left, 0.002)));
    }
  }

  void execute(Arm arm, const Server::GoalConstPtr& goal) {
    Server& server = *servers[std::size_t(arm)];
    const std::size_t rec = add_record(arm, goal->trajectory.header.stamp.toSec());
    const int off = model.arm_offset(arm), n = model.arm_dof(arm);
    const std::vector<std::string> names = ros_bridge::arm_joint_names(model, arm);

    JointVector current, current_v;
    {
      std::lock_guard<std::mutex> lock(mutex);
      current = q.segment(off, n);
      current_v = qdot.segment(off, n);
    }
    ros_bridge::GoalVerdict verdict =
        ros_bridge::check_goal(model, arm, *goal, current, current_v, ros_bridge::ros_now_s(), cfg.max_goal_points);
    if (!verdict.ok()) return abort(server, rec, verdict.error_code, verdict.error_string);
    std::vector<TrajectoryPoint> points = std::move(verdict.points);

    // The goal's own tolerances override the server's, per joint (JTAS rules:
    // 0 keeps the default, a negative value lifts the limit).
    JtasConfig jtas = cfg.follower.jtas;
    if (goal->goal_time_tolerance > ros::Duration(0)) jtas.goal_time_s = goal->goal_time_tolerance.toSec();
    std::vector<double> path_tol(std::size_t(n), jtas.path_tolerance_rad), goal_tol(std::size_t(n), 0.0);
    for (std::size_t i = 0; i < names.size(); ++i) {
      for (const auto& t : goal->path_tolerance)
        if (t.name == names[i] && t.position != 0.0) path_tol[i] = t.position > 0.0 ? t.position : kInf;
      for (const auto& t : goal->goal_tolerance)
        if (t.name == names[i] && t.position > 0.0) goal_tol[i] = t.position;
    }

    const double start = verdict.start_s;
    const JointVector last = points.back().positions;
    try {
      std::lock_guard<std::mutex> lock(mutex);
      path_fault[std::size_t(arm)].clear();
      follower->start(arm, current, std::move(points), start, jtas, path_tol);
    } catch (const Error& e) {
      return abort(server, rec, Result::INVALID_GOAL, e.what());
    }

    auto preempted = [&] {
      hold(arm);
      end_record(rec, "PREEMPTED", Result::SUCCESSFUL, "");
      if (server.isActive()) server.setPreempted();
    };
    if (!sleep_until(server, start)) return preempted();

    control_msgs::FollowJointTrajectoryFeedback fb;
    fb.joint_names = names;
    fb.desired.positions.resize(std::size_t(n));
    fb.desired.velocities.resize(std::size_t(n));
    fb.actual.positions.resize(std::size_t(n));
    fb.error.positions.resize(std::size_t(n));
    // The servo thread runs the goal (follower.hpp); this one reports on it
    // once a tick. A stamp in the past skips ahead, as the JTAS does.
    const double tick_s = 1.0 / jtas.rate_hz;
    for (double t_k = start + tick_s * std::max(0.0, std::floor((ros_bridge::ros_now_s() - start) / tick_s));;
         t_k += tick_s) {
      if (!sleep_until(server, t_k)) return preempted();
      std::string fault;
      bool over = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (std::isnan(records[rec].started_s)) records[rec].started_s = ros_bridge::ros_now_s();
        fault.swap(path_fault[std::size_t(arm)]);
        over = !follower->active(arm);
        for (int i = 0; i < n; ++i) {
          fb.desired.positions[std::size_t(i)] = follower->r()[std::size_t(off + i)];
          fb.desired.velocities[std::size_t(i)] = follower->v_ff()[std::size_t(off + i)];
          fb.actual.positions[std::size_t(i)] = q[off + i];
          fb.error.positions[std::size_t(i)] = fb.desired.positions[std::size_t(i)] - q[off + i];
        }
      }
      if (!fault.empty()) {
        hold(arm);
        return abort(server, rec, Result::PATH_TOLERANCE_VIOLATED, fault);
      }
      if (over) break;
      fb.header.stamp = ros::Time::now();
      fb.desired.time_from_start = ros::Duration(std::max(0.0, t_k - start));
      server.publishFeedback(fb);
    }

    const JointVector end = arm_q(arm);
    for (int i = 0; i < n; ++i)
      if (goal_tol[std::size_t(i)] > 0.0 && std::abs(end[i] - last[i]) > goal_tol[std::size_t(i)])
        return abort(server, rec, Result::GOAL_TOLERANCE_VIOLATED,
                     names[std::size_t(i)] + " ended " + util::fixed(std::abs(end[i] - last[i])) +
                         " rad from its goal");
    end_record(rec, "SUCCEEDED", Result::SUCCESSFUL, "");
    Result res;
    res.error_code = Result::SUCCESSFUL;
    server.setSucceeded(res);
  }

  void servo_loop() {
    const double dt = 1.0 / cfg.servo.servo_hz;
    const int publish_every = std::max(1, int(std::lround(cfg.servo.servo_hz / cfg.publish_hz)));
    sensor_msgs::JointState msg;
    for (int i = 0; i < model.nq(); ++i) msg.name.push_back(model.joint(i).name);
    msg.position.resize(std::size_t(model.nq()));
    msg.velocity.resize(std::size_t(model.nq()));
    auto next = std::chrono::steady_clock::now();
    // Each step is the servo's interval ending at its scheduled time, on the
    // ROS clock: after a stall of this thread the steps catch up, each with
    // the command of its own time, so a stall of the simulator is not taken
    // for the arm falling behind (a path tolerance abort).
    const auto steady0 = next;
    const double ros0 = ros_bridge::ros_now_s();
    for (long step = 0; !quit; ++step) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt));
      std::this_thread::sleep_until(next);
      {
        std::lock_guard<std::mutex> lock(mutex);
        const double t = ros0 + std::chrono::duration<double>(next - steady0).count();
        follower->update(t);
        const auto servo_step = [&] {
          return law->step(dt, q.data(), qdot.data(), q_next.data(), qdot_next.data(), follower->r().data(),
                           follower->v_ff().data(), follower->tolerance().data());
        };
        if (servo_step() > 0) {  // an arm's goal aborts before this step: it holds
          std::array<bool, kArms> before{follower->aborted(Arm::left), follower->aborted(Arm::right)};
          std::string fault;
          follower->check_path(t, q.data(), fault);
          for (int a = 0; a < kArms; ++a)
            if (follower->aborted(Arm(a)) && !before[std::size_t(a)]) path_fault[std::size_t(a)] = fault;
          servo_step();
        }
        for (int i = 0; i < model.nq(); ++i)
          if (jammed[std::size_t(i)]) q_next[i] = q[i], qdot_next[i] = 0.0;
        q.swap(q_next);
        qdot.swap(qdot_next);
        if (step % publish_every == 0)
          for (int i = 0; i < model.nq(); ++i) {
            msg.position[std::size_t(i)] = q[i];
            msg.velocity[std::size_t(i)] = qdot[i];
          }
      }
      if (step % publish_every == 0 && publishing) {
        msg.header.stamp = ros::Time::now();
        ++msg.header.seq;
        joint_pub.publish(msg);
      }
    }
  }
};

RosSimRobot::RosSimRobot(Model model, const RosSimRobotConfig& cfg, JointVector q0)
    : impl_(std::make_unique<Impl>(std::move(model), cfg)) {
  Impl& m = *impl_;
  if (cfg.backend != "kinematic")
    throw Error("sim robot", "backend '" + cfg.backend + "' is not available (there is: kinematic)");
  if (!(cfg.publish_hz > 0.0)) throw Error("sim robot", "publish_hz must be positive");
  const int nq = m.model.nq();
  if (q0.size() == 0) {
    q0.resize(nq);
    for (int i = 0; i < nq; ++i) q0[i] = 0.5 * (m.model.limits(i).lower + m.model.limits(i).upper);
  }
  m.model.check_within_limits(q0, "sim robot: start pose");
  m.law = std::make_unique<ServoLaw>(m.model, cfg.servo, "sim robot");
  m.follower = std::make_unique<TrajectoryFollower>(m.model, cfg.follower, q0);
  m.q = q0;
  m.qdot = m.q_next = m.qdot_next = JointVector::Zero(nq);
  m.jammed.assign(std::size_t(nq), 0);

  ros_bridge::ensure_node(cfg.node_name, /*anonymous=*/false, cfg.ros_args, cfg.connect_timeout_s);
  m.nh = std::make_unique<ros::NodeHandle>();
  m.nh->setCallbackQueue(&m.queue);
  m.spinner = std::make_unique<ros::AsyncSpinner>(1, &m.queue);
  m.spinner->start();
  m.joint_pub = m.nh->advertise<sensor_msgs::JointState>(cfg.joint_states_topic, 10);
  for (int a = 0; a < kArms; ++a) {
    const Arm arm = Arm(a);
    m.servers[std::size_t(a)] = std::make_unique<Server>(
        *m.nh, ros_bridge::action_name(cfg.action_namespace, arm),
        [&m, arm](const Server::GoalConstPtr& goal) { m.execute(arm, goal); }, false);
    m.servers[std::size_t(a)]->start();
  }
  m.servo_thread = std::thread([&m] { m.servo_loop(); });
}

RosSimRobot::~RosSimRobot() { shutdown(); }

void RosSimRobot::shutdown() {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.shutdown_mutex);
  if (m.shut_down) return;
  m.shut_down = true;
  m.quit = true;
  if (m.servo_thread.joinable()) m.servo_thread.join();
  m.joint_pub.shutdown();
  for (auto& s : m.servers)
    if (s) s->shutdown();  // the execute callbacks see quit and return
  if (m.spinner) m.spinner->stop();
  for (auto& s : m.servers) s.reset();
}

void RosSimRobot::set_publishing(bool on) { impl_->publishing = on; }

void RosSimRobot::jam_joint(int joint, bool jammed) {
  Impl& m = *impl_;
  if (joint < 0 || joint >= m.model.nq()) throw Error("sim robot", "no joint " + std::to_string(joint));
  std::lock_guard<std::mutex> lock(m.mutex);
  m.jammed[std::size_t(joint)] = jammed ? 1 : 0;
}

JointVector RosSimRobot::q() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->q;
}

std::vector<SimGoalRecord> RosSimRobot::goals() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->records;
}

const Model& RosSimRobot::model() const { return impl_->model; }

void run_sim_robot(const RosSimRobotConfig& cfg, std::ostream& log, JointVector q0) {
  // Before any thread exists, so that every thread inherits the mask and only
  // sigwait() below sees the signals.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  RosSimRobot robot(baxter(), cfg, std::move(q0));
  const ros::NodeHandle nh;
  log << "sim-robot: " << ros_bridge::node_name() << " serving "
      << nh.resolveName(ros_bridge::action_name(cfg.action_namespace, Arm::left)) << ", "
      << nh.resolveName(ros_bridge::action_name(cfg.action_namespace, Arm::right)) << " and "
      << nh.resolveName(cfg.joint_states_topic) << " (" << cfg.backend << " servos) at " << ros_bridge::master_uri()
      << "; Ctrl-C stops" << std::endl;
  // Woken now and then to see whether ROS shut the node down (a second
  // robot registered under this name): then this one is no longer the robot.
  int sig = 0;
  const timespec period{0, 100 * 1000 * 1000};
  while ((sig = sigtimedwait(&stop_signals, nullptr, &period)) < 0) {
    if (!ros_bridge::node_ok()) {
      robot.shutdown();
      throw Error("sim-robot", "ROS shut the node " + ros_bridge::node_name() +
                                   " down (another node registered with its name?)");
    }
  }
  robot.shutdown();
  log << "sim-robot: stopped (" << (sig == SIGINT ? "SIGINT" : "SIGTERM") << ")" << std::endl;
}

}  // namespace robodance::robot
