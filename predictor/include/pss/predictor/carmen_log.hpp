// Reading robot logs in the CARMEN format (plain or gzip-compressed), as the public
// SLAM-corrected data sets have them: one message a line, fields separated by spaces, the
// timestamps last.
//
//   FLASER n r1 .. rn x y theta odom_x odom_y odom_theta ipc_timestamp host logger_timestamp
//   RLASER (the same, for a rear laser)
//   ROBOTLASER1 type start fov resolution max_range accuracy remission_mode n r1 .. rn
//               m e1 .. em laser_x laser_y laser_theta robot_x robot_y robot_theta
//               tv rv forward_safety side_safety turn_axis ipc_timestamp host logger_timestamp
//   ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp
//   PARAM name value [host timestamp]
//
// A laser line's pose is the SLAM-corrected pose of the robot (the truth); an ODOM line is wheel
// odometry, which drifts. FLASER/RLASER beams span 180 degrees, beam i at -90 + i * 180 / (n-1)
// degrees from the laser's heading; the lasers sit `robot_frontlaser_offset` /
// `robot_rearlaser_offset` metres ahead of the robot's centre (PARAM lines), the rear one
// facing backwards. The corrected data sets rebase the odometry on every corrected pose: right
// after a laser line comes an ODOM line at the laser's pose (its timestamp 0 or garbage), and
// the odometry continues from there; such a line is read as a reset, at the laser's time.
// Everything else (NEFF, SYNC, TRUEPOS, comments) is skipped and counted.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pss/predictor/types.hpp"

namespace pss {

struct CarmenScan {
  double t = 0.0;
  Pose2 pose;                 // the robot's corrected pose (laser offset removed)
  Pose2 laser;                // the laser's pose: beams are measured from here
  double start_angle = 0.0;   // of beam 0, from the laser's heading, radians
  double angle_step = 0.0;    // between beams, radians
  double max_range = 0.0;     // readings at or beyond this saw nothing (0: unknown)
  std::vector<float> ranges;  // metres
  std::size_t line = 0;       // 1-based line in the file
};

struct CarmenOdometry {
  double t = 0.0;
  Pose2 pose;          // in the odometry's own frame
  bool reset = false;  // the odometry was rebased on the corrected pose of the laser before
  std::size_t line = 0;
};

struct CarmenLog {
  std::string name;  // as given, for messages
  std::vector<CarmenScan> scans;
  std::vector<CarmenOdometry> odometry;
  std::size_t lines = 0;    // lines read
  std::size_t skipped = 0;  // lines of other messages, comments, blank lines
};

// Parses the text of a log. Throws pss::Error "NAME:LINE: what" on a known message with too few
// fields or a field that is not a finite number, and "NAME: no corrected poses ..." when no
// laser line carries one.
CarmenLog parse_carmen_log(std::string_view text, const std::string& name);

// CARMEN's logger stamps a message when it receives it, and some logs receive the odometry in
// bursts (several lines within milliseconds, then none for a second) although the base sends it
// at a steady rate. This spreads the ODOM lines between two laser lines evenly over the time
// between their stamps, in file order (the last one at the second stamp when the log has it
// there, as the corrected logs do); lines before the first laser line keep their stamps. Returns
// how many stamps moved by more than 50 ms.
std::size_t spread_odometry_stamps(CarmenLog& log);

// Reads a log file, gunzipping it when it is compressed (by its magic bytes, whatever its name).
// Throws pss::Error naming the file when it cannot be read, the gzip stream is corrupt or
// truncated, or parse_carmen_log refuses it.
CarmenLog read_carmen_log(const std::filesystem::path& path);

}  // namespace pss
