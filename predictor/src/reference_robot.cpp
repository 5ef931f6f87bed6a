#include "pss/predictor/reference_robot.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>

#include "pss/predictor/dynamic_window.hpp"
#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

// groups of triangles that share vertices: the separate solids of the mesh
std::vector<std::vector<std::uint32_t>> solids(const TriangleMesh& mesh) {
  std::vector<std::uint32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (const auto& t : mesh.triangles) {
    const auto r0 = find(t[0]);
    parent[find(t[1])] = r0;
    parent[find(t[2])] = r0;
  }
  std::vector<std::vector<std::uint32_t>> groups;
  std::vector<int> group_of(mesh.vertices.size(), -1);
  for (std::uint32_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto root = find(mesh.triangles[i][0]);
    if (group_of[root] < 0) {
      group_of[root] = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[group_of[root]].push_back(i);
  }
  return groups;
}

// A person walking between random places of the floor along planned paths.
struct Person {
  Eigen::Vector2d position;
  std::vector<Eigen::Vector2d> path;  // remaining waypoints
  double pause = 0.0;                 // seconds left standing
  double blocked = 0.0;               // seconds waited for the robot to clear the way
};

class People {
 public:
  People(const ValueIterationPlanner& planner, const ReferenceParams& params,
         const Pose2& robot_start, Rng& rng)
      : planner_(planner), params_(params), rng_(rng) {
    for (int i = 0; i < params.people; ++i) {
      Person p;
      // somewhere free, not on top of the robot
      for (int tries = 0; tries < 200; ++tries) {
        const auto c = random_free_point();
        if (!c) break;
        if ((*c - Eigen::Vector2d(robot_start.x, robot_start.y)).norm() > 2.0) {
          p.position = *c;
          people_.push_back(p);
          break;
        }
      }
    }
    for (auto& p : people_) new_destination(p);
  }

  int count() const { return static_cast<int>(people_.size()); }

  // moves everyone by dt; a person waits while the robot stands close ahead of them
  void step(double dt, const Eigen::Vector2d& robot) {
    for (auto& p : people_) {
      if (p.pause > 0.0) {
        p.pause -= dt;
        continue;
      }
      if (p.path.empty()) {
        p.pause = rng_.uniform(0.0, 4.0);
        new_destination(p);
        continue;
      }
      // the robot stands in the way: wait a little, then go somewhere else
      const Eigen::Vector2d to_next = p.path.front() - p.position;
      const Eigen::Vector2d to_robot = robot - p.position;
      if (to_robot.norm() < 1.0 && to_next.norm() > 1e-9 && to_robot.dot(to_next) > 0.0) {
        p.blocked += dt;
        if (p.blocked > 2.0) {
          p.blocked = 0.0;
          new_destination(p);
        }
        continue;
      }
      p.blocked = 0.0;
      double travel = params_.people_speed * dt;
      while (travel > 0.0 && !p.path.empty()) {
        const Eigen::Vector2d d = p.path.front() - p.position;
        const double len = d.norm();
        if (len <= travel) {
          p.position = p.path.front();
          p.path.erase(p.path.begin());
          travel -= len;
        } else {
          p.position += d * (travel / len);
          travel = 0.0;
        }
      }
    }
  }

  void obstacles(std::vector<DynamicObstacle>& out) const {
    out.clear();
    for (const auto& p : people_) out.push_back({p.position, params_.person_radius});
  }

 private:
  std::optional<Eigen::Vector2d> random_free_point() {
    const OccupancyGrid& g = planner_.inflated_grid();
    for (int tries = 0; tries < 1000; ++tries) {
      const Cell c{static_cast<int>(rng_.uniform() * g.width()),
                   static_cast<int>(rng_.uniform() * g.height())};
      if (g.in_bounds(c) && !g.occupied(c)) return g.center_of(c);
    }
    return std::nullopt;
  }

  void new_destination(Person& p) {
    for (int tries = 0; tries < 5; ++tries) {
      const auto goal = random_free_point();
      if (!goal) return;
      auto plan = planner_.plan(p.position, *goal);
      if (plan.reachable && plan.path.size() >= 2) {
        p.path.assign(plan.path.begin() + 1, plan.path.end());
        return;
      }
    }
  }

  const ValueIterationPlanner& planner_;
  const ReferenceParams& params_;
  Rng& rng_;
  std::vector<Person> people_;
};

}  // namespace

