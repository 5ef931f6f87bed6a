#include "pss/predictor/mission.hpp"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "json_util.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

std::string place(double x, double y) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f)", x, y);
  return buf;
}

// the 1-based line of a byte offset in text
int line_of(const std::string& text, std::size_t byte) {
  int line = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

}  // namespace

Mission parse_mission(const std::string& text, const World& world, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(where + ":" + std::to_string(line_of(text, e.byte == 0 ? 0 : e.byte - 1)) +
                ": malformed JSON (" + e.what() + ")");
  } catch (const nlohmann::json::exception& e) {  // well-formed, but a number beyond a double
    throw Error(where + ": malformed JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw Error(where + ": a mission must be a JSON object");

  Mission m;
  if (!j.contains("start") || !j.at("start").is_object())
    throw Error(where + ": missing 'start' object");
  const auto& s = j.at("start");
  const std::string sw = where + ": start";
  m.start = {json_number(s, "x", sw), json_number(s, "y", sw), json_number_or(s, "theta", 0.0, sw)};
  if (auto problem = world.pose_problem(m.start))
    throw Error(sw + " " + place(m.start.x, m.start.y) + ": " + *problem);

  if (!j.contains("goals") || !j.at("goals").is_array())
    throw Error(where + ": missing 'goals' array");
  if (j.at("goals").empty()) throw Error(where + ": the goal list is empty");
  int index = 0;
  for (const auto& g : j.at("goals")) {
    ++index;
    const std::string gw = where + ": goal " + std::to_string(index);
    if (!g.is_object()) throw Error(gw + " must be an object");
    MissionGoal goal{json_number(g, "x", gw), json_number(g, "y", gw),
                     json_number_or(g, "dwell", 0.0, gw)};
    if (goal.dwell < 0.0) throw Error(gw + ": 'dwell' must not be negative");
    if (auto problem = world.pose_problem({goal.x, goal.y, 0.0})) {
      const std::string what = *problem == "pose lies inside an obstacle"  ? "lies inside a wall"
                               : *problem == "pose lies outside the world" ? "lies outside the map"
                                                                           : *problem;
      throw Error(gw + " " + place(goal.x, goal.y) + " " + what);
    }
    m.goals.push_back(goal);
  }
  return m;
}

Mission load_mission(const std::filesystem::path& path, const World& world) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_mission(ss.str(), world, path.string());
}

}  // namespace pss
