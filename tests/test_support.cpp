#include "test_support.h"

#include "sdmvs/core/error.h"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "sdmvs/synth/synthetic_scene.h"

namespace fs = std::filesystem;

namespace sdmvs::test {

bool MissingPrerequisiteFails() {
  auto set = [](const char* name, std::initializer_list<const char*> values) {
    const char* value = std::getenv(name);
    if (value == nullptr) return false;
    for (const char* v : values) {
      if (std::string(value) == v) return true;
    }
    return false;
  };
  return set("CI", {"true", "1"}) || set("SDMVS_REQUIRE_DEVICE", {"1", "true"});
}

std::string SharedDataDir() {
  if (const char* env = std::getenv("SDMVS_SHARED_DATA")) {
    return fs::is_directory(env) ? std::string(env) : std::string();
  }
  const fs::path candidate = fs::path(SDMVS_SOURCE_DIR) / ".." / "shared" / "data";
  return fs::is_directory(candidate) ? fs::canonical(candidate).string() : std::string();
}

std::string TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char& c : name) {
    if (c == '/' || c == ' ') c = '_';
  }
  const fs::path dir = fs::path(SDMVS_BINARY_DIR) / "test-tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::vector<DeviceInfo> TestDevices() {
  try {
    return DevicesFromEnvironment();
  } catch (const std::exception& e) {
    if (MissingPrerequisiteFails()) ADD_FAILURE() << "no OpenCL device: " << e.what();
    return {};
  }
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string BinaryPath(const std::string& name) {
  return (fs::path(SDMVS_BINARY_DIR) / name).string();
}

int RunCommand(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer;
  std::string text;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  const int status = pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Model TinyModel(const std::string& image_extension) {
  Model model;
  for (int i = 0; i < 3; ++i) {
    View v;
    v.name = "v" + std::to_string(i) + image_extension;
    v.camera.width = 32;
    v.camera.height = 24;
    v.camera.K << 30, 0, 16, 0, 30, 12, 0, 0, 1;
    v.camera.R = Eigen::AngleAxisd(-0.1 * (i - 1), Eigen::Vector3d::UnitY()).toRotationMatrix();
    v.camera.t = -v.camera.R * Eigen::Vector3d(0.4 * (i - 1), 0, 0);
    model.views.push_back(v);
  }
  for (int j = 0; j < 12; ++j) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(0.1 * (j % 4) - 0.15, 0.1 * (j / 4) - 0.1, 4 + 0.05 * j);
    p.views = {0, 1, 2};
    model.points.push_back(p);
  }
  return model;
}

std::string WriteTinySyntheticScene(const std::string& dir, const std::string& name, int views,
                                    int width, int height) {
  SynthOptions synth;
  synth.num_views = views;
  synth.width = width;
  synth.height = height;
  synth.supersample = 1;
  synth.gt_surface_points = 100;
  synth.num_sparse_points = 300;
  const std::string root = (fs::path(dir) / name).string();
  WriteSyntheticScene(RenderSyntheticScene(synth), root);
  return root;
}

DepthStageOptions QuietDepthStage(const std::string& device) {
  DepthStageOptions stage;
  if (!device.empty()) stage.device = device;
  stage.quiet = true;
  stage.write_previews = false;
  return stage;
}

}  // namespace sdmvs::test
