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

std::unique_ptr<World> make_truer_world(const World& model, const Mission& mission,
                                        const ReferenceParams& params, Rng& rng,
                                        WorldDepartures& departures) {
  TriangleMesh mesh = model.mesh();
  std::vector<Material> materials = model.materials();
  const float top = model.bounds().max().z();

  // furniture: free-standing solids lower than the walls (and than door frames) with a small
  // footprint; solids that touch (a desk's top and legs, a chair) move as one piece
  std::vector<std::vector<std::uint32_t>> pieces;
  std::vector<Eigen::AlignedBox3f> boxes;
  for (auto& solid : solids(mesh)) {
    Eigen::AlignedBox3f box;
    for (auto t : solid)
      for (auto v : mesh.triangles[t]) box.extend(mesh.vertices[v]);
    const Eigen::Vector3f size = box.sizes();
    const bool furniture = box.min().z() < 0.1f && box.max().z() > 0.3f &&
                           box.max().z() < std::min(2.0f, 0.95f * top) &&
                           size.x() * size.y() <= 3.0f;
    if (!furniture) continue;
    pieces.push_back(std::move(solid));
    boxes.push_back(box);
  }
  std::vector<std::size_t> piece_of(pieces.size());
  std::iota(piece_of.begin(), piece_of.end(), std::size_t{0});
  auto root = [&](std::size_t a) {
    while (piece_of[a] != a) a = piece_of[a] = piece_of[piece_of[a]];
    return a;
  };
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    for (std::size_t j = i + 1; j < pieces.size(); ++j) {
      Eigen::AlignedBox3f grown = boxes[i];
      grown.extend(boxes[i].min() - Eigen::Vector3f::Constant(0.01f))
          .extend(boxes[i].max() + Eigen::Vector3f::Constant(0.01f));
      if (grown.intersects(boxes[j])) piece_of[root(j)] = root(i);
    }
  }
  std::vector<std::vector<std::size_t>> groups(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) groups[root(i)].push_back(i);
  for (const auto& group : groups) {
    if (group.empty()) continue;
    Eigen::AlignedBox3f box;
    for (auto i : group) box.extend(boxes[i]);
    const double r = params.furniture_shift * std::sqrt(rng.uniform()),
                 a = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double turn = rng.uniform(-params.furniture_turn, params.furniture_turn);
    const Eigen::Vector2f centre = box.center().head<2>();
    const Eigen::Vector2f shift(static_cast<float>(r * std::cos(a)),
                                static_cast<float>(r * std::sin(a)));
    const float c = static_cast<float>(std::cos(turn)), s = static_cast<float>(std::sin(turn));
    std::vector<char> moved(mesh.vertices.size(), 0);
    for (auto i : group) {
      for (auto t : pieces[i]) {
        for (auto v : mesh.triangles[t]) {
          if (moved[v]) continue;
          moved[v] = 1;
          const Eigen::Vector2f d = mesh.vertices[v].head<2>() - centre;
          mesh.vertices[v].head<2>() =
              centre + shift + Eigen::Vector2f(c * d.x() - s * d.y(), s * d.x() + c * d.y());
        }
      }
    }
    ++departures.furniture_moved;
  }

  // clutter: unmodelled boxes in open floor, away from the start and the goals
  int clutter = params.clutter;
  if (clutter < 0) {
    const double free_area =
        static_cast<double>(model.grid().size() - model.grid().occupied_count()) *
        model.grid().cell_size() * model.grid().cell_size();
    clutter =
        departures.furniture_moved > 0 ? 0 : std::min(12, static_cast<int>(free_area / 150.0));
  }
  if (clutter > 0) {
    Material box_material = materials.front();
    box_material.name = "clutter";
    box_material.color = {0.62f, 0.48f, 0.32f};
    materials.push_back(box_material);
    const auto material = static_cast<std::uint32_t>(materials.size() - 1);
    const OccupancyGrid& g = model.grid();
    for (int tries = 0; tries < 2000 && departures.clutter_added < clutter; ++tries) {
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
  return std::make_unique<World>(model.name() + "-truer", std::move(mesh), std::move(materials),
                                 model.robot(), model.grid_spec());
}

ReferenceRun simulate_reference_robot(const World& model, const ValueIterationPlanner& planner,
                                      const Mission& mission, const ReferenceParams& params,
                                      std::uint64_t seed) {
  Rng rng(seed);
  Rng world_rng = rng.split(), people_rng = rng.split(), sensor_rng = rng.split(),
      noise_rng = rng.split();

  ReferenceRun run;
  const auto truer = make_truer_world(model, mission, params, world_rng, run.departures);
  People people(planner, params, mission.start, people_rng);
  run.departures.people = people.count();
  run.departures.slip_v = noise_rng.normal(0.0, params.slip_sigma);
  run.departures.slip_omega = noise_rng.normal(0.0, params.slip_sigma);

  // its own navigation: PSS's, or drawn up to +-mismatch from it (a generator of its own, so
  // a run without mismatch is the same as ever)
  WorldDepartures::Navigation& nav = run.departures.navigation;
  if (params.mismatch > 0.0) {
    Rng mismatch_rng(seed ^ 0x6d69736d61746368ULL);
    for (double* f : {&nav.heading_weight, &nav.clearance_weight, &nav.velocity_weight,
                      &nav.safety_margin, &nav.clearance_horizon, &nav.cruise_speed, &nav.turn_rate,
                      &nav.acc_v, &nav.acc_omega, &nav.lookahead})
      *f = 1.0 + mismatch_rng.uniform(-params.mismatch, params.mismatch);
  }
  RobotDescription robot = model.robot();
  robot.limits.acc_v *= nav.acc_v;
  robot.limits.acc_omega *= nav.acc_omega;
  DwaParams window;
  window.heading_weight *= nav.heading_weight;
  window.clearance_weight *= nav.clearance_weight;
  window.velocity_weight *= nav.velocity_weight;
  window.safety_margin *= nav.safety_margin;
  window.clearance_horizon *= nav.clearance_horizon;
  const double lookahead = planner.params().lookahead * nav.lookahead;

  SensorSimulator sensors(*truer);
  DynamicWindow dwa(robot, window);
  SensorReadings readings;
  std::vector<DynamicObstacle> obstacles;
  const DwaLimits limits{std::min(params.cruise_speed * nav.cruise_speed, robot.limits.v_max),
                         std::min(params.turn_rate * nav.turn_rate, robot.limits.omega_max),
                         robot.limits.acc_v, robot.limits.acc_omega};

  // which goals the model's planner can reach at all, from the start or the goal before
  std::vector<int> order;
  {
    Eigen::Vector2d from(mission.start.x, mission.start.y);
    for (int i = 0; i < static_cast<int>(mission.goals.size()); ++i) {
      const Eigen::Vector2d goal(mission.goals[i].x, mission.goals[i].y);
      if (planner.value_function(goal)->reachable(from)) {
        order.push_back(i);
        from = goal;
      } else {
        run.unreachable_goals.push_back(i);
      }
    }
  }

  constexpr double dt = 0.02;  // physics step
  RobotState truth{mission.start, 0.0, 0.0};
  double t = 0.0;
  double v_cmd = 0.0, omega_cmd = 0.0;
  double next_decision = 0.0, next_truth = 0.0, next_sync = 0.0;
  Eigen::Vector3d loc_error = Eigen::Vector3d::Zero();  // x, y, theta of the localisation
  std::size_t goal_slot = 0;
  double dwell_until = -1.0;
  double best_value = std::numeric_limits<double>::infinity(), last_progress = 0.0;
  std::uint64_t seq = 0;
  std::shared_ptr<const ValueFunction> vf;
  auto current_goal = [&]() -> std::optional<Eigen::Vector2d> {
    if (goal_slot >= order.size()) return std::nullopt;
    return Eigen::Vector2d(mission.goals[order[goal_slot]].x, mission.goals[order[goal_slot]].y);
  };
  auto estimate = [&]() {
    return Pose2{truth.pose.x + loc_error.x(), truth.pose.y + loc_error.y(),
                 wrap_angle(truth.pose.theta + loc_error.z())};
  };
  auto next_goal = [&](bool reached) {
    if (reached) ++run.goals_reached;
    ++goal_slot;
    vf.reset();
    best_value = std::numeric_limits<double>::infinity();
    last_progress = t;
  };

  while (t < params.max_duration) {
    const auto goal = current_goal();
    if (!goal && dwell_until < t) break;

    // a decision of the robot's navigation, at jittered times
    if (t >= next_decision) {
      // localisation error: a slow random walk around zero
      constexpr double keep = 0.95;
      const double fresh = std::sqrt(1.0 - keep * keep);
      loc_error.x() =
          keep * loc_error.x() + fresh * noise_rng.normal(0.0, params.localisation_sigma);
      loc_error.y() =
          keep * loc_error.y() + fresh * noise_rng.normal(0.0, params.localisation_sigma);
      loc_error.z() =
          keep * loc_error.z() + fresh * noise_rng.normal(0.0, params.localisation_theta_sigma);

      const Pose2 belief = estimate();
      if (t < dwell_until || !goal) {
        v_cmd = omega_cmd = 0.0;
      } else if ((Eigen::Vector2d(belief.x, belief.y) - *goal).norm() < params.goal_tolerance) {
        // arrived: stay for the dwell, then the next goal
        dwell_until = t + mission.goals[order[goal_slot]].dwell;
        v_cmd = omega_cmd = 0.0;
        next_goal(true);
      } else {
        if (!vf) vf = planner.value_function(*goal);
        const double value = vf->value_at({belief.x, belief.y});
        if (value < best_value - 0.05) {
          best_value = value;
          last_progress = t;
        }
        if (t - last_progress > params.stuck_timeout) {
          run.abandoned_goals.push_back(order[goal_slot]);
          next_goal(false);
        } else {
          people.obstacles(obstacles);
          sensors.scan(truth.pose, &sensor_rng, readings, obstacles);
          dwa.set_obstacles(readings);
          const auto target = planner.target(*vf, {belief.x, belief.y}, lookahead);
          std::optional<Eigen::Vector2d> target_rf;
          if (target) target_rf = to_robot_frame(belief, *target);
          // approach the goal slowly enough to stop on it
          DwaLimits approach = limits;
          const double to_goal = (Eigen::Vector2d(belief.x, belief.y) - *goal).norm();
          approach.v_max =
              std::min(limits.v_max, std::sqrt(2.0 * 0.5 * limits.acc_v * to_goal) + 0.05);
          const DwaDecision d = dwa.decide(truth.v, truth.omega, target_rf, approach);
          v_cmd = d.v;
          omega_cmd = d.omega;
        }
      }
      next_decision += params.decision_period +
                       noise_rng.uniform(-params.decision_jitter, params.decision_jitter);
    }

    // the truth and the messages it would send, before this step moves it
    if (t >= next_truth - 1e-9) {
      run.truth.push_back({params.stamp_offset + t, truth.pose, truth.v, truth.omega});
      next_truth += 1.0 / params.truth_rate;
    }
    if (t >= next_sync - 1e-9) {
      SyncMessage m;
      m.robot = params.robot_id;
      m.stamp = params.stamp_offset + t;
      m.seq = seq++;
      m.pose = estimate();
      m.v = truth.v + noise_rng.normal(0.0, params.odometry_sigma);
      m.omega = truth.omega + noise_rng.normal(0.0, params.odometry_sigma);
      m.acceleration = {
          std::clamp((v_cmd - truth.v) / params.lag_v, -robot.limits.acc_v, robot.limits.acc_v),
          std::clamp((omega_cmd - truth.omega) / params.lag_omega, -robot.limits.acc_omega,
                     robot.limits.acc_omega)};
      if (const auto g = current_goal(); g && !(t < dwell_until)) {
        m.goal = *g;
      } else if (goal_slot > 0 && goal_slot <= order.size()) {
        // dwelling: the goal just reached is still the planner's goal
        m.goal = Eigen::Vector2d(mission.goals[order[goal_slot - 1]].x,
                                 mission.goals[order[goal_slot - 1]].y);
      }
      run.syncs.push_back(std::move(m));
      next_sync += params.sync_period;
    }

    // actuation: the drive follows the commands with a lag, within its acceleration limits;
    // the ground moves the robot by its wheel speeds times (1 + slip)
    const Acceleration a{
        std::clamp((v_cmd - truth.v) / params.lag_v, -robot.limits.acc_v, robot.limits.acc_v),
        std::clamp((omega_cmd - truth.omega) / params.lag_omega, -robot.limits.acc_omega,
                   robot.limits.acc_omega)};
    const Pose2 moved = arc_step(truth.pose, truth.v * (1.0 + run.departures.slip_v),
                                 truth.omega * (1.0 + run.departures.slip_omega), dt);
    // a bump stops it: the true robot never passes through the true world
    const Cell c = truer->grid().cell_of({moved.x, moved.y});
    const bool collides =
        truer->grid().blocked(c) || truer->distance_map().distance(c) < robot.radius - 0.05;
    bool hits_person = false;
    for (const auto& o : obstacles)
      hits_person |=
          (o.center - Eigen::Vector2d(moved.x, moved.y)).norm() < o.radius + robot.radius;
    if ((collides || hits_person) && truth.v > 0.0) {
      truth.v = 0.0;
    } else {
      run.length += std::hypot(moved.x - truth.pose.x, moved.y - truth.pose.y);
      truth.pose = {moved.x, moved.y, wrap_angle(moved.theta)};
    }
    const RobotState next = step_motion({truth.pose, truth.v, truth.omega}, a, dt, robot.limits);
    truth.v = next.v;
    truth.omega = next.omega;

    people.step(dt, {truth.pose.x, truth.pose.y});
    people.obstacles(obstacles);
    t += dt;
  }
  run.duration = t;
  return run;
}

std::string truth_line(const TruthSample& s) {
  nlohmann::json j = {{"t", s.t}, {"x", s.pose.x},   {"y", s.pose.y}, {"theta", s.pose.theta},
                      {"v", s.v}, {"omega", s.omega}};
  return j.dump();
}

}  // namespace pss
