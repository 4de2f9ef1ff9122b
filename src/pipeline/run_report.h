// sdmvs-report.json of `sdmvs run`: what ran, with which options, how long each stage took
// and what it wrote.
#pragma once
#include <nlohmann/json.hpp>

#include <string>
#include <type_traits>
#include <vector>

#include "sdmvs/geometry/point_cleanup.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/pipeline/commands.h"

namespace sdmvs {

// JSON value of an option field; floats go through their shortest decimal form so that 0.2f
// reads 0.2 in the report, not 0.20000000298023224.
template <typename T>
nlohmann::json JsonValue(const T& value) {
  if constexpr (std::is_same_v<T, float>) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.7g", value);
    return std::stod(text);
  } else {
    return value;
  }
}

// {name: value} of every field `visit_fields(options, visitor)` visits.
template <typename Options, typename Visit>
nlohmann::json OptionsJson(const Options& options, Visit visit_fields) {
  nlohmann::json json = nlohmann::json::object();
  visit_fields(options, [&](const char* name, const auto& value, const char*) {
    json[name] = JsonValue(value);
  });
  return json;
}

// The report's "options" object: one entry per option group, as the --config sections.
nlohmann::json ReconstructionOptionsJson(const ReconstructionOptions& options);
// The depth stage's record: views computed and skipped, per-view-pass times, EM weights.
nlohmann::json DepthStageJson(const DepthStageReport& report);
nlohmann::json SupportPlaneJson(const SupportPlane& plane);
nlohmann::json CleanupJson(const CleanupReport& report);
nlohmann::json MeshJson(const MeshReport& report);

}  // namespace sdmvs
