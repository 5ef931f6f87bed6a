#include "pss/predictor/ros_map.hpp"

#include <png.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include "pss/predictor/types.hpp"

namespace pss {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// map_server yaml files are flat `key: value` maps; this reads exactly that subset
std::map<std::string, std::string> read_flat_yaml(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open file");
  std::map<std::string, std::string> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty() || line == "---") continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
      throw Error(path.string() + ":" + std::to_string(number) + ": expected 'key: value'");
    std::string value = trim(line.substr(colon + 1));
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') &&
        value.back() == value.front())
      value = value.substr(1, value.size() - 2);
    out[trim(line.substr(0, colon))] = value;
  }
  return out;
}

double yaml_number(const std::map<std::string, std::string>& y, const std::string& key,
                   const std::string& where) {
  const auto it = y.find(key);
  if (it == y.end()) throw Error(where + ": missing '" + key + "'");
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || trim(end) != "" || !std::isfinite(v))
    throw Error(where + ": '" + key + "' must be a number, not '" + it->second + "'");
  return v;
}

// a grey-level image, row 0 at the top, values scaled to [0, 1]
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<float> value;
};

GreyImage read_pnm(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(where + ": cannot open image");
  auto token = [&]() {
    std::string t;
    char c;
    while (in.get(c)) {
      if (c == '#') {
        std::string skip;
        std::getline(in, skip);
      } else if (!std::isspace(static_cast<unsigned char>(c))) {
        t.push_back(c);
        break;
      }
    }
    while (in.get(c) && !std::isspace(static_cast<unsigned char>(c))) t.push_back(c);
    return t;
  };
  const std::string magic = token();
  if (magic != "P5" && magic != "P2") throw Error(where + ": not a PGM image (P2/P5)");
  int w = 0, h = 0, maxval = 0;
  try {
    w = std::stoi(token());
    h = std::stoi(token());
    maxval = std::stoi(token());
  } catch (const std::exception&) {
    throw Error(where + ": corrupt PGM header");
  }
  if (w <= 0 || h <= 0 || maxval <= 0 || maxval > 65535 || double(w) * h > 4.0e8)
    throw Error(where + ": corrupt PGM header");
  // the pixels must be in the file before they are given memory (P5: 1 or 2 bytes each, P2: a
  // digit and a separator at least)
  const std::streampos header_end = in.tellg();
  in.seekg(0, std::ios::end);
  const double left = static_cast<double>(in.tellg() - header_end);
  in.seekg(header_end);
  if (double(w) * h * (magic == "P5" ? (maxval < 256 ? 1 : 2) : 2) > left + 1)
    throw Error(where + ": truncated PGM data");
  GreyImage img{w, h, std::vector<float>(static_cast<std::size_t>(w) * h)};
  if (magic == "P5") {
    const int bytes = maxval < 256 ? 1 : 2;
    std::vector<unsigned char> raw(img.value.size() * bytes);
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
    if (in.gcount() != static_cast<std::streamsize>(raw.size()))
      throw Error(where + ": truncated PGM data");
    for (std::size_t i = 0; i < img.value.size(); ++i) {
      const int v = bytes == 1 ? raw[i] : (raw[2 * i] << 8 | raw[2 * i + 1]);
      img.value[i] = static_cast<float>(v) / maxval;
    }
  } else {
    for (auto& v : img.value) {
      const std::string t = token();
      if (t.empty()) throw Error(where + ": truncated PGM data");
      v = static_cast<float>(std::atof(t.c_str())) / maxval;
    }
  }
  return img;
}

