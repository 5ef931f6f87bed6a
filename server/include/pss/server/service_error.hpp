// The expected failures of the service, each with the HTTP status it answers.
#pragma once

#include <string>

#include "pss/predictor/types.hpp"

namespace pss {

// An expected failure with the HTTP status it answers (400, 401, 404, 409, 503, ...); the UDP
// intake counts and drops it.
class ServiceError : public Error {
 public:
  ServiceError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

}  // namespace pss