namespace {

// Free-standing solids lower than the walls (and than door frames) with a small footprint, the
// model's furniture, with their boxes.
struct Furniture {
  std::vector<std::vector<std::uint32_t>> pieces;  // triangles of each solid
  std::vector<Eigen::AlignedBox3f> boxes;
};

Furniture find_furniture(const TriangleMesh& mesh, float top) {
  Furniture found;
  for (auto& solid : solids(mesh)) {
    Eigen::AlignedBox3f box;
    for (auto t : solid)
      for (auto v : mesh.triangles[t]) box.extend(mesh.vertices[v]);
    const Eigen::Vector3f size = box.sizes();
    const bool furniture = box.min().z() < 0.1f && box.max().z() > 0.3f &&
                           box.max().z() < std::min(2.0f, 0.95f * top) &&
                           size.x() * size.y() <= 3.0f;
    if (!furniture) continue;
    found.pieces.push_back(std::move(solid));
    found.boxes.push_back(box);
  }
  return found;
}

// groups of boxes that touch (a desk's top and legs, a chair): each moves as one piece; groups
// are indexed by their root, so some are empty
std::vector<std::vector<std::size_t>> touching_groups(
    const std::vector<Eigen::AlignedBox3f>& boxes) {
  std::vector<std::size_t> piece_of(boxes.size());
  std::iota(piece_of.begin(), piece_of.end(), std::size_t{0});
  auto root = [&](std::size_t a) {
    while (piece_of[a] != a) a = piece_of[a] = piece_of[piece_of[a]];
    return a;
  };
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      Eigen::AlignedBox3f grown = boxes[i];
      grown.extend(boxes[i].min() - Eigen::Vector3f::Constant(0.01f))
          .extend(boxes[i].max() + Eigen::Vector3f::Constant(0.01f));
      if (grown.intersects(boxes[j])) piece_of[root(j)] = root(i);
    }
  }
  std::vector<std::vector<std::size_t>> groups(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) groups[root(i)].push_back(i);
  return groups;
}

// moves and turns one group of furniture about its centre by a random amount
void move_group(TriangleMesh& mesh, const Furniture& furniture,
                const std::vector<std::size_t>& group, const ReferenceParams& params, Rng& rng) {
  Eigen::AlignedBox3f box;
  for (auto i : group) box.extend(furniture.boxes[i]);
  const double r = params.furniture_shift * std::sqrt(rng.uniform()),
               a = rng.uniform(0.0, 2.0 * std::numbers::pi);
  const double turn = rng.uniform(-params.furniture_turn, params.furniture_turn);
  const Eigen::Vector2f centre = box.center().head<2>();
  const Eigen::Vector2f shift(static_cast<float>(r * std::cos(a)),
                              static_cast<float>(r * std::sin(a)));
  const float c = static_cast<float>(std::cos(turn)), s = static_cast<float>(std::sin(turn));
  std::vector<char> moved(mesh.vertices.size(), 0);
  for (auto i : group) {
    for (auto t : furniture.pieces[i]) {
      for (auto v : mesh.triangles[t]) {
        if (moved[v]) continue;
        moved[v] = 1;
        const Eigen::Vector2f d = mesh.vertices[v].head<2>() - centre;
        mesh.vertices[v].head<2>() =
            centre + shift + Eigen::Vector2f(c * d.x() - s * d.y(), s * d.x() + c * d.y());
      }
    }
  }
}

// how many unmodelled boxes: as asked, else one per 150 m^2 of free floor (at most 12) where
// the model has no furniture to move
int clutter_count(const World& model, const ReferenceParams& params, int furniture_moved) {
  if (params.clutter >= 0) return params.clutter;
  const double free_area =
      static_cast<double>(model.grid().size() - model.grid().occupied_count()) *
      model.grid().cell_size() * model.grid().cell_size();
  return furniture_moved > 0 ? 0 : std::min(12, static_cast<int>(free_area / 150.0));
}