GreyImage read_png_grey(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(where.c_str(), "rb"), &std::fclose);
  if (!file) throw Error(where + ": cannot open image");
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_stdio(&image, file.get()))
    throw Error(where + ": not a readable PNG (" + image.message + ")");
  image.format = PNG_FORMAT_GRAY;
  // within the size limit, and within what the file can hold: deflate compresses at most
  // 1032:1 (a header that claims more is corrupt; checked before the pixels get memory)
  std::error_code ec;
  const double bytes = static_cast<double>(std::filesystem::file_size(path, ec));
  if (double(image.width) * image.height > 4.0e8 ||
      double(image.width) * image.height > 1100.0 * bytes) {
    png_image_free(&image);
    throw Error(where + ": image too large for its file (corrupt PNG)");
  }
  std::vector<unsigned char> buffer(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr))
    throw Error(where + ": corrupt PNG (" + image.message + ")");
  GreyImage img{static_cast<int>(image.width), static_cast<int>(image.height), {}};
  img.value.resize(buffer.size());
  for (std::size_t i = 0; i < buffer.size(); ++i) img.value[i] = buffer[i] / 255.0f;
  return img;
}

}  // namespace

RosMap load_ros_map(const std::filesystem::path& yaml_path) {
  const std::string where = yaml_path.string();
  const auto y = read_flat_yaml(yaml_path);

  RosMap map;
  const auto image = y.find("image");
  if (image == y.end() || image->second.empty()) throw Error(where + ": missing 'image'");
  map.image = std::filesystem::path(image->second).is_absolute()
                  ? std::filesystem::path(image->second)
                  : yaml_path.parent_path() / image->second;
  map.resolution = yaml_number(y, "resolution", where);
  if (!(map.resolution > 0.0)) throw Error(where + ": 'resolution' must be positive");

  // origin: [x, y, yaw]
  const auto origin = y.find("origin");
  if (origin == y.end()) throw Error(where + ": missing 'origin'");
  {
    std::string o = trim(origin->second);
    if (o.size() < 2 || o.front() != '[' || o.back() != ']')
      throw Error(where + ": 'origin' must be a list [x, y, yaw]");
    std::stringstream ss(o.substr(1, o.size() - 2));
    std::string part;
    int i = 0;
    while (std::getline(ss, part, ',')) {
      if (i >= 3) throw Error(where + ": 'origin' must have 3 numbers");
      char* end = nullptr;
      part = trim(part);
      map.origin[i] = std::strtod(part.c_str(), &end);
      if (part.empty() || *end != '\0' || !std::isfinite(map.origin[i]))
        throw Error(where + ": 'origin' must have 3 numbers");
      ++i;
    }
    if (i != 3) throw Error(where + ": 'origin' must have 3 numbers");
  }
  const double negate = yaml_number(y, "negate", where);
  if (negate != 0.0 && negate != 1.0) throw Error(where + ": 'negate' must be 0 or 1");
  map.negate = negate != 0.0;
  map.occupied_thresh = yaml_number(y, "occupied_thresh", where);
  map.free_thresh = yaml_number(y, "free_thresh", where);
  if (map.occupied_thresh <= 0.0 || map.occupied_thresh > 1.0 || map.free_thresh < 0.0 ||
      map.free_thresh > map.occupied_thresh)
    throw Error(where + ": need 0 <= free_thresh <= occupied_thresh <= 1");

  std::error_code ec;
  if (!std::filesystem::is_regular_file(map.image, ec))
    throw Error(where + ": image '" + map.image.string() + "' not found");
  const std::string ext = map.image.extension().string();
  const GreyImage img =
      (ext == ".png" || ext == ".PNG") ? read_png_grey(map.image) : read_pnm(map.image);

  // a map within 1000 km of its frame's origin: its walls are single-precision meshes (a
  // resolution of 4e104 m made them infinite; found by the ros_map fuzz target)
  constexpr double kMaxExtent = 1e6;  // metres
  const double extent = std::max(std::abs(map.origin.x()), std::abs(map.origin.y())) +
                        std::max(img.width, img.height) * map.resolution;
  if (!(extent <= kMaxExtent))
    throw Error(where + ": the map reaches " + std::to_string(extent) +
                " m from its origin (at most 1e6 m: check 'resolution' and 'origin')");

  // occupancy as map_server computes it: p = (1 - value) unless negated; occupied above the
  // threshold
  map.grid = OccupancyGrid(map.origin.head<2>(), map.resolution, img.width, img.height);
  for (int r = 0; r < img.height; ++r) {
    for (int c = 0; c < img.width; ++c) {
      const float v = img.value[static_cast<std::size_t>(r) * img.width + c];
      const double p = map.negate ? v : 1.0 - v;
      if (p > map.occupied_thresh) map.grid.set_occupied({c, img.height - 1 - r});
    }
  }
  return map;
}

