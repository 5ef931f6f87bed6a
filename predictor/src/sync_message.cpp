#include "pss/predictor/sync_message.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <istream>
#include <nlohmann/json.hpp>

namespace pss {

namespace {

using nlohmann::json;

// the value of `key` in the object `j`, or nullptr when absent
const json* field(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

// "pose" + "x" -> "pose.x"; `where` is "" at the top level
std::string path_of(const std::string& where, const char* key) {
  return where.empty() ? std::string(key) : where + "." + key;
}

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

const json& required(const json& j, const char* key, const std::string& where) {
  const json* v = field(j, key);
  if (v == nullptr) throw Error(path_of(where, key) + ": missing (required)");
  return *v;
}

double finite_number(const json& v, const std::string& what) {
  if (!v.is_number()) throw Error(what + ": expected a finite number, got " + shown(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw Error(what + ": expected a finite number, got " + shown(v));
  return d;
}

const json& object(const json& v, const std::string& what) {
  if (!v.is_object()) throw Error(what + ": expected an object, got " + shown(v));
  return v;
}

double number_in(const json& j, const char* key, const std::string& where) {
  return finite_number(required(j, key, where), path_of(where, key));
}

}  // namespace

bool valid_robot_id(std::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

// an optional array of at most `most` points {"x", "y"} of finite numbers (null: none)
std::vector<Eigen::Vector2d> points_in(const json& j, const char* key, std::size_t most) {
  std::vector<Eigen::Vector2d> points;
  const json* a = field(j, key);
  if (a == nullptr || a->is_null()) return points;
  if (!a->is_array())
    throw Error(std::string(key) + ": expected an array of points, got " + shown(*a));
  if (a->size() > most)
    throw Error(std::string(key) + ": at most " + std::to_string(most) + " points, got " +
                std::to_string(a->size()));
  points.reserve(a->size());
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string where = std::string(key) + "[" + std::to_string(i) + "]";
    const json& q = object((*a)[i], where);
    points.emplace_back(number_in(q, "x", where), number_in(q, "y", where));
  }
  return points;
}

SyncMessage parse_sync(const json& j) {
  if (!j.is_object()) throw Error("expected a JSON object, got " + shown(j));
  SyncMessage m;

  // robot: optional id
  if (const json* r = field(j, "robot")) {
    if (!r->is_string() || !valid_robot_id(r->get_ref<const std::string&>()))
      throw Error("robot: expected an id of 1-64 characters A-Z a-z 0-9 _ -, got " + shown(*r));
    m.robot = r->get<std::string>();
  }

  // stamp and seq
  m.stamp = number_in(j, "stamp", "");
  if (const json* s = field(j, "seq")) {
    if (!s->is_number_integer() || (!s->is_number_unsigned() && s->get<std::int64_t>() < 0))
      throw Error("seq: expected a non-negative integer, got " + shown(*s));
    m.seq = s->get<std::uint64_t>();
  }

  // pose, velocity: required objects of finite numbers
  const json& pose = object(required(j, "pose", ""), "pose");
  m.pose = {number_in(pose, "x", "pose"), number_in(pose, "y", "pose"),
            number_in(pose, "theta", "pose")};
  const json& vel = object(required(j, "velocity", ""), "velocity");
  m.v = number_in(vel, "v", "velocity");
  m.omega = number_in(vel, "omega", "velocity");

  // acceleration: optional, each component defaults to 0
  if (const json* a = field(j, "acceleration")) {
    object(*a, "acceleration");
    if (const json* av = field(*a, "v")) m.acceleration.v = finite_number(*av, "acceleration.v");
    if (const json* aw = field(*a, "omega"))
      m.acceleration.omega = finite_number(*aw, "acceleration.omega");
  }

  // goal: optional; null means no goal
  if (const json* g = field(j, "goal"); g != nullptr && !g->is_null()) {
    object(*g, "goal");
    m.goal = Eigen::Vector2d(number_in(*g, "x", "goal"), number_in(*g, "y", "goal"));
  }

  // path: optional, the robot's own plan
  m.path = points_in(j, "path", kMostPathPoints);
  return m;
}

SyncMessage parse_sync(std::string_view text) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {  // parse errors, and numbers beyond a double
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at ..."
    std::string what = e.what();
    const auto pos = what.find("] ");
    throw Error("malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
  return parse_sync(j);
}

json to_json(const SyncMessage& m) {
  json j = json::object();
  if (!m.robot.empty()) j["robot"] = m.robot;
  j["stamp"] = m.stamp;
  if (m.seq) j["seq"] = *m.seq;
  j["pose"] = {{"x", m.pose.x}, {"y", m.pose.y}, {"theta", m.pose.theta}};
  j["velocity"] = {{"v", m.v}, {"omega", m.omega}};
  j["acceleration"] = {{"v", m.acceleration.v}, {"omega", m.acceleration.omega}};
  if (m.goal) j["goal"] = {{"x", m.goal->x()}, {"y", m.goal->y()}};
  if (!m.path.empty()) {
    json& path = j["path"] = json::array();
    for (const Eigen::Vector2d& q : m.path) path.push_back({{"x", q.x()}, {"y", q.y()}});
  }
  return j;
}

std::vector<SyncMessage> read_sync_log(std::istream& in, const std::string& name,
                                       std::size_t* skipped_invalid) {
  std::vector<SyncMessage> out;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    // skip blank lines (and a Windows line end)
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    try {
      out.push_back(parse_sync(std::string_view(line)));
    } catch (const Error& e) {
      if (skipped_invalid == nullptr)
        throw Error(name + ":" + std::to_string(number) + ": " + e.what());
      ++*skipped_invalid;
    }
  }
  if (in.bad()) throw Error(name + ": read error");
  return out;
}

std::vector<SyncMessage> read_sync_log(const std::filesystem::path& path,
                                       std::size_t* skipped_invalid) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open the sync log");
  return read_sync_log(in, path.string(), skipped_invalid);
}

SyncLog::Added SyncLog::add(SyncMessage m) {
  // state-less sync: only a strictly newer message counts
  if (!messages_.empty()) {
    const double newest = messages_.back().stamp;
    if (m.stamp == newest) {
      ++dropped_duplicate_;
      return Added::duplicate;
    }
    if (m.stamp < newest) {
      ++dropped_older_;
      return Added::older;
    }
  }
  messages_.push_back(std::move(m));
  return Added::accepted;
}

const SyncMessage* SyncLog::at(double t) const {
  // the first message newer than t, then one back
  const auto it =
      std::upper_bound(messages_.begin(), messages_.end(), t,
                       [](double time, const SyncMessage& m) { return time < m.stamp; });
  return it == messages_.begin() ? nullptr : &*(it - 1);
}

}  // namespace pss
