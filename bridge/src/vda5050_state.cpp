#include "pss/bridge/vda5050_state.hpp"

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

namespace pss::bridge {

namespace {

using nlohmann::json;

// A field that is not what the translation needs; carries the reason and the field's name.
struct Skip {
  SkipReason reason;
  std::string detail;
};

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

const json* field(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

double finite_number(const json& object, const char* key, const std::string& where) {
  const json* v = field(object, key);
  if (v == nullptr) throw Skip{SkipReason::bad_field, where + "." + key + ": missing"};
  if (!v->is_number() || !std::isfinite(v->get<double>()))
    throw Skip{SkipReason::bad_field,
               where + "." + key + ": expected a finite number, got " + shown(*v)};
  return v->get<double>();
}

std::string string_field(const json& object, const char* key) {
  const json* v = field(object, key);
  if (v == nullptr) throw Skip{SkipReason::bad_field, std::string(key) + ": missing"};
  if (!v->is_string())
    throw Skip{SkipReason::bad_field, std::string(key) + ": expected a string, got " + shown(*v)};
  return v->get<std::string>();
}

const json& object_field(const json& v, const std::string& what) {
  if (!v.is_object())
    throw Skip{SkipReason::bad_field, what + ": expected an object, got " + shown(v)};
  return v;
}

// days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil)
long long days_from_civil(long long y, unsigned m, unsigned d) {
  y -= m <= 2 ? 1 : 0;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m > 2 ? m - 3 : m + 9) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

bool leap_year(int y) {
  return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
}

// the state as a sync; throws Skip
SyncMessage translate(const json& state, bool& without_velocity) {
  object_field(state, "state message");

  // who: the robot id from the manufacturer and serial number
  const std::string manufacturer = string_field(state, "manufacturer");
  const std::string serial = string_field(state, "serialNumber");
  if (serial.empty()) throw Skip{SkipReason::bad_field, "serialNumber: empty"};
  SyncMessage m;
  m.robot = vda5050_robot_id(manufacturer, serial);
  if (!valid_robot_id(m.robot))
    throw Skip{SkipReason::bad_robot_id,
               "robot id '" + m.robot.substr(0, 80) + "' is longer than 64 characters"};
  if (const json* h = field(state, "headerId"); h != nullptr) {
    if (!h->is_number_unsigned())
      throw Skip{SkipReason::bad_field, "headerId: expected an unsigned integer, got " + shown(*h)};
    m.seq = h->get<std::uint64_t>();
  }

  // when
  const json* ts = field(state, "timestamp");
  if (ts == nullptr) throw Skip{SkipReason::bad_timestamp, "timestamp: missing"};
  if (!ts->is_string())
    throw Skip{SkipReason::bad_timestamp, "timestamp: expected a string, got " + shown(*ts)};
  const auto stamp = parse_iso8601(ts->get<std::string>());
  if (!stamp)
    throw Skip{SkipReason::bad_timestamp,
               "timestamp: not ISO 8601 with a time zone: " + shown(*ts)};
  m.stamp = *stamp;

  // where: only a localised AGV has a pose
  const json* position = field(state, "agvPosition");
  if (position == nullptr) throw Skip{SkipReason::no_position, "agvPosition: missing"};
  object_field(*position, "agvPosition");
  const json* initialized = field(*position, "positionInitialized");
  if (initialized == nullptr)
    throw Skip{SkipReason::bad_field, "agvPosition.positionInitialized: missing"};
  if (!initialized->is_boolean())
    throw Skip{SkipReason::bad_field,
               "agvPosition.positionInitialized: expected a boolean, got " + shown(*initialized)};
  if (!initialized->get<bool>())
    throw Skip{SkipReason::position_not_initialized, "agvPosition.positionInitialized: false"};
  m.pose = {finite_number(*position, "x", "agvPosition"),
            finite_number(*position, "y", "agvPosition"),
            finite_number(*position, "theta", "agvPosition")};

  // how fast: `velocity` and each of its fields are optional in VDA 5050
  without_velocity = true;
  if (const json* velocity = field(state, "velocity"); velocity != nullptr) {
    object_field(*velocity, "velocity");
    without_velocity = false;
    if (field(*velocity, "vx") != nullptr) m.v = finite_number(*velocity, "vx", "velocity");
    if (field(*velocity, "omega") != nullptr)
      m.omega = finite_number(*velocity, "omega", "velocity");
  }

  // whither: the first node still to reach that has a position
  if (const json* nodes = field(state, "nodeStates"); nodes != nullptr) {
    if (!nodes->is_array())
      throw Skip{SkipReason::bad_field, "nodeStates: expected an array, got " + shown(*nodes)};
    for (std::size_t i = 0; i < nodes->size(); ++i) {
      const std::string where = "nodeStates[" + std::to_string(i) + "]";
      const json& node = object_field((*nodes)[i], where);
      const json* p = field(node, "nodePosition");
      if (p == nullptr) continue;
      object_field(*p, where + ".nodePosition");
      m.goal = Eigen::Vector2d(finite_number(*p, "x", where + ".nodePosition"),
                               finite_number(*p, "y", where + ".nodePosition"));
      break;
    }
  }
  return m;
}

}  // namespace

const char* to_string(SkipReason r) {
  switch (r) {
    case SkipReason::malformed_json:
      return "malformed_json";
    case SkipReason::bad_field:
      return "bad_field";
    case SkipReason::no_position:
      return "no_position";
    case SkipReason::position_not_initialized:
      return "position_not_initialized";
    case SkipReason::bad_timestamp:
      return "bad_timestamp";
    case SkipReason::bad_robot_id:
      return "bad_robot_id";
  }
  return "unknown";
}

std::string vda5050_robot_id(std::string_view manufacturer, std::string_view serial_number) {
  std::string id;
  id.reserve(manufacturer.size() + 1 + serial_number.size());
  id.append(manufacturer).append("-").append(serial_number);
  for (char& c : id)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
  return id;
}

std::optional<double> parse_iso8601(std::string_view s) {
  // fixed-width digits at s[at..at+n)
  auto digits = [&](std::size_t at, std::size_t n) -> std::optional<int> {
    if (at + n > s.size()) return std::nullopt;
    int v = 0;
    for (std::size_t i = at; i < at + n; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) return std::nullopt;
      v = v * 10 + (s[i] - '0');
    }
    return v;
  };
  auto is = [&](std::size_t at, char c) { return at < s.size() && s[at] == c; };

