#include "pss/bridge/ros_sync.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pss::bridge {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

}  // namespace

double yaw_from_quaternion(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

void RosSyncState::pose(double t, double x, double y, double theta) {
  has_pose_ = true;
  pose_t_ = t;
  pose_x_ = x;
  pose_y_ = y;
  pose_theta_ = theta;
}

void RosSyncState::odometry(double t, double x, double y, double theta, double v, double omega) {
  // a clock that jumped back (a bag played again, a restarted robot): start over
  if (!odometry_.empty() && t < odometry_.back().t) odometry_.clear();
  odometry_.push_back({t, x, y, theta, v, omega});
  while (odometry_.front().t < t - kOdometryWindow) odometry_.pop_front();
}

void RosSyncState::goal(double x, double y) {
  goal_ = std::make_pair(x, y);
}

std::optional<RosSyncState::Odom> RosSyncState::odometry_at(double t) const {
  if (odometry_.empty() || t < odometry_.front().t || t > odometry_.back().t) return std::nullopt;
  const auto hi = std::lower_bound(odometry_.begin(), odometry_.end(), t,
                                   [](const Odom& o, double v) { return o.t < v; });
  if (hi->t == t || hi == odometry_.begin()) return *hi;
  const Odom& a = *(hi - 1);
  const Odom& b = *hi;
  const double f = (t - a.t) / (b.t - a.t);
  return Odom{t,
              a.x + f * (b.x - a.x),
              a.y + f * (b.y - a.y),
              wrap(a.theta + f * wrap(b.theta - a.theta)),
              b.v,
              b.omega};
}

std::optional<RosSample> RosSyncState::sample() const {
  if (!has_pose_) return std::nullopt;
  RosSample s;
  s.stamp = s.pose_stamp = pose_t_;
  s.x = pose_x_;
  s.y = pose_y_;
  s.theta = pose_theta_;
  s.goal = goal_;
  if (odometry_.empty()) return s;
  const Odom& newest = odometry_.back();
  s.has_odometry = true;
  s.v = newest.v;
  s.omega = newest.omega;

  // carried forward by the odometry's motion since the pose: (odom at pose)^-1 * newest, in
  // the frame of the pose
  const auto then = odometry_at(pose_t_);
  if (!then || !(newest.t > pose_t_)) return s;
  const double c = std::cos(then->theta), n = std::sin(then->theta);
  const double dx = newest.x - then->x, dy = newest.y - then->y;
  const double rx = c * dx + n * dy, ry = -n * dx + c * dy;
  const double cp = std::cos(pose_theta_), sp = std::sin(pose_theta_);
  s.x = pose_x_ + cp * rx - sp * ry;
  s.y = pose_y_ + sp * rx + cp * ry;
  s.theta = wrap(pose_theta_ + wrap(newest.theta - then->theta));
  s.stamp = newest.t;
  s.carried = true;
  return s;
}

std::size_t TopicWatch::add(std::string name, std::string type, bool steady) {
  topics_.push_back({std::move(name), std::move(type), steady});
  return topics_.size() - 1;
}

void TopicWatch::heard(std::size_t topic, double now) {
  Topic& t = topics_[topic];
  if (t.messages++ == 0) t.first = now;
  t.last = now;
}

std::vector<std::string> TopicWatch::check(double now) {
  std::vector<std::string> lines;
  for (auto& t : topics_) {
    const double since = now - (t.messages > 0 ? t.last : start_);
    const bool silent = since > quiet_ && (t.steady || t.messages == 0);
    if (silent == t.silent) continue;
    t.silent = silent;
    if (silent) t.messages_before_silence = t.messages;
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.0f", silent ? since : t.first - start_);
    if (silent && t.messages == 0 && !t.steady)
      lines.push_back("no goal yet on " + t.name + " (" + t.type +
                      "): syncs carry none until one comes");
    else if (silent && t.messages == 0)
      lines.push_back("no message on " + t.name + " (" + t.type + ") in " + seconds +
                      " s: is it published, under this name (rostopic list)?");
    else if (silent)
      lines.push_back("nothing on " + t.name + " for " + seconds + " s (" +
                      std::to_string(t.messages) + " messages before)");
    else if (t.steady && t.messages_before_silence == 0)
      lines.push_back("first message on " + t.name + " after " + seconds + " s");
    else if (t.steady)
      lines.push_back("messages on " + t.name + " again");
  }
  return lines;
}

}  // namespace pss::bridge
