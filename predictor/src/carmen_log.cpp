#include "pss/predictor/carmen_log.hpp"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>

namespace pss {

namespace {

// the fields of one line, split at spaces and tabs
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

// reads the fields of one message in order, each error naming the file, line and field
class FieldReader {
 public:
  FieldReader(const std::vector<std::string_view>& fields, std::string where)
      : fields_(fields), where_(std::move(where)) {}

  void need(std::size_t count, const char* layout) const {
    if (fields_.size() < count)
      throw Error(where_ + ": " + std::string(fields_[0]) + " needs " + std::to_string(count) +
                  " fields (" + layout + "), the line has " + std::to_string(fields_.size()));
  }

  double number(std::size_t i, const char* what) const {
    const std::string_view text = fields_.at(i);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
      throw Error(where_ + ": " + std::string(fields_[0]) + " " + what +
                  ": expected a finite number, got '" + std::string(text.substr(0, 32)) + "'");
    return v;
  }

  std::size_t count(std::size_t i, const char* what, std::size_t most) const {
    const double v = number(i, what);
    if (v < 0.0 || v > static_cast<double>(most) || v != std::floor(v))
      throw Error(where_ + ": " + std::string(fields_[0]) + " " + what +
                  ": expected a count, got '" + std::string(fields_[i]) + "'");
    return static_cast<std::size_t>(v);
  }

  std::size_t size() const { return fields_.size(); }

 private:
  const std::vector<std::string_view>& fields_;
  std::string where_;
};

// a laser's pose from the robot's: `offset` metres ahead, facing backwards when rear
Pose2 laser_of(const Pose2& robot, double offset, bool rear) {
  return {robot.x + offset * std::cos(robot.theta), robot.y + offset * std::sin(robot.theta),
          wrap_angle(robot.theta + (rear ? std::numbers::pi : 0.0))};
}

bool same_pose(const Pose2& a, const Pose2& b) {
  // the corrected logs write the rebased odometry with the laser line's own digits
  constexpr double kSame = 1e-6;
  return std::abs(a.x - b.x) <= kSame && std::abs(a.y - b.y) <= kSame &&
         std::abs(wrap_angle(a.theta - b.theta)) <= kSame;
}

constexpr std::size_t kMaxBeams = 100000;

// FLASER / RLASER (the old format): 180 degrees of beams, the laser `offset` ahead of the robot
CarmenScan read_old_laser(const FieldReader& f, bool rear, double offset) {
  const char* layout =
      "n r1 .. rn x y theta odom_x odom_y odom_theta timestamp host logger_timestamp";
  f.need(2, layout);
  const std::size_t n = f.count(1, "beam count", kMaxBeams);
  f.need(2 + n + 9, layout);
  CarmenScan s;
  s.ranges.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    s.ranges.push_back(static_cast<float>(f.number(2 + i, "range")));
  const std::size_t k = 2 + n;
  s.pose = {f.number(k, "x"), f.number(k + 1, "y"), wrap_angle(f.number(k + 2, "theta"))};
  f.number(k + 3, "odom_x");
  f.number(k + 4, "odom_y");
  f.number(k + 5, "odom_theta");
  s.t = f.number(k + 6, "timestamp");
  s.laser = laser_of(s.pose, offset, rear);
  s.start_angle = -0.5 * std::numbers::pi;
  s.angle_step = n > 1 ? std::numbers::pi / static_cast<double>(n - 1) : 0.0;
  return s;
}

// ROBOTLASER1: the laser's own pose and field of view
CarmenScan read_robot_laser(const FieldReader& f) {
  const char* layout =
      "type start fov resolution max_range accuracy remission_mode n r1 .. rn m e1 .. em "
      "laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety "
      "side_safety turn_axis timestamp host logger_timestamp";
  f.need(9, layout);
  const std::size_t n = f.count(8, "beam count", kMaxBeams);
  f.need(9 + n + 1, layout);
  const std::size_t m = f.count(9 + n, "remission count", kMaxBeams);
  const std::size_t k = 10 + n + m;
  f.need(k + 14, layout);
  CarmenScan s;
  s.start_angle = f.number(2, "start_angle");
  const double fov = f.number(3, "field_of_view");
  s.max_range = f.number(5, "maximum_range");
  s.angle_step = n > 1 ? fov / static_cast<double>(n - 1) : 0.0;
  s.ranges.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    s.ranges.push_back(static_cast<float>(f.number(9 + i, "range")));
  s.laser = {f.number(k, "laser_x"), f.number(k + 1, "laser_y"),
             wrap_angle(f.number(k + 2, "laser_theta"))};
  s.pose = {f.number(k + 3, "robot_x"), f.number(k + 4, "robot_y"),
            wrap_angle(f.number(k + 5, "robot_theta"))};
  s.t = f.number(k + 11, "timestamp");
  return s;
}

// ODOM; `last_laser` the laser line just before it, when only skipped lines came between: an
// ODOM line at its pose is the odometry rebased on it
CarmenOdometry read_odometry(const FieldReader& f, const CarmenScan* last_laser) {
  f.need(10, "x y theta tv rv accel timestamp host logger_timestamp");
  CarmenOdometry o;
  o.pose = {f.number(1, "x"), f.number(2, "y"), wrap_angle(f.number(3, "theta"))};
  f.number(4, "tv");
  f.number(5, "rv");
  f.number(6, "accel");
  // a rebasing line carries no real timestamp (0, or whatever memory held): not checked
  if (last_laser != nullptr && same_pose(o.pose, last_laser->pose)) {
    o.reset = true;
    o.t = last_laser->t;
  } else {
    o.t = f.number(7, "timestamp");
  }
  return o;
}

// The log, line by line: the messages it knows into `log`, the rest counted as skipped.
class CarmenParser {
 public:
  explicit CarmenParser(const std::string& name) { log_.name = name; }

