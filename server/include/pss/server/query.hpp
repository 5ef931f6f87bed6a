// The query parameters of the HTTP API, read and checked in one place: a handler takes every
// value through here, so bad input is a ServiceError 400 that names the parameter and never a
// value the service did not expect. Works on decoded parameters (cpp-httplib's Params).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "pss/server/service_error.hpp"

namespace pss {

// Throws ServiceError 400 "`what`: ..." unless `text` is a finite number.
double parse_query_number(std::string_view text, std::string_view what);

class Query {
 public:
  using Params = std::multimap<std::string, std::string>;
  explicit Query(const Params& params) : params_(params) {}

  bool has(const char* name) const { return params_.count(name) > 0; }
  // the first value of `name`, or `fallback` when absent
  std::string text(const char* name, const std::string& fallback = {}) const;
  // a finite number, when given
  std::optional<double> number(const char* name) const;
  // an integer in 1..max, `fallback` when absent
  std::size_t integer(const char* name, std::size_t fallback, std::size_t max) const;
  // a yes/no switch: 1/true or 0/false, `fallback` when absent
  bool flag(const char* name, bool fallback = false) const;
  // "pss" (the default), "extrapolation", or with allow_both also "both"
  std::string predictor(bool allow_both) const;

 private:
  const Params& params_;
};

}  // namespace pss