// up to `count` unmodelled boxes in open floor, away from the start and the goals
void add_clutter(TriangleMesh& mesh, std::vector<Material>& materials, const World& model,
                 const Mission& mission, int count, Rng& rng, WorldDepartures& departures) {
  Material box_material = materials.front();
  box_material.name = "clutter";
  box_material.color = {0.62f, 0.48f, 0.32f};
  materials.push_back(box_material);
  const auto material = static_cast<std::uint32_t>(materials.size() - 1);
  const OccupancyGrid& g = model.grid();
  for (int tries = 0; tries < 2000 && departures.clutter_added < count; ++tries) {
    const Cell cell{static_cast<int>(rng.uniform() * g.width()),
                    static_cast<int>(rng.uniform() * g.height())};
    if (!g.in_bounds(cell) || g.occupied(cell) || model.distance_map().distance(cell) < 1.2f)
      continue;
    const Eigen::Vector2d p = g.center_of(cell);
    bool near_goal = (p - Eigen::Vector2d(mission.start.x, mission.start.y)).norm() < 1.5;
    for (const auto& goal : mission.goals)
      near_goal |= (p - Eigen::Vector2d(goal.x, goal.y)).norm() < 1.5;
    if (near_goal) continue;
    const float half = static_cast<float>(rng.uniform(0.15, 0.3)),
                height = static_cast<float>(rng.uniform(0.5, 1.0));
    const Eigen::Vector3f centre(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
    mesh.add_box(centre - Eigen::Vector3f(half, half, 0.0f),
                 centre + Eigen::Vector3f(half, half, height), material);
    ++departures.clutter_added;
  }
}

}  // namespace

std::unique_ptr<World> make_truer_world(const World& model, const Mission& mission,
                                        const ReferenceParams& params, Rng& rng,
                                        WorldDepartures& departures) {
  TriangleMesh mesh = model.mesh();
  std::vector<Material> materials = model.materials();

  // furniture: each group of touching pieces moved and turned a little
  const Furniture furniture = find_furniture(mesh, model.bounds().max().z());
  for (const auto& group : touching_groups(furniture.boxes)) {
    if (group.empty()) continue;
    move_group(mesh, furniture, group, params, rng);
    ++departures.furniture_moved;
  }

  // clutter: unmodelled boxes in open floor
  const int clutter = clutter_count(model, params, departures.furniture_moved);
  if (clutter > 0) add_clutter(mesh, materials, model, mission, clutter, rng, departures);
  return std::make_unique<World>(model.name() + "-truer", std::move(mesh), std::move(materials),
                                 model.robot(), model.grid_spec());
}