  // date and time: YYYY-MM-DDTHH:MM:SS
  const auto year = digits(0, 4), month = digits(5, 2), day = digits(8, 2);
  const auto hour = digits(11, 2), minute = digits(14, 2), second = digits(17, 2);
  if (!year || !month || !day || !hour || !minute || !second) return std::nullopt;
  if (!is(4, '-') || !is(7, '-') || !(is(10, 'T') || is(10, 't')) || !is(13, ':') || !is(16, ':'))
    return std::nullopt;
  constexpr int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (*month < 1 || *month > 12 || *day < 1) return std::nullopt;
  if (*day > kDays[*month - 1] + (*month == 2 && leap_year(*year) ? 1 : 0)) return std::nullopt;
  if (*hour > 23 || *minute > 59 || *second > 59) return std::nullopt;

  // fraction of a second
  std::size_t at = 19;
  double fraction = 0.0;
  if (is(at, '.') || is(at, ',')) {
    // the first 9 digits (nanoseconds: more than a double near 1.7e9 s holds) as an integer
    long long value = 0, scale = 1;
    std::size_t n = 0;
    for (++at; at < s.size() && std::isdigit(static_cast<unsigned char>(s[at])); ++at, ++n) {
      if (n >= 9) continue;
      value = value * 10 + (s[at] - '0');
      scale *= 10;
    }
    if (n == 0) return std::nullopt;
    fraction = static_cast<double>(value) / static_cast<double>(scale);
  }

  // the zone: Z or an offset east of UTC
  int offset = 0;  // seconds
  if (is(at, 'Z') || is(at, 'z')) {
    ++at;
  } else if (is(at, '+') || is(at, '-')) {
    const int sign = s[at] == '-' ? -1 : 1;
    const auto oh = digits(at + 1, 2);
    const bool colon = is(at + 3, ':');
    const auto om = digits(at + (colon ? 4 : 3), 2);
    if (!oh || !om || *oh > 23 || *om > 59) return std::nullopt;
    offset = sign * (*oh * 3600 + *om * 60);
    at += colon ? 6 : 5;
  } else {
    return std::nullopt;
  }
  if (at != s.size()) return std::nullopt;

  const long long days =
      days_from_civil(*year, static_cast<unsigned>(*month), static_cast<unsigned>(*day));
  const long long whole = days * 86400 + *hour * 3600 + *minute * 60 + *second - offset;
  return static_cast<double>(whole) + fraction;
}

StateTranslation translate_state(std::string_view payload) {
  StateTranslation out;
  json state;
  try {
    state = json::parse(payload);
  } catch (const json::out_of_range& e) {
    // well-formed, but a number beyond a double (1e999): not finite
    out.reason = SkipReason::bad_field;
    out.detail = std::string(e.what()).substr(0, 160);
    return out;
  } catch (const json::exception& e) {
    out.reason = SkipReason::malformed_json;
    std::string what = e.what();
    out.detail = what.substr(0, 160);
    return out;
  }
  try {
    out.sync = translate(state, out.without_velocity);
  } catch (const Skip& s) {
    out.reason = s.reason;
    out.detail = s.detail;
    out.without_velocity = false;
  }
  return out;
}

}  // namespace pss::bridge