  void line(std::string_view line) {
    ++log_.lines;
    const auto fields = split(line);
    if (fields.empty() || fields[0].front() == '#') {
      ++log_.skipped;
      return;
    }
    const FieldReader f(fields, log_.name + ":" + std::to_string(log_.lines));
    const std::string_view kind = fields[0];
    if (kind == "FLASER" || kind == "RLASER") {
      const bool rear = kind == "RLASER";
      add_scan(read_old_laser(f, rear, rear ? rear_offset_ : front_offset_));
    } else if (kind == "ROBOTLASER1") {
      add_scan(read_robot_laser(f));
    } else if (kind == "ODOM") {
      CarmenOdometry o = read_odometry(f, last_laser_ ? &log_.scans[*last_laser_] : nullptr);
      o.line = log_.lines;
      last_laser_.reset();
      log_.odometry.push_back(o);
    } else {
      // parameters the laser poses need; everything else is skipped
      if (kind == "PARAM" && fields.size() >= 3) {
        if (fields[1] == "robot_frontlaser_offset") front_offset_ = f.number(2, "value");
        if (fields[1] == "robot_rearlaser_offset") rear_offset_ = f.number(2, "value");
      }
      ++log_.skipped;
    }
  }

  CarmenLog finish() && {
    if (log_.scans.empty())
      throw Error(log_.name + ": no corrected poses (no FLASER, RLASER or ROBOTLASER1 line)");
    return std::move(log_);
  }

 private:
  void add_scan(CarmenScan s) {
    s.line = log_.lines;
    last_laser_ = log_.scans.size();
    log_.scans.push_back(std::move(s));
  }

  CarmenLog log_;
  double front_offset_ = 0.0, rear_offset_ = 0.0;
  // the laser line just read, while only skipped lines follow it
  std::optional<std::size_t> last_laser_;
};

}  // namespace

CarmenLog parse_carmen_log(std::string_view text, const std::string& name) {
  CarmenParser parser(name);
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    parser.line(text.substr(pos, end - pos));
    pos = end + 1;
  }
  return std::move(parser).finish();
}

std::size_t spread_odometry_stamps(CarmenLog& log) {
  constexpr double kMoved = 0.05;    // s
  constexpr double kAtStamp = 1e-3;  // s: a line stamped with the laser's own time
  std::size_t moved = 0, o = 0;
  // odometry before the first laser line keeps its stamps
  while (o < log.odometry.size() && log.odometry[o].line < log.scans.front().line) ++o;
  for (std::size_t k = 0; k + 1 < log.scans.size(); ++k) {
    const CarmenScan& a = log.scans[k];
    const CarmenScan& b = log.scans[k + 1];
    // the lines between the two laser lines; a rebasing line sits at the first stamp
    std::vector<std::size_t> lines;
    for (; o < log.odometry.size() && log.odometry[o].line < b.line; ++o)
      if (!log.odometry[o].reset) lines.push_back(o);
    if (lines.empty() || !(b.t > a.t)) continue;
    const bool last_at_b = std::abs(log.odometry[lines.back()].t - b.t) <= kAtStamp;
    const double n = static_cast<double>(lines.size()) + (last_at_b ? 0.0 : 1.0);
    for (std::size_t j = 0; j < lines.size(); ++j) {
      double& t = log.odometry[lines[j]].t;
      const double even = a.t + (b.t - a.t) * static_cast<double>(j + 1) / n;
      if (std::abs(t - even) > kMoved) ++moved;
      t = even;
    }
  }
  return moved;
}

CarmenLog read_carmen_log(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(name + ": cannot open file");
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(name + ": read error");

  // gzip by its magic bytes
  if (raw.size() < 2 || static_cast<unsigned char>(raw[0]) != 0x1f ||
      static_cast<unsigned char>(raw[1]) != 0x8b)
    return parse_carmen_log(raw, name);

  std::string text;
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) throw Error(name + ": cannot start gunzip");
  z.next_in = reinterpret_cast<Bytef*>(raw.data());
  z.avail_in = static_cast<uInt>(raw.size());
  char buffer[1 << 16];
  int status = Z_OK;
  while (status != Z_STREAM_END) {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    status = inflate(&z, Z_NO_FLUSH);
    text.append(buffer, sizeof buffer - z.avail_out);
    // concatenated gzip members, as `cat a.gz b.gz` makes them
    if (status == Z_STREAM_END && z.avail_in > 0) status = inflateReset(&z);
    // all input taken and the stream not at its end: the file was cut short
    const bool starved =
        z.avail_in == 0 && (status == Z_BUF_ERROR || (status == Z_OK && z.avail_out != 0));
    if (starved) {
      inflateEnd(&z);
      throw Error(name + ": truncated gzip data (the stream ends after " +
                  std::to_string(text.size()) + " bytes of text)");
    }
    if (status != Z_OK && status != Z_STREAM_END) {
      const std::string why = z.msg != nullptr ? z.msg : "error " + std::to_string(status);
      inflateEnd(&z);
      throw Error(name + ": corrupt gzip data (" + why + ")");
    }
  }
  inflateEnd(&z);
  return parse_carmen_log(text, name);
}

}  // namespace pss