namespace {

// The robot's own navigation: PSS's, or drawn up to +-mismatch from it (a generator of its own,
// so a run without mismatch is the same as ever).
WorldDepartures::Navigation draw_navigation(const ReferenceParams& params, std::uint64_t seed) {
  WorldDepartures::Navigation nav;
  if (params.mismatch > 0.0) {
    Rng mismatch_rng(seed ^ 0x6d69736d61746368ULL);
    for (double* f : {&nav.heading_weight, &nav.clearance_weight, &nav.velocity_weight,
                      &nav.safety_margin, &nav.clearance_horizon, &nav.cruise_speed, &nav.turn_rate,
                      &nav.acc_v, &nav.acc_omega, &nav.lookahead})
      *f = 1.0 + mismatch_rng.uniform(-params.mismatch, params.mismatch);
  }
  return nav;
}

// a run about to start, with its navigation drawn
ReferenceRun starting_run(const ReferenceParams& params, std::uint64_t seed) {
  ReferenceRun run;
  run.departures.navigation = draw_navigation(params, seed);
  return run;
}

// What the robot navigates with: the model's robot and PSS's tuning, times the run's navigation
// factors.
struct OwnNavigation {
  RobotDescription robot;
  DwaParams window;
  DwaLimits limits;  // its own cruise speed and turn rate
  double lookahead = 0.0;
};

OwnNavigation own_navigation(const World& model, const ValueIterationPlanner& planner,
                             const ReferenceParams& params,
                             const WorldDepartures::Navigation& nav) {
  OwnNavigation own;
  own.robot = model.robot();
  own.robot.limits.acc_v *= nav.acc_v;
  own.robot.limits.acc_omega *= nav.acc_omega;
  own.window.heading_weight *= nav.heading_weight;
  own.window.clearance_weight *= nav.clearance_weight;
  own.window.velocity_weight *= nav.velocity_weight;
  own.window.safety_margin *= nav.safety_margin;
  own.window.clearance_horizon *= nav.clearance_horizon;
  own.lookahead = planner.params().lookahead * nav.lookahead;
  const DriveLimits& drive = own.robot.limits;
  own.limits = {std::min(params.cruise_speed * nav.cruise_speed, drive.v_max),
                std::min(params.turn_rate * nav.turn_rate, drive.omega_max), drive.acc_v,
                drive.acc_omega};
  return own;
}

// the goals the model's planner can reach at all, from the start or the goal before, in order;
// the others into `unreachable`
std::vector<int> reachable_goals(const ValueIterationPlanner& planner, const Mission& mission,
                                 std::vector<int>& unreachable) {
  std::vector<int> order;
  Eigen::Vector2d from(mission.start.x, mission.start.y);
  for (int i = 0; i < static_cast<int>(mission.goals.size()); ++i) {
    const Eigen::Vector2d goal(mission.goals[i].x, mission.goals[i].y);
    if (planner.value_function(goal)->reachable(from)) {
      order.push_back(i);
      from = goal;
    } else {
      unreachable.push_back(i);
    }
  }
  return order;
}

// the run's independent random streams, split from its seed in this order
struct Streams {
  explicit Streams(std::uint64_t seed) : root(seed) {}
  Rng root;
  Rng world = root.split(), people = root.split(), sensor = root.split(), noise = root.split();
};

// The reference robot on one mission. Each physics step it
//   1. decides (at its jittered decision times): where its localisation puts it, whether it
//      has arrived or is stuck, and the dynamic window's command on its own sensor readings;
//   2. emits what really happened (the truth, at truth_rate) and the sync message it would
//      send (every sync_period), before the step moves it;
//   3. actuates: the drive follows the commands with a lag, the ground slips, a bump stops it;
// then the people walk on.
class ReferenceRobot {
 public:
  ReferenceRobot(const World& model, const ValueIterationPlanner& planner, const Mission& mission,
                 const ReferenceParams& params, std::uint64_t seed)
      : planner_(planner),
        mission_(mission),
        params_(params),
        rng_(seed),
        run_(starting_run(params, seed)),
        truer_(make_truer_world(model, mission, params, rng_.world, run_.departures)),
        people_(planner, params, mission.start, rng_.people),
        own_(own_navigation(model, planner, params, run_.departures.navigation)),
        sensors_(*truer_),
        dwa_(own_.robot, own_.window),
        order_(reachable_goals(planner, mission, run_.unreachable_goals)),
        truth_{mission.start, 0.0, 0.0} {
    run_.departures.people = people_.count();
    run_.departures.slip_v = rng_.noise.normal(0.0, params.slip_sigma);
    run_.departures.slip_omega = rng_.noise.normal(0.0, params.slip_sigma);
  }
  ReferenceRobot(const ReferenceRobot&) = delete;
  ReferenceRobot& operator=(const ReferenceRobot&) = delete;

  // the whole mission, until its last dwell ends or max_duration
  ReferenceRun run() {
    while (t_ < params_.max_duration) {
      if (!current_goal() && dwell_until_ < t_) break;
      decide();
      emit();
      actuate();
      people_.step(kDt, {truth_.pose.x, truth_.pose.y});
      people_.obstacles(obstacles_);
      t_ += kDt;
    }
    run_.duration = t_;
    return std::move(run_);
  }

 private:
  static constexpr double kDt = 0.02;  // physics step

  // 1. a decision of the robot's navigation, at jittered times
  void decide() {
    if (t_ < next_decision_) return;
    drift_localisation();
    const auto goal = current_goal();
    const Pose2 belief = estimate();
    if (t_ < dwell_until_ || !goal) {
      v_cmd_ = omega_cmd_ = 0.0;
    } else if ((Eigen::Vector2d(belief.x, belief.y) - *goal).norm() < params_.goal_tolerance) {
      // arrived: stay for the dwell, then the next goal
      dwell_until_ = t_ + mission_.goals[order_[goal_slot_]].dwell;
      v_cmd_ = omega_cmd_ = 0.0;
      next_goal(true);
    } else if (stuck(*goal, belief)) {
      run_.abandoned_goals.push_back(order_[goal_slot_]);
      next_goal(false);
    } else {
      steer(*goal, belief);
    }
    next_decision_ += params_.decision_period +
                      rng_.noise.uniform(-params_.decision_jitter, params_.decision_jitter);
  }