void write_ros_map(const std::filesystem::path& yaml_path, const OccupancyGrid& grid,
                   const std::vector<std::uint8_t>* known) {
  assert(!known || known->size() == grid.size());
  std::filesystem::path pgm_path = yaml_path;
  pgm_path.replace_extension(".pgm");
  // the image: its first row is the grid's top row
  std::ofstream pgm(pgm_path, std::ios::binary);
  pgm << "P5\n" << grid.width() << " " << grid.height() << "\n255\n";
  std::string row(static_cast<std::size_t>(grid.width()), '\0');
  for (int y = grid.height() - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width(); ++x) {
      const Cell c{x, y};
      const bool unknown = known && (*known)[grid.index(c)] == 0;
      row[static_cast<std::size_t>(x)] = static_cast<char>(grid.occupied(c) ? 0
                                                           : unknown        ? 205
                                                                            : 254);
    }
    pgm.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  if (!pgm.flush()) throw Error(pgm_path.string() + ": cannot write");
  // the yaml, with the numbers exact
  std::ofstream yaml(yaml_path);
  yaml << std::setprecision(17) << "image: " << pgm_path.filename().string()
       << "\nresolution: " << grid.cell_size() << "\norigin: [" << grid.origin().x() << ", "
       << grid.origin().y() << ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  if (!yaml.flush()) throw Error(yaml_path.string() + ": cannot write");
}

TriangleMesh extrude_ros_map(const RosMap& map, double wall_height) {
  const OccupancyGrid& g = map.grid;
  const double cs = g.cell_size();
  const double yaw = map.origin.z();
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector2d o = g.origin();
  std::vector<std::uint8_t> taken(g.size(), 0);
  TriangleMesh mesh;

  // greedy rectangles: extend right as far as occupied, then up while the whole span is
  auto free_or_taken = [&](int x, int y) { return !g.occupied({x, y}) || taken[g.index({x, y})]; };
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      if (free_or_taken(x, y)) continue;
      int x1 = x;
      while (x1 + 1 < g.width() && !free_or_taken(x1 + 1, y)) ++x1;
      int y1 = y;
      for (bool grow = true; grow && y1 + 1 < g.height();) {
        for (int xi = x; xi <= x1; ++xi) {
          if (free_or_taken(xi, y1 + 1)) {
            grow = false;
            break;
          }
        }
        if (grow) ++y1;
      }
      for (int yi = y; yi <= y1; ++yi)
        for (int xi = x; xi <= x1; ++xi) taken[g.index({xi, yi})] = 1;

      const Eigen::Vector3f lo(float(x * cs), float(y * cs), 0.0f);
      const Eigen::Vector3f hi(float((x1 + 1) * cs), float((y1 + 1) * cs), float(wall_height));
      const auto first = static_cast<std::uint32_t>(mesh.vertices.size());
      mesh.add_box(lo, hi, 0);
      // into the map frame: rotate by the origin's yaw about the lower-left pixel, then shift
      for (auto i = first; i < mesh.vertices.size(); ++i) {
        auto& v = mesh.vertices[i];
        const double vx = v.x(), vy = v.y();
        v.x() = static_cast<float>(o.x() + c * vx - s * vy);
        v.y() = static_cast<float>(o.y() + s * vx + c * vy);
      }
    }
  }
  return mesh;
}

}  // namespace pss
