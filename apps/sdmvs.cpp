// sdmvs: the command-line front end. It only parses options and calls one library entry point
// per stage (LoadWorkspace, RunDepthStage, RunFusion); everything else lives in libsdmvs.
//
// Exit codes: 0 success, 1 an error while running (the message names the file or option),
// 2 a usage error (unknown flag, bad value, bad --config line).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth_stage.h"
#include "sdmvs/mvs/fusion.h"
#include "sdmvs/mvs/patch_match_options.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/ini_file.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Seconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f s", seconds);
  return text;
}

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

// A usage error: reported like a CLI parse error (exit code 2).
class UsageError : public Error {
 public:
  using Error::Error;
};

// ---- option tables: one list per options struct, used for the flags, the --config keys and
// the run report, so the three can never disagree ----------------------------------------------

template <typename Visitor>
void VisitWorkspaceOptions(WorkspaceOptions& o, Visitor&& visit) {
  visit("input_format", o.input_format, "auto | colmap | mvsnet | middlebury");
  visit("image_path", o.image_path, "images folder (default <workspace>/images)");
  visit("sparse_path", o.sparse_path,
        "sparse model folder (default <workspace>/sparse or sparse/0); middlebury: the *_par.txt");
  visit("output_path", o.output_path, "where stereo/ and fused.ply go (default: the workspace)");
  visit("max_image_size", o.max_image_size, "pixels, longest image side; 0 = full resolution");
  visit("max_src_images", o.max_src_images, "source views per reference view, 1..32");
  visit("min_triangulation_angle", o.min_triangulation_angle,
        "degrees: shared sparse points below it do not count for view selection");
  visit("depth_min", o.depth_min, "scene units; 0 = from sparse points / cams");
  visit("depth_max", o.depth_max, "scene units; 0 = from sparse points / cams");
  visit("bbox", o.bbox,
        "region of interest xmin,ymin,zmin,xmax,ymax,zmax: depth ranges from its corners, fused "
        "points outside it dropped");
}

template <typename Visitor>
void VisitFusionOptions(FusionOptions& o, Visitor&& visit) {
  visit("min_consistent", o.min_consistent, "source views that must agree with the reference");
  visit("max_reproj_error", o.max_reproj_error, "pixels, forward-backward reprojection error");
  visit("max_depth_diff", o.max_depth_diff, "relative depth difference");
  visit("max_normal_error", o.max_normal_error, "degrees between normals");
  visit("input_type", o.input_type, "which maps to fuse: geometric | photometric");
  visit("max_image_size", o.max_image_size, "informational; the maps carry their own size");
}

template <typename Options, typename Visit>
nlohmann::json ToJson(Options options, Visit visit_fields) {
  nlohmann::json json = nlohmann::json::object();
  visit_fields(options, [&](const char* name, const auto& value, const char*) {
    json[name] = JsonValue(value);
  });
  return json;
}

// ---- settings of one invocation -------------------------------------------------------------

struct Settings {
  std::string workspace;
  WorkspaceOptions workspace_options;
  PatchMatchOptions patch_match;
  FusionOptions fusion;
  DepthStageOptions stage;
  std::string views;        // --views i:j
  std::string config_path;  // --config
  bool quiet = false;
  bool check_devices = false;
  std::string help_topic;
};

// Which flags a subcommand takes.
struct Flags {
  bool depth = false;   // device, PatchMatch, views, seed
  bool fusion = false;  // Fusion
};

template <typename T>
CLI::Option* AddValue(CLI::App* app, const std::string& name, T& value, const std::string& help,
                      const std::string& group) {
  CLI::Option* option = app->add_option(name, value, help)->group(group);
  if constexpr (std::is_same_v<T, bool>) {
    option->default_str(value ? "true" : "false");
  } else {
    option->capture_default_str();
  }
  return option;
}