  // 2. the truth and the messages it would send, before this step moves it
  void emit() {
    if (t_ >= next_truth_ - 1e-9) {
      run_.truth.push_back({params_.stamp_offset + t_, truth_.pose, truth_.v, truth_.omega});
      next_truth_ += 1.0 / params_.truth_rate;
    }
    if (t_ >= next_sync_ - 1e-9) {
      run_.syncs.push_back(sync_message());
      next_sync_ += params_.sync_period;
    }
  }

  // 3. actuation: the drive follows the commands with a lag, within its acceleration limits;
  // the ground moves the robot by its wheel speeds times (1 + slip)
  void actuate() {
    const Acceleration a = drive_acceleration();
    const Pose2 moved = arc_step(truth_.pose, truth_.v * (1.0 + run_.departures.slip_v),
                                 truth_.omega * (1.0 + run_.departures.slip_omega), kDt);
    // a bump stops it: the true robot never passes through the true world
    if (bumps(moved) && truth_.v > 0.0) {
      truth_.v = 0.0;
    } else {
      run_.length += std::hypot(moved.x - truth_.pose.x, moved.y - truth_.pose.y);
      truth_.pose = {moved.x, moved.y, wrap_angle(moved.theta)};
    }
    const RobotState next =
        step_motion({truth_.pose, truth_.v, truth_.omega}, a, kDt, own_.robot.limits);
    truth_.v = next.v;
    truth_.omega = next.omega;
  }

  // localisation error: a slow random walk around zero
  void drift_localisation() {
    constexpr double keep = 0.95;
    const double fresh = std::sqrt(1.0 - keep * keep);
    loc_error_.x() =
        keep * loc_error_.x() + fresh * rng_.noise.normal(0.0, params_.localisation_sigma);
    loc_error_.y() =
        keep * loc_error_.y() + fresh * rng_.noise.normal(0.0, params_.localisation_sigma);
    loc_error_.z() =
        keep * loc_error_.z() + fresh * rng_.noise.normal(0.0, params_.localisation_theta_sigma);
  }

  // whether the goal has seen no progress (its value falling) for stuck_timeout
  bool stuck(const Eigen::Vector2d& goal, const Pose2& belief) {
    if (!vf_) vf_ = planner_.value_function(goal);
    const double value = vf_->value_at({belief.x, belief.y});
    if (value < best_value_ - 0.05) {
      best_value_ = value;
      last_progress_ = t_;
    }
    return t_ - last_progress_ > params_.stuck_timeout;
  }

  // the dynamic window's command towards the planner's target, on the robot's own readings
  void steer(const Eigen::Vector2d& goal, const Pose2& belief) {
    people_.obstacles(obstacles_);
    sensors_.scan(truth_.pose, &rng_.sensor, readings_, obstacles_);
    dwa_.set_obstacles(readings_);
    const auto target = planner_.target(*vf_, {belief.x, belief.y}, own_.lookahead);
    std::optional<Eigen::Vector2d> target_rf;
    if (target) target_rf = to_robot_frame(belief, *target);
    // approach the goal slowly enough to stop on it
    DwaLimits approach = own_.limits;
    const double to_goal = (Eigen::Vector2d(belief.x, belief.y) - goal).norm();
    approach.v_max =
        std::min(own_.limits.v_max, std::sqrt(2.0 * 0.5 * own_.limits.acc_v * to_goal) + 0.05);
    const DwaDecision d = dwa_.decide(truth_.v, truth_.omega, target_rf, approach);
    v_cmd_ = d.v;
    omega_cmd_ = d.omega;
  }

  void next_goal(bool reached) {
    if (reached) ++run_.goals_reached;
    ++goal_slot_;
    vf_.reset();
    best_value_ = std::numeric_limits<double>::infinity();
    last_progress_ = t_;
  }

