// Options of the reference robot shared by `pss simulate` and `pss experiment`, and the summary
// of a run.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "cli/args.hpp"
#include "pss/predictor/reference_robot.hpp"

namespace pss::cli {

void append_reference_options(std::vector<OptionSpec>& specs);
ReferenceParams reference_params(const Args& args);

nlohmann::ordered_json run_summary(const ReferenceRun& run);

}  // namespace pss::cli