void AddWorkspaceFlags(CLI::App* app, Settings& s, Flags flags) {
  app->add_option("workspace", s.workspace,
                  "workspace folder (COLMAP dense workspace, MVSNet folder, or Middlebury)")
      ->required();
  const std::string general = "General";
  VisitWorkspaceOptions(s.workspace_options, [&](const char* name, auto& value, const char* help) {
    AddValue(app, std::string("--") + name, value, help, general);
  });
  app->add_flag("--overwrite", s.stage.overwrite, "recompute outputs that already exist")
      ->group(general);
  app->add_flag("--quiet", s.quiet, "no banner, no per-view lines")->group(general);
  app->add_option("--config", s.config_path,
                  "INI file with [general], [PatchMatch], [Fusion] sections; flags given on "
                  "the command line win")
      ->group(general);
  if (flags.depth) {
    AddValue(app, "--device", s.stage.device, "auto | cpu | gpu | <platform>:<device>", general);
    app->add_option("--views", s.views,
                    "i:j computes only views i..j-1 (sharding across machines); default all")
        ->group(general);
    CLI::Option* seed =
        app->add_option("--seed", s.patch_match.seed, "shortcut for --PatchMatch.seed")
            ->group(general);
    AddValue(app, "--segmentation", s.stage.segmentation.method,
             "instance masks for --PatchMatch.cost_patch/propagation deformed: auto (masks/ when "
             "every view has one, else graph) | sam (masks/ required) | graph | slic | none",
             general);
    AddValue(app, "--write_previews", s.stage.write_previews,
             "write stereo/previews/<name>.depth.png (true | false)", general);
    VisitPatchMatchOptions(s.patch_match, [&](const char* name, auto& value, const char* help) {
      CLI::Option* option =
          AddValue(app, std::string("--PatchMatch.") + name, value, help, "PatchMatch");
      if (std::string(name) == "seed") option->excludes(seed);
    });
  }
  if (flags.fusion) {
    VisitFusionOptions(s.fusion, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Fusion.") + name, value, help, "Fusion");
    });
  }
}

// ---- --config ---------------------------------------------------------------------------------

// Where each option set from the config file came from, for error messages.
using ConfigOrigins = std::map<std::string, std::string>;  // "--PatchMatch.refine" -> "f.ini:3"

// Flag spelling of an INI entry, or "" for an unknown section.
std::string FlagForEntry(const IniEntry& entry) {
  if (entry.section.empty() || entry.section == "general") {
    return "--" + entry.key;  // dotted keys ("PatchMatch.refine") work here too
  }
  if (entry.section == "PatchMatch" || entry.section == "Fusion") {
    return "--" + entry.section + "." + entry.key;
  }
  return "";
}

// Every flag any reconstruction subcommand knows, so that one config file can serve run, depth
// and fuse: keys of another subcommand are skipped, unknown keys are errors.
std::set<std::string> AllKnownFlags() {
  CLI::App scratch;
  Settings s;
  AddWorkspaceFlags(&scratch, s, Flags{true, true});
  std::set<std::string> names;
  for (const CLI::Option* option : scratch.get_options()) {
    for (const std::string& name : option->get_lnames()) names.insert("--" + name);
  }
  return names;
}

