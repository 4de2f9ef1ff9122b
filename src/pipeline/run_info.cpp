#include "pipeline/run_info.h"

#include <sstream>
#include <type_traits>

namespace sdmvs {
namespace {

// "  name = value" with switches as true / false, which --config reads back.
struct IniLines {
  std::ostringstream& out;
  template <typename T>
  void operator()(const char* name, const T& value, const char* /*help*/) const {
    out << "  " << name << " = ";
    if constexpr (std::is_same_v<std::decay_t<T>, bool>) {
      out << (value ? "true" : "false");
    } else {
      out << value;
    }
    out << "\n";
  }
};

}  // namespace

std::string OptionsIni(const ReconstructionOptions& s, const OptionGroups& groups) {
  std::ostringstream out;
  const IniLines lines{out};
  out << "[general]\n";
  if (groups.depth) {
    lines("method", s.method, "");
    lines("preset", s.preset, "");
    VisitDepthStageOptions(s.stage, lines);
    lines("segmentation", s.stage.segmentation.method, "");
  }
  VisitWorkspaceOptions(s.workspace_options, lines);
  if (groups.surface) {
    lines("clean", s.run_clean, "");
    lines("mesh", s.run_mesh, "");
    lines("report", s.html_report, "");
  }
  if (groups.depth) {
    out << "[PatchMatch]\n";
    VisitPatchMatchOptions(s.patch_match, lines);
    out << "[Segmentation]\n";
    VisitSegmentationOptions(s.stage.segmentation, lines);
  }
  if (groups.fusion) {
    out << "[Fusion]\n";
    VisitFusionOptions(s.fusion, lines);
  }
  if (groups.surface) {
    out << "[Cleanup]\n";
    VisitCleanupOptions(s.cleanup, lines);
    out << "[Mesh]\n";
    VisitMeshOptions(s.mesh, lines);
  }
  return out.str();
}

}  // namespace sdmvs