  std::optional<Eigen::Vector2d> current_goal() const {
    if (goal_slot_ >= order_.size()) return std::nullopt;
    return goal_position(goal_slot_);
  }

  Eigen::Vector2d goal_position(std::size_t slot) const {
    return Eigen::Vector2d(mission_.goals[order_[slot]].x, mission_.goals[order_[slot]].y);
  }

  // where its localisation puts it
  Pose2 estimate() const {
    return Pose2{truth_.pose.x + loc_error_.x(), truth_.pose.y + loc_error_.y(),
                 wrap_angle(truth_.pose.theta + loc_error_.z())};
  }

  // what the drive's lag makes of the commands, within its acceleration limits
  Acceleration drive_acceleration() const {
    const DriveLimits& limits = own_.robot.limits;
    return {std::clamp((v_cmd_ - truth_.v) / params_.lag_v, -limits.acc_v, limits.acc_v),
            std::clamp((omega_cmd_ - truth_.omega) / params_.lag_omega, -limits.acc_omega,
                       limits.acc_omega)};
  }

  // the sync message it would send now: the localisation's pose, the odometry's velocities
  SyncMessage sync_message() {
    SyncMessage m;
    m.robot = params_.robot_id;
    m.stamp = params_.stamp_offset + t_;
    m.seq = seq_++;
    m.pose = estimate();
    m.v = truth_.v + rng_.noise.normal(0.0, params_.odometry_sigma);
    m.omega = truth_.omega + rng_.noise.normal(0.0, params_.odometry_sigma);
    m.acceleration = drive_acceleration();
    if (const auto g = current_goal(); g && !(t_ < dwell_until_)) {
      m.goal = *g;
    } else if (goal_slot_ > 0 && goal_slot_ <= order_.size()) {
      // dwelling: the goal just reached is still the planner's goal
      m.goal = goal_position(goal_slot_ - 1);
    }
    return m;
  }

  // whether the robot at `moved` touches the true world or a person
  bool bumps(const Pose2& moved) const {
    const Cell c = truer_->grid().cell_of({moved.x, moved.y});
    const double radius = own_.robot.radius;
    const bool collides =
        truer_->grid().blocked(c) || truer_->distance_map().distance(c) < radius - 0.05;
    bool hits_person = false;
    for (const auto& o : obstacles_)
      hits_person |= (o.center - Eigen::Vector2d(moved.x, moved.y)).norm() < o.radius + radius;
    return collides || hits_person;
  }

  // the model, the truer world and the robot's own navigation
  const ValueIterationPlanner& planner_;
  const Mission& mission_;
  const ReferenceParams& params_;
  Streams rng_;
  ReferenceRun run_;  // what it did so far; the members after it fill in its departures
  std::unique_ptr<World> truer_;
  People people_;
  OwnNavigation own_;
  SensorSimulator sensors_;
  DynamicWindow dwa_;
  SensorReadings readings_;
  std::vector<DynamicObstacle> obstacles_;
  std::vector<int> order_;  // the reachable goals, in order
  // its state
  RobotState truth_;
  double t_ = 0.0;
  double v_cmd_ = 0.0, omega_cmd_ = 0.0;
  double next_decision_ = 0.0, next_truth_ = 0.0, next_sync_ = 0.0;
  Eigen::Vector3d loc_error_ = Eigen::Vector3d::Zero();  // x, y, theta of the localisation
  std::size_t goal_slot_ = 0;                            // into order_
  double dwell_until_ = -1.0;
  double best_value_ = std::numeric_limits<double>::infinity(), last_progress_ = 0.0;
  std::uint64_t seq_ = 0;
  std::shared_ptr<const ValueFunction> vf_;  // of the current goal
};

}  // namespace

ReferenceRun simulate_reference_robot(const World& model, const ValueIterationPlanner& planner,
                                      const Mission& mission, const ReferenceParams& params,
                                      std::uint64_t seed) {
  return ReferenceRobot(model, planner, mission, params, seed).run();
}

std::string truth_line(const TruthSample& s) {
  nlohmann::json j = {{"t", s.t}, {"x", s.pose.x},   {"y", s.pose.y}, {"theta", s.pose.theta},
                      {"v", s.v}, {"omega", s.omega}};
  return j.dump();
}

}  // namespace pss
