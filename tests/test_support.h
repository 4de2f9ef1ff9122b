// Helpers shared by the tests: where the shared real data is, temporary folders, and the
// OpenCL devices every kernel test runs on (SDMVS_DEVICES=all => every device present).
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/core/model.h"
#include "sdmvs/mvs/depth/depth_stage.h"

namespace sdmvs::test {

// Whether a missing prerequisite (an OpenCL device, ../shared/data, a built binary) fails a
// test instead of skipping it: under CI (CI=true) and with SDMVS_REQUIRE_DEVICE=1, so that a
// broken PoCL install or a missing data folder cannot turn a suite into skips.
bool MissingPrerequisiteFails();

// ../shared/data next to the source tree (or $SDMVS_SHARED_DATA); "" when absent.
std::string SharedDataDir();
// A fresh empty folder under the build tree, named after the running test.
std::string TempDir();
// Devices to run kernel tests on: all with SDMVS_DEVICES=all, else the auto choice; empty
// (and tests skip) when there is no OpenCL platform. Where MissingPrerequisiteFails, the
// reason no device was found is also reported as a test failure.
std::vector<DeviceInfo> TestDevices();
// tests/kernels/cl/*.cl (thin kernels exposing single building blocks), embedded at build
// time; pass it to ClContext::Program beside the library's files.
const std::map<std::string, std::string>& TestKernelSources();
// Path of a built executable (sdmvs, sdmvs-synth) in the build tree.
std::string BinaryPath(const std::string& name);
// Runs a shell command, returns its exit status; stdout+stderr captured into *output.
int RunCommand(const std::string& command, std::string* output);
// The whole content of a file ("" when it cannot be read).
std::string ReadFileText(const std::string& path);

// The message of the Error that `f` throws ("" when it throws none).
std::string ErrorOf(const std::function<void()>& f);
// Three 32x24 views 0.4 apart on a line, looking at 12 sparse points around (0, 0, 4) that all
// three see: the smallest model the readers, the workspace checks and view selection accept.
Model TinyModel(const std::string& image_extension = ".png");
// Renders a small synthetic scene (no supersampling, 100 GT surface points, 300 sparse points)
// into dir/name and returns that folder: enough for the depth stage to run in seconds.
std::string WriteTinySyntheticScene(const std::string& dir, const std::string& name, int views,
                                    int width, int height);
// Depth-stage options for tests: no per-view lines, no preview PNGs; on `device` ("" = auto).
DepthStageOptions QuietDepthStage(const std::string& device = "");

}  // namespace sdmvs::test

// In a test body or SetUp: when `missing`, skips the test, or fails it where
// MissingPrerequisiteFails(); `what` (streamed) says what is missing.
#define SDMVS_SKIP_IF_MISSING(missing, what)                                                    \
  do {                                                                                          \
    if (missing) {                                                                              \
      if (::sdmvs::test::MissingPrerequisiteFails()) {                                          \
        GTEST_FAIL() << what << " (required: CI=true or SDMVS_REQUIRE_DEVICE=1 is set)";        \
      } else {                                                                                  \
        GTEST_SKIP() << what;                                                                   \
      }                                                                                         \
    }                                                                                           \
  } while (0)
