// Fuzz target: the HTTP query parameters. Every input is a query string, decoded and split as
// cpp-httplib does for a request, then read the way each route reads it. Properties: a value is
// either what the route expects (finite numbers, integers in range, a known predictor) or a
// ServiceError 400 that names the parameter.
#include <httplib.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.hpp"
#include "pss/server/query.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  httplib::Params params;
  httplib::detail::parse_query_text(text, params);
  const pss::Query q(params);
  const auto refused = [](const pss::ServiceError& e, const char* name) {
    PSS_FUZZ_CHECK(e.status() == 400);
    PSS_FUZZ_CHECK(std::string(e.what()).rfind(name, 0) == 0);
  };

  // the numbers of state, frame.png and syncs
  for (const char* name : {"t", "from", "to"}) {
    try {
      if (const auto v = q.number(name)) PSS_FUZZ_CHECK(std::isfinite(*v));
    } catch (const pss::ServiceError& e) {
      refused(e, name);
    }
  }
  // the integers
  for (const auto& [name, max] :
       {std::pair<const char*, std::size_t>{"width", 1920}, {"height", 1080}, {"limit", 100000}}) {
    try {
      const std::size_t v = q.integer(name, 7, max);
      PSS_FUZZ_CHECK(v == 7 || (v >= 1 && v <= max));
    } catch (const pss::ServiceError& e) {
      refused(e, name);
    }
  }
  // the predictor, for state (one) and frame.png (or both)
  for (const bool both : {false, true}) {
    try {
      const std::string p = q.predictor(both);
      PSS_FUZZ_CHECK(p == "pss" || p == "extrapolation" || (both && p == "both"));
    } catch (const pss::ServiceError& e) {
      refused(e, "predictor");
    }
  }
  (void)q.text("camera", "follow");
  return 0;
}
