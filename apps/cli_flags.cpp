#include "cli_flags.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/depth/preset_options.h"
#include "sdmvs/util/ini_file.h"

namespace sdmvs::cli {
namespace {

// Flag spelling of an INI entry, or "" for an unknown section.
std::string FlagForEntry(const IniEntry& entry) {
  if (entry.section.empty() || entry.section == "general") {
    return "--" + entry.key;  // dotted keys ("PatchMatch.refine") work here too
  }
  if (entry.section == "PatchMatch" || entry.section == "Fusion" || entry.section == "Cleanup" ||
      entry.section == "Mesh" || entry.section == "Segmentation") {
    return "--" + entry.section + "." + entry.key;
  }
  return "";
}

// Every flag any reconstruction subcommand knows, so that one config file can serve run, depth
// and fuse: keys of another subcommand are skipped, unknown keys are errors.
std::set<std::string> AllKnownFlags() {
  CLI::App scratch;
  Settings s;
  AddWorkspaceFlags(&scratch, s, Flags{true, true, true, true});
  AddFileFlags(&scratch, s, "", "");
  AddValue(&scratch, "--clean", s.reconstruction.run_clean, "", "General");
  AddValue(&scratch, "--mesh", s.reconstruction.run_mesh, "", "General");
  AddValue(&scratch, "--report", s.reconstruction.html_report, "", "General");
  std::set<std::string> names;
  for (const CLI::Option* option : scratch.get_options()) {
    for (const std::string& name : option->get_lnames()) names.insert("--" + name);
  }
  return names;
}

// Sets the flags that neither the command line, nor --config, nor an earlier call set, and
// records `origin` for each, so that a check error on one names where its value came from.
void SetUnsetFlags(CLI::App* app, const std::vector<std::pair<std::string, std::string>>& flags,
                   const std::string& origin, ConfigOrigins* origins) {
  for (const auto& [flag, value] : flags) {
    CLI::Option* option = app->get_option_no_throw(flag);
    if (option == nullptr || option->count() > 0) continue;
    option->add_result(value);
    option->run_callback();
    (*origins)[flag] = origin;
  }
}

}  // namespace

void AddWorkspaceFlags(CLI::App* app, Settings& s, Flags flags) {
  ReconstructionOptions& r = s.reconstruction;
  app->add_option("workspace", r.workspace,
                  "workspace folder (COLMAP dense workspace, MVSNet folder, or Middlebury)")
      ->required();
  const std::string general = "General";
  VisitWorkspaceOptions(r.workspace_options, [&](const char* name, auto& value, const char* help) {
    AddValue(app, std::string("--") + name, value, help, general);
  });
  app->add_flag("--overwrite", r.stage.overwrite, "recompute outputs that already exist")
      ->group(general);
  app->add_flag("--quiet", r.quiet, "no banner, no per-view lines")->group(general);
  app->add_flag("--verbose", r.verbose,
                "the banner also prints every option in force (INI sections, as in run.info)")
      ->group(general);
  app->add_option("--config", s.config_path,
                  "INI file with [general], [PatchMatch], [Fusion] sections; flags given on "
                  "the command line win")
      ->group(general);
  if (flags.depth || flags.fusion) {
    app->add_flag("--mpi", s.mpi,
                  "spread the views over the ranks of an MPI job (automatic under mpirun / srun)")
        ->group(general);
    AddValue(app, "--mpi_timeout", s.cluster.timeout_seconds,
             "seconds a busy rank may stay silent before the MPI job is ended", general);
  }
  if (flags.depth) {
    app->add_option("--method", r.method,
                    "acmmp (the ACMMP-class baseline, the --PatchMatch defaults) | sdmvs (every "
                    "SD-MVS part: deformed patches and propagation, propagation over 3 scales "
                    "(the cost at 1), spherical refinement, EM; see docs/method.md); flags given "
                    "explicitly win, and the method's values win over the preset's")
        ->group(general)
        ->capture_default_str();
    app->add_option("--preset", r.preset,
                    "speed/quality preset: fast | default | high; sets --max_image_size, "
                    "--max_src_images, --PatchMatch.cost_scales, num_iterations, num_geom_passes, "
                    "num_geom_iterations, photometric_scale, --Fusion.max_normal_error (see "
                    "docs/method.md); flags given "
                    "explicitly win")
        ->group(general)
        ->capture_default_str();
    VisitDepthStageOptions(r.stage, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--") + name, value, help, general);
    });
    app->add_option("--views", r.views,
                    "i:j computes only views i..j-1 (sharding across machines); default all")
        ->group(general);
    CLI::Option* seed =
        app->add_option("--seed", r.patch_match.seed, "shortcut for --PatchMatch.seed")
            ->group(general);
    AddValue(app, "--segmentation", r.stage.segmentation.method,
             "instance masks for --PatchMatch.cost_patch/propagation deformed: auto (masks/ when "
             "every view has one, else graph) | sam (masks/ required) | graph | slic | none",
             general);
    VisitSegmentationOptions(r.stage.segmentation, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Segmentation.") + name, value, help, "Segmentation");
    });
    VisitPatchMatchOptions(r.patch_match, [&](const char* name, auto& value, const char* help) {
      CLI::Option* option =
          AddValue(app, std::string("--PatchMatch.") + name, value, help, "PatchMatch");
      if (std::string(name) == "seed") option->excludes(seed);
    });
  }
  if (flags.fusion) {
    VisitFusionOptions(r.fusion, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Fusion.") + name, value, help, "Fusion");
    });
  }
  if (flags.cleanup) {
    VisitCleanupOptions(r.cleanup, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Cleanup.") + name, value, help, "Cleanup");
    });
  }
  if (flags.mesh) {
    VisitMeshOptions(r.mesh, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Mesh.") + name, value, help, "Mesh");
    });
  }
}

void AddFileFlags(CLI::App* app, Settings& s, const std::string& input_help,
                  const std::string& output_help) {
  app->add_option("--input", s.reconstruction.input_path, input_help)->group("General");
  app->add_option("--output", s.reconstruction.output_file, output_help)->group("General");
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
                       "]: allowed sections are general, PatchMatch, Fusion, Cleanup, Mesh, Segmentation");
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

void ApplyMethodAndPreset(CLI::App* app, const std::string& method, const std::string& preset,
                          ConfigOrigins* origins) {
  try {
    SetUnsetFlags(app, MethodFlags(method), "--method " + method, origins);
    SetUnsetFlags(app, PresetNamed(preset).Flags(), "--preset " + preset, origins);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

[[noreturn]] void RethrowWithOrigin(const Error& e, const ConfigOrigins& origins) {
  const std::string message = e.what();
  const std::string flag = message.substr(0, message.find_first_of(" :"));
  const auto it = origins.find(flag);
  if (it != origins.end()) throw UsageError(it->second + ": " + message);
  throw UsageError(message);
}

}  // namespace sdmvs::cli
