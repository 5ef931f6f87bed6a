#include "pss/bridge/ros_node.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <mutex>

namespace pss::bridge {

namespace {

constexpr double kGoalStampStep = 1e-6;  // s; more than a double's step near 2e9 s (2.4e-7)

double wall_now() {
  return ros::WallTime::now().toSec();
}

}  // namespace

struct RosNode::Impl {
  RosNodeOptions options;
  Send send;
  BridgeLog& log;

  std::unique_ptr<ros::NodeHandle> node;
  ros::Subscriber pose_sub, odom_sub, goal_sub;
  ros::WallTimer timer;
  std::unique_ptr<ros::AsyncSpinner> spinner;

  mutable std::mutex mutex;  // the callbacks' state, read by status()
  RosSyncState state;
  TopicWatch watch{0.0, 0.0};
  std::size_t pose_topic = 0, odom_topic = 0, goal_topic = 0;
  std::optional<double> last_sent;  // stamp of the last sample sent
  bool goal_waits = false;          // a goal came before any pose
  bool had_pose = false;
  std::uint64_t sent = 0, on_goal = 0, unchanged = 0, waiting_for_pose = 0;

  Impl(RosNodeOptions o, Send s, BridgeLog& l)
      : options(std::move(o)), send(std::move(s)), log(l) {}

  // a sample now, unless there is none or it is the one sent before (a goal sends anyway)
  void offer(bool goal) {
    std::optional<RosSample> sample;
    {
      const std::lock_guard lock(mutex);
      sample = state.sample();
      if (!sample) {
        // a goal before the first pose goes with that pose
        goal_waits = goal_waits || goal;
        ++waiting_for_pose;
        return;
      }
      goal = goal || goal_waits;
      goal_waits = false;
      if (!goal && last_sent && sample->stamp <= *last_sent) {
        ++unchanged;
        return;
      }
      // a goal before any newer pose or odometry: the server keeps only a newer stamp, so 1 us
      // after the sync before (the robot moves micrometres in that time)
      if (last_sent && sample->stamp <= *last_sent) sample->stamp = *last_sent + kGoalStampStep;
      last_sent = sample->stamp;
      ++sent;
      on_goal += goal ? 1 : 0;
    }
    send(*sample);
  }

  void on_pose(const geometry_msgs::PoseWithCovarianceStamped& m) {
    const auto& p = m.pose.pose;
    bool first = false;
    {
      const std::lock_guard lock(mutex);
      state.pose(
          m.header.stamp.toSec(), p.position.x, p.position.y,
          yaw_from_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w));
      watch.heard(pose_topic, wall_now());
      first = !had_pose;
      had_pose = true;
    }
    // the first pose goes at once (with a goal that came before it)
    if (first) offer(false);
  }
  void on_odom(const nav_msgs::Odometry& m) {
    const auto& p = m.pose.pose;
    const std::lock_guard lock(mutex);
    state.odometry(
        m.header.stamp.toSec(), p.position.x, p.position.y,
        yaw_from_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w),
        m.twist.twist.linear.x, m.twist.twist.angular.z);
    watch.heard(odom_topic, wall_now());
  }
  void on_goal_msg(const geometry_msgs::PoseStamped& m) {
    {
      const std::lock_guard lock(mutex);
      state.goal(m.pose.position.x, m.pose.position.y);
      watch.heard(goal_topic, wall_now());
    }
    offer(true);
  }
  void on_timer() {
    std::vector<std::string> lines;
    {
      const std::lock_guard lock(mutex);
      lines = watch.check(wall_now());
    }
    for (const auto& l : lines) log.line(l);
    offer(false);
  }
};

RosNode::RosNode(RosNodeOptions options, Send send, BridgeLog& log)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(send), log)) {
  std::vector<std::string> args = {"pss_bridge"};
  args.insert(args.end(), impl_->options.ros_args.begin(), impl_->options.ros_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  int argc = static_cast<int>(argv.size());
  ros::init(argc, argv.data(), "pss_bridge", ros::init_options::NoSigintHandler);
}

RosNode::~RosNode() {
  if (impl_->spinner) impl_->spinner->stop();
  impl_->timer.stop();
  impl_->node.reset();
  ros::shutdown();
}

bool RosNode::master_reachable() {
  return ros::master::check();
}
std::string RosNode::master_uri() {
  return ros::master::getURI();
}
std::string RosNode::ns() {
  return ros::this_node::getNamespace();
}

void RosNode::start() {
  Impl& s = *impl_;
  s.node = std::make_unique<ros::NodeHandle>();
  // silent after this long: a few periods, and never less than 5 s
  const double quiet = std::max(5.0, 3.0 * s.options.period);
  {
    const std::lock_guard lock(s.mutex);
    s.watch = TopicWatch(wall_now(), quiet);
    s.pose_topic = s.watch.add(s.node->resolveName(s.options.pose_topic),
                               "geometry_msgs/PoseWithCovarianceStamped");
    s.odom_topic = s.watch.add(s.node->resolveName(s.options.odom_topic), "nav_msgs/Odometry");
    s.goal_topic =
        s.watch.add(s.node->resolveName(s.options.goal_topic), "geometry_msgs/PoseStamped", false);
  }
  const auto hints = ros::TransportHints().tcpNoDelay();
  s.pose_sub = s.node->subscribe(s.options.pose_topic, 10, &Impl::on_pose, &s, hints);
  s.odom_sub = s.node->subscribe(s.options.odom_topic, 50, &Impl::on_odom, &s, hints);
  s.goal_sub = s.node->subscribe(s.options.goal_topic, 10, &Impl::on_goal_msg, &s, hints);
  s.timer = s.node->createWallTimer(ros::WallDuration(s.options.period),
                                    [&s](const ros::WallTimerEvent&) { s.on_timer(); });
  s.spinner = std::make_unique<ros::AsyncSpinner>(1);
  s.spinner->start();
}

nlohmann::ordered_json RosNode::status() const {
  const Impl& s = *impl_;
  const std::lock_guard lock(s.mutex);
  nlohmann::ordered_json topics = nlohmann::ordered_json::object();
  for (const auto& t : s.watch.topics())
    topics[t.name] = {{"type", t.type}, {"messages", t.messages}, {"silent", t.silent}};
  return {{"node", ros::this_node::getName()},
          {"topics", topics},
          {"samples",
           {{"sent", s.sent},
            {"on_goal", s.on_goal},
            {"unchanged", s.unchanged},
            {"waiting_for_pose", s.waiting_for_pose}}}};
}

}  // namespace pss::bridge
