// The limits of the service's HTTP connections (see server/src/connections.hpp for how they are
// kept): slow or idle clients cannot hold the server.
#pragma once

#include <cstddef>

namespace pss {

struct ConnectionOptions {
  int workers = 64;  // requests answered at once
  std::size_t max_connections = 256;
  double header_timeout = 10.0;  // s
  double body_timeout = 10.0;    // s
  double idle_timeout = 5.0;     // s between requests of a keep-alive connection
  double write_timeout = 10.0;   // s of waiting for the client to take the answer
  std::size_t max_header_bytes = 16 * 1024;
  std::size_t max_body_bytes = 64 * 1024;
  std::size_t max_requests = 1000;  // per connection, then it closes
};

}  // namespace pss
