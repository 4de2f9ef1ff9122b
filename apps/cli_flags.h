// The sdmvs command line's flag tables and --config files: every option struct's visitor
// becomes --<Group>.<field> flags (CLI11) and [Group] INI keys, so the flags, the config keys
// and the run report can never disagree.
#pragma once
#include <CLI/CLI.hpp>

#include <map>
#include <string>

#include "sdmvs/core/error.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/pipeline/commands.h"

namespace sdmvs::cli {

// What one invocation of run / depth / fuse / clean / mesh / devices / help sets.
struct Settings {
  ReconstructionOptions reconstruction;
  std::string config_path;    // --config
  bool mpi = false;           // --mpi: spread the work over the ranks of an MPI job
  ClusterOptions cluster;     // --mpi_timeout
  bool check_devices = false; // devices --check
  bool peak_devices = false;  // devices --peak
  std::string help_topic;     // help <subcommand>
};

// Which option groups a subcommand takes.
struct Flags {
  bool depth = false;    // device, PatchMatch, Segmentation, views, seed, method, preset
  bool fusion = false;   // Fusion
  bool cleanup = false;  // Cleanup
  bool mesh = false;     // Mesh
};

// One option with its default shown in --help ("true"/"false" for bools).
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

// The workspace positional and the groups `flags` names.
void AddWorkspaceFlags(CLI::App* app, Settings& s, Flags flags);
// clean / mesh: --input and --output, defaults inside the workspace.
void AddFileFlags(CLI::App* app, Settings& s, const std::string& input_help,
                  const std::string& output_help);

// Where each option set from a config file (or a method / preset) came from, for error
// messages: "--PatchMatch.refine" -> "f.ini:3".
using ConfigOrigins = std::map<std::string, std::string>;

// Applies the INI file at `path` to the flags of `app` that the command line did not set.
// Keys of another subcommand are skipped, unknown keys and sections are UsageErrors.
ConfigOrigins ApplyConfig(CLI::App* app, const std::string& path);

// The method's flags first, then the preset's, each only where neither the command line nor
// the config file set it: an explicit flag beats both, the method beats the preset.
void ApplyMethodAndPreset(CLI::App* app, const std::string& method, const std::string& preset,
                          ConfigOrigins* origins);

// Re-throws an option-check error as a UsageError prefixed with the config line (or method /
// preset) that set the option, if one did.
[[noreturn]] void RethrowWithOrigin(const Error& e, const ConfigOrigins& origins);

}  // namespace sdmvs::cli