ConfigOrigins ApplyConfig(CLI::App* app, const std::string& path) {
  ConfigOrigins origins;
  const std::vector<IniEntry> entries = [&] {
    try {
      return ReadIniFile(path);
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  }();
  const std::set<std::string> known = AllKnownFlags();
  for (const IniEntry& entry : entries) {
    const std::string where = path + ":" + std::to_string(entry.line);
    const std::string flag = FlagForEntry(entry);
    if (flag.empty()) {
      throw UsageError(where + ": unknown section [" + entry.section +
                       "]: allowed sections are general, PatchMatch, Fusion");
    }
    if (flag == "--config" || flag == "--help") {
      throw UsageError(where + ": '" + entry.key + "' cannot be set from a config file");
    }
    CLI::Option* option = app->get_option_no_throw(flag);
    if (option == nullptr) {
      if (known.count(flag)) continue;  // meant for another subcommand
      const std::string section = entry.section.empty() ? "general" : entry.section;
      throw UsageError(where + ": unknown option '" + entry.key + "' in [" + section +
                       "] (see 'sdmvs " + app->get_name() + " --help')");
    }
    if (option->count() > 0 && origins.count(flag) == 0) continue;  // command line wins
    try {
      option->clear();
      if (option->get_expected_min() == 0) {
        // A flag (--overwrite, --quiet): the value says whether it is set.
        bool on = false;
        if (!CLI::detail::lexical_cast(entry.value, on)) {
          throw UsageError(where + ": " + flag + " '" + entry.value + "': expected true or false");
        }
        if (!on) continue;
        option->add_result("true");
      } else {
        option->add_result(entry.value);
      }
      option->run_callback();
    } catch (const CLI::Error& e) {
      throw UsageError(where + ": " + e.what());
    }
    origins[flag] = where;
  }
  return origins;
}

// Re-throws an option-check error with the config line that set the option, if one did.
[[noreturn]] void RethrowWithOrigin(const Error& e, const ConfigOrigins& origins) {
  const std::string message = e.what();
  const std::string flag = message.substr(0, message.find_first_of(" :"));
  const auto it = origins.find(flag);
  if (it != origins.end()) throw UsageError(it->second + ": " + message);
  throw UsageError(message);
}

// ---- the stages -------------------------------------------------------------------------------

void ParseViews(const std::string& text, DepthStageOptions* stage) {
  if (text.empty()) return;
  const std::string usage =
      "--views '" + text + "': expected i:j (first view, one past the last), e.g. 0:10";
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw UsageError(usage);
  const std::string first = text.substr(0, colon), last = text.substr(colon + 1);
  auto parse = [&](const std::string& part, int fallback) {
    if (part.empty()) return fallback;
    size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(part, &used);
    } catch (const std::exception&) {
      throw UsageError(usage);
    }
    if (used != part.size() || value < 0) throw UsageError(usage);
    return value;
  };
  stage->view_begin = parse(first, 0);
  stage->view_end = parse(last, -1);
  if (stage->view_end != -1 && stage->view_end <= stage->view_begin) {
    throw UsageError("--views '" + text + "': the range is empty (j must be greater than i)");
  }
}

void CheckViewRange(const DepthStageOptions& stage, size_t num_views) {
  const int n = static_cast<int>(num_views);
  if (stage.view_begin >= n || stage.view_end > n) {
    throw UsageError("--views " + std::to_string(stage.view_begin) + ":" +
                     (stage.view_end < 0 ? std::string() : std::to_string(stage.view_end)) +
                     ": the workspace has " + std::to_string(n) + " views (0:" +
                     std::to_string(n) + ")");
  }
}

bool CoversAllViews(const DepthStageOptions& stage, size_t num_views) {
  return stage.view_begin == 0 &&
         (stage.view_end < 0 || stage.view_end >= static_cast<int>(num_views));
}

void PrintBanner(const Settings& s, bool depth, bool fusion, std::string* device_line) {
  if (depth) {
    *device_line = SelectDevice(s.stage.device).Describe();
  }
  if (s.quiet) return;
  std::cout << "sdmvs " << SDMVS_VERSION << "\n";
  if (depth) std::cout << "device: " << *device_line << "\n";
  // The options as INI sections, so that the banner can be pasted into a --config file.
  std::cout << "[general]\n";
  if (depth) std::cout << "  device = " << s.stage.device << "\n";
  WorkspaceOptions workspace_options = s.workspace_options;
  VisitWorkspaceOptions(workspace_options, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << value << "\n";
  });
  if (depth) s.patch_match.Print();
  if (fusion) s.fusion.Print();
  std::cout << std::flush;
}

Workspace LoadAndDescribe(const Settings& s) {
  const auto start = Clock::now();
  Workspace workspace = LoadWorkspace(s.workspace, s.workspace_options);
  if (!s.quiet) {
    std::cout << "workspace: " << workspace.root << " (" << workspace.format << ", "
              << workspace.model.views.size() << " views, " << workspace.model.points.size()
              << " sparse points), loaded in " << Seconds(SecondsSince(start)) << "\n"
              << "output: " << workspace.output_root << "\n"
              << std::flush;
  }
  return workspace;
}

void PrintDepthReport(const DepthStageReport& report) {
  std::cout << "depth: " << report.views_computed << " view passes computed, "
            << report.views_skipped << " skipped (outputs exist) in " << Seconds(report.seconds)
            << "\n";
}

