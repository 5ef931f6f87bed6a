#include "cli/reference_options.hpp"

#include <fstream>

namespace pss::cli {

void append_reference_options(std::vector<OptionSpec>& specs) {
  specs.push_back({"people", "N", "people walking the floor (default 3)"});
  specs.push_back({"people-speed", "MPS", "their walking speed (default 0.8)"});
  specs.push_back(
      {"clutter", "N", "unmodelled boxes (default: only where the model has no furniture)"});
  specs.push_back({"furniture-shift", "M",
                   "how far furniture stands from where the model has it (default 0.2)"});
  specs.push_back({"cruise-speed", "MPS", "the robot's own cruise speed (default 0.6)"});
  specs.push_back({"mismatch", "F",
                   "per run, draw the robot's navigation parameters up to +-F (relative) from "
                   "PSS's (default 0: the same navigation)"});
}

ReferenceParams reference_params(const Args& args) {
  ReferenceParams p;
  p.people = static_cast<int>(args.integer_or("people", p.people, 0, 100));
  p.people_speed = args.number_or("people-speed", p.people_speed);
  if (p.people_speed < 0.0 || p.people_speed > 3.0)
    throw Error("--people-speed must lie in [0, 3] m/s");
  p.clutter = static_cast<int>(args.integer_or("clutter", p.clutter, -1, 200));
  p.furniture_shift = args.number_or("furniture-shift", p.furniture_shift);
  if (p.furniture_shift < 0.0 || p.furniture_shift > 2.0)
    throw Error("--furniture-shift must lie in [0, 2] m");
  p.mismatch = args.number_or("mismatch", p.mismatch);
  if (!(p.mismatch >= 0.0 && p.mismatch <= 0.9)) throw Error("--mismatch must lie in [0, 0.9]");
  p.cruise_speed = args.number_or("cruise-speed", p.cruise_speed);
  if (!(p.cruise_speed > 0.0) || p.cruise_speed > 5.0)
    throw Error("--cruise-speed must lie in (0, 5] m/s");
  return p;
}

nlohmann::ordered_json run_summary(const ReferenceRun& run) {
  return {{"length_m", run.length},
          {"duration_s", run.duration},
          {"mean_speed", run.duration > 0.0 ? run.length / run.duration : 0.0},
          {"goals_reached", run.goals_reached},
          {"unreachable_goals", run.unreachable_goals},
          {"abandoned_goals", run.abandoned_goals},
          {"truth_samples", run.truth.size()},
          {"syncs", run.syncs.size()},
          {"departures",
           {{"people", run.departures.people},
            {"furniture_moved", run.departures.furniture_moved},
            {"clutter_added", run.departures.clutter_added},
            {"slip_v", run.departures.slip_v},
            {"slip_omega", run.departures.slip_omega},
            {"navigation",
             {{"heading_weight", run.departures.navigation.heading_weight},
              {"clearance_weight", run.departures.navigation.clearance_weight},
              {"velocity_weight", run.departures.navigation.velocity_weight},
              {"safety_margin", run.departures.navigation.safety_margin},
              {"clearance_horizon", run.departures.navigation.clearance_horizon},
              {"cruise_speed", run.departures.navigation.cruise_speed},
              {"turn_rate", run.departures.navigation.turn_rate},
              {"acc_v", run.departures.navigation.acc_v},
              {"acc_omega", run.departures.navigation.acc_omega},
              {"lookahead", run.departures.navigation.lookahead}}}}}};
}

}  // namespace pss::cli
