#include "json_util.hpp"

#include <fstream>

namespace pss {

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse errors, and numbers beyond a double
    throw Error(path.string() + ": malformed JSON (" + e.what() + ")");
  }
}

}  // namespace pss