void PrintFusionReport(const FusionReport& report) {
  std::cout << "fused.ply: " << report.path << " (" << report.num_points << " points";
  if (report.seconds > 0) std::cout << ", fused in " << Seconds(report.seconds);
  std::cout << ")\n";
}

int RunDepth(Settings& s) {
  std::string device;
  PrintBanner(s, true, false, &device);
  const Workspace workspace = LoadAndDescribe(s);
  CheckViewRange(s.stage, workspace.model.views.size());
  const DepthStageReport report = RunDepthStage(workspace, s.patch_match, s.stage);
  PrintDepthReport(report);
  return 0;
}

int RunFuse(Settings& s) {
  std::string device;
  PrintBanner(s, false, true, &device);
  const Workspace workspace = LoadAndDescribe(s);
  const FusionReport report = RunFusion(workspace, s.fusion, s.stage.overwrite);
  PrintFusionReport(report);
  return 0;
}

int RunAll(Settings& s, const std::vector<std::string>& argv) {
  const auto start = Clock::now();
  std::string device;
  PrintBanner(s, true, true, &device);
  const auto load_start = Clock::now();
  const Workspace workspace = LoadAndDescribe(s);
  const double load_seconds = SecondsSince(load_start);
  CheckViewRange(s.stage, workspace.model.views.size());

  const DepthStageReport depth = RunDepthStage(workspace, s.patch_match, s.stage);
  PrintDepthReport(depth);

  nlohmann::json report;
  report["version"] = SDMVS_VERSION;
  report["command"] = argv;
  report["workspace"] = workspace.root;
  report["format"] = workspace.format;
  report["views"] = workspace.model.views.size();
  report["device"] = depth.device.empty() ? device : depth.device;
  report["options"]["general"] = ToJson(s.workspace_options, [](auto& o, auto&& v) {
    VisitWorkspaceOptions(o, v);
  });
  report["options"]["PatchMatch"] = ToJson(s.patch_match, [](auto& o, auto&& v) {
    VisitPatchMatchOptions(o, v);
  });
  report["options"]["Fusion"] =
      ToJson(s.fusion, [](auto& o, auto&& v) { VisitFusionOptions(o, v); });
  report["options"]["views"] = {s.stage.view_begin, s.stage.view_end};
  report["seconds"]["load"] = load_seconds;
  report["seconds"]["depth"] = depth.seconds;
  report["depth"] = {{"views_computed", depth.views_computed},
                     {"views_skipped", depth.views_skipped},
                     {"view_seconds", depth.view_seconds},
                     {"evaluations", depth.evaluations},
                     {"peak_device_bytes", depth.peak_device_bytes}};

  if (CoversAllViews(s.stage, workspace.model.views.size())) {
    const FusionReport fusion = RunFusion(workspace, s.fusion, s.stage.overwrite);
    PrintFusionReport(fusion);
    report["seconds"]["fusion"] = fusion.seconds;
    report["points"] = fusion.num_points;
    report["fused_path"] = fusion.path;
  } else {
    std::cout << "fusion: skipped, --views " << s.views << " covers only part of the "
              << workspace.model.views.size()
              << " views; run 'sdmvs fuse' when every shard is done\n";
    report["points"] = nullptr;
  }
  const double total = SecondsSince(start);
  report["seconds"]["total"] = total;
  const std::string report_path =
      (std::filesystem::path(workspace.output_root) / "sdmvs-report.json").string();
  WriteFileAtomically(report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  std::cout << "report: " << report_path << "\n"
            << "total: " << Seconds(total) << "\n";
  return 0;
}

int RunDevices(const Settings& s) {
  const std::vector<DeviceInfo> devices = ListDevices();
  if (devices.empty()) {
    std::cerr << "error: no OpenCL device found; install pocl-opencl-icd\n";
    return 1;
  }
  int failures = 0;
  for (const DeviceInfo& device : devices) {
    std::cout << device.Describe() << "\n" << std::flush;
    if (!s.check_devices) continue;
    try {
      std::cout << "  check: " << CheckDevice(device) << "\n" << std::flush;
    } catch (const std::exception& e) {
      std::cout << "  check FAILED: " << e.what() << "\n" << std::flush;
      ++failures;
    }
  }
  if (failures > 0) {
    std::cerr << "error: " << failures << " of " << devices.size()
              << " devices failed the self-check\n";
    return 1;
  }
  return 0;
}

int Main(int argc, char** argv) {
  CLI::App app("sdmvs " SDMVS_VERSION
               ": multi-view stereo (PatchMatch MVS on OpenCL) from calibrated images to a "
               "fused point cloud",
               "sdmvs");
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  Settings s;

  CLI::App* run = app.add_subcommand("run", "depth maps, then fusion into fused.ply");
  AddWorkspaceFlags(run, s, Flags{true, true});
  CLI::App* depth = app.add_subcommand("depth", "depth and normal maps per view (stereo/)");
  AddWorkspaceFlags(depth, s, Flags{true, false});
  CLI::App* fuse = app.add_subcommand("fuse", "fuse existing depth maps into fused.ply");
  AddWorkspaceFlags(fuse, s, Flags{false, true});
  CLI::App* devices = app.add_subcommand("devices", "list the OpenCL devices (--device ids)");
  devices->add_flag("--check", s.check_devices, "build and run a small kernel on each device");
  CLI::App* version = app.add_subcommand("version", "print the version");
  CLI::App* help = app.add_subcommand("help", "help for sdmvs or for one subcommand");
  help->add_option("subcommand", s.help_topic, "run | depth | fuse | devices | version");

  if (argc > 1 && argv[1][0] != '-') {
    const std::string name = argv[1];
    bool known = false;
    for (const char* sub : {"run", "depth", "fuse", "devices", "version", "help"}) {
      known = known || name == sub;
    }
    if (!known) {
      std::cerr << "error: unknown subcommand '" << name
                << "': allowed values are run, depth, fuse, devices, version, help\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string where = "sdmvs";
    for (CLI::App* sub : app.get_subcommands()) where += " " + sub->get_name();
    std::cerr << "error: " << e.what() << " (see '" << where << " --help')\n";
    return 2;
  }

  if (*version) {
    std::cout << "sdmvs " << SDMVS_VERSION << "\n";
    return 0;
  }
  if (*help) {
    if (s.help_topic.empty()) {
      std::cout << app.help();
      return 0;
    }
    try {
      std::cout << app.get_subcommand(s.help_topic)->help();
    } catch (const CLI::OptionNotFound&) {
      std::cerr << "error: no subcommand '" << s.help_topic
                << "': allowed values are run, depth, fuse, devices, version, help\n";
      return 2;
    }
    return 0;
  }
  if (*devices) return RunDevices(s);

  CLI::App* active = *run ? run : (*depth ? depth : fuse);
  ConfigOrigins origins;
  if (!s.config_path.empty()) origins = ApplyConfig(active, s.config_path);
  ParseViews(s.views, &s.stage);
  s.stage.quiet = s.quiet;
  s.fusion.max_image_size = s.workspace_options.max_image_size;
  // Without geometric passes only photometric maps exist; fuse those unless told otherwise.
  if (s.patch_match.num_geom_passes == 0 && active != fuse) {
    CLI::Option* input_type = active->get_option_no_throw("--Fusion.input_type");
    if (input_type != nullptr && input_type->count() == 0) s.fusion.input_type = "photometric";
  }
  try {
    s.workspace_options.Check();
    if (active != fuse) s.patch_match.Check();
    if (active != depth) s.fusion.Check();
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    RethrowWithOrigin(e, origins);
  }

  if (active == run) return RunAll(s, std::vector<std::string>(argv, argv + argc));
  if (active == depth) return RunDepth(s);
  return RunFuse(s);
}

}  // namespace
}  // namespace sdmvs

int main(int argc, char** argv) {
  try {
    return sdmvs::Main(argc, argv);
  } catch (const sdmvs::UsageError& e) {
    std::cout << std::flush;
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cout << std::flush;
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cout << std::flush;
    std::cerr << "error: unknown exception\n";
    return 1;
  }
}
