// The query parameters of the HTTP API (see query.hpp).
#include "pss/server/query.hpp"

#include <charconv>
#include <cmath>

namespace pss {

double parse_query_number(std::string_view text, std::string_view what) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(v))
    throw ServiceError(400, std::string(what) + ": expected a finite number, got '" +
                                std::string(text.substr(0, 64)) + "'");
  return v;
}

std::string Query::text(const char* name, const std::string& fallback) const {
  const auto it = params_.find(name);
  return it == params_.end() ? fallback : it->second;
}

std::optional<double> Query::number(const char* name) const {
  const auto it = params_.find(name);
  if (it == params_.end()) return std::nullopt;
  return parse_query_number(it->second, name);
}

std::size_t Query::integer(const char* name, std::size_t fallback, std::size_t max) const {
  const auto it = params_.find(name);
  if (it == params_.end()) return fallback;
  const double v = parse_query_number(it->second, name);
  if (v != std::floor(v) || v < 1 || v > static_cast<double>(max))
    throw ServiceError(400, std::string(name) + ": expected an integer 1.." + std::to_string(max) +
                                ", got '" + it->second.substr(0, 32) + "'");
  return static_cast<std::size_t>(v);
}

bool Query::flag(const char* name, bool fallback) const {
  const auto it = params_.find(name);
  if (it == params_.end()) return fallback;
  if (it->second == "1" || it->second == "true") return true;
  if (it->second == "0" || it->second == "false") return false;
  throw ServiceError(400, std::string(name) + ": expected 1, 0, true or false, got '" +
                              it->second.substr(0, 32) + "'");
}

std::string Query::predictor(bool allow_both) const {
  const std::string p = text("predictor", "pss");
  if (p == "pss" || p == "extrapolation" || (allow_both && p == "both")) return p;
  if (p == "both")
    throw ServiceError(400,
                       "predictor: state answers one predictor (pss or extrapolation); both is "
                       "for frame.png");
  throw ServiceError(400, "predictor: expected pss, extrapolation" +
                              std::string(allow_both ? " or both" : "") + ", got '" +
                              p.substr(0, 32) + "'");
}

}  // namespace pss
