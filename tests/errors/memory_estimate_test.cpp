// The memory estimate made before any work: it must cover what the allocator really hands out
// (counted by ClContext::Allocate), and a limit below it must stop the run before any
// allocation with advice that works.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

#include "child_process.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

TEST(MemoryEstimate, PyramidAndBufferSizesByHand) {
  // 64x48, 2 sources of 64x48 and 32x24, 3 levels, a geometric pass with deformed patches.
  PatchMatchOptions options;
  options.photometric_scale = "1";  // pass 1 geometric
  options.cost_scales = 3;
  options.cost_patch = "deformed";
  options.weight_pc = 0.2f;
  const PatchMatchPassShape shape = PatchMatchPassShape::For(64, 48, {{64, 48}, {32, 24}}, 1, options);
  EXPECT_TRUE(shape.geometric && shape.use_init && !shape.em_step);
  const PatchMatchBuffers b = PatchMatchBuffers::For(shape, options);
  const uint64_t ref_levels = 64 * 48 + 32 * 24 + 16 * 12, small_levels = 32 * 24 + 16 * 12 + 8 * 6;
  // + 1 float: the tail that keeps SampleCorner8's paired last-column read inside the buffer.
  EXPECT_EQ(b.images, (2 * ref_levels + small_levels + 1) * 4);
  EXPECT_EQ(b.depths, (64 * 48 + 32 * 24) * 4u);
  EXPECT_EQ(b.labels, ref_levels * 2);
  EXPECT_EQ(b.boundaries, ref_levels * 4);
  EXPECT_EQ(b.winners, 8u * 64 * 48 * 4);
  EXPECT_EQ(b.sample_lanes, 64u * 48 * 2);  // one ushort per pixel
  EXPECT_EQ(b.terms, 0u);
  EXPECT_EQ(b.Largest(), b.winners);
  const uint64_t n = 64 * 48;
  EXPECT_EQ(b.prior, 16u);  // one unused float4 without --PatchMatch.planar_prior
  // The parameter blocks: 2 sources x SRC_PARAM_STRIDE (32) floats; view info 3 x 12 ints.
  // C_pc (weight_pc 0.2) reads the images themselves: no buffer of its own.
  EXPECT_EQ(b.Total(), b.images + b.depths + b.labels + b.boundaries +
                           n * (16 + 4 + 4 + 4 + 2 + 32 + 4 + 12 + 4 + 12 + 4) + 2 * 32 * 4 + 3 * 12 * 4 + 16);
  // The planar prior: one float4 per pixel, and the photometric pass's second run has init maps.
  options.planar_prior = true;
  const PatchMatchPassShape photometric = PatchMatchPassShape::For(64, 48, {{64, 48}, {32, 24}}, 0, options);
  EXPECT_TRUE(photometric.use_init && !photometric.geometric);
  const PatchMatchBuffers p = PatchMatchBuffers::For(photometric, options);
  EXPECT_EQ(p.prior, n * 16);
  EXPECT_EQ(p.init_depth, n * 4);
}

// Estimate (from cameras and options only) against the bytes the allocator counted while the
// depth stage ran, for option sets that change which buffers exist and how big they are.
TEST(MemoryEstimate, CoversWhatTheAllocatorHandsOut) {
  const std::vector<DeviceInfo> devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  const std::string root = test::WriteTinySyntheticScene(dir, "scene", 3, 64, 48);
  struct Variant {
    const char* name;
    std::function<void(PatchMatchOptions*)> set;
  };
  const std::vector<Variant> variants = {
      {"baseline", [](PatchMatchOptions*) {}},
      {"deformed, 3 scales, C_pc",
       [](PatchMatchOptions* o) {
         o->cost_patch = "deformed";
         o->propagation = "deformed";
         o->cost_scales = 3;
         o->prop_scales = 3;
         o->weight_pc = 0.2f;
       }},
      {"EM on, 2 cost scales",
       [](PatchMatchOptions* o) {
         o->em = "on";
         o->cost_scales = 2;
       }},
      {"planar prior", [](PatchMatchOptions* o) { o->planar_prior = true; }},
  };
  for (const Variant& variant : variants) {
    SCOPED_TRACE(variant.name);
    PatchMatchOptions options;
    options.num_iterations = 1;
    options.num_geom_passes = 1;
    options.num_geom_iterations = 1;
    variant.set(&options);
    WorkspaceOptions workspace_options;
    workspace_options.output_path = dir + "/out_" + std::to_string(&variant - variants.data());
    const Workspace ws = LoadWorkspace(root, workspace_options);
    DepthStageOptions stage = test::QuietDepthStage(devices[0].Id());
    stage.segmentation.method = "sam";  // the scene's masks
    const DepthStageMemory estimate = EstimateDepthStageMemory(ws, options, stage);
    EXPECT_EQ(estimate.passes, 3 * (1 + options.num_geom_passes));
    const DepthStageReport report = RunDepthStage(ws, options, stage);
    ASSERT_GT(report.peak_device_bytes, 0u);
    EXPECT_EQ(report.memory.device_bytes, estimate.device_bytes);
    EXPECT_GE(estimate.device_bytes, report.peak_device_bytes);
    const double ratio = static_cast<double>(estimate.device_bytes) / report.peak_device_bytes;
    EXPECT_LE(ratio, 1.05) << "an estimate far above the allocations would refuse runs that fit";
    std::printf("memory estimate %-34s estimated %9llu bytes, allocated (peak) %9llu, ratio %.4f\n",
                variant.name, static_cast<unsigned long long>(estimate.device_bytes),
                static_cast<unsigned long long>(report.peak_device_bytes), ratio);
    // Resumed: nothing left to do, nothing to estimate.
    EXPECT_EQ(EstimateDepthStageMemory(ws, options, stage).passes, 0);
  }
}

// The checks against a device's global memory and its largest single allocation, on a made-up
// device (no OpenCL needed).
TEST(MemoryEstimate, CheckNamesTheKnobsAndWhatFits) {
  const std::string dir = test::TempDir();
  const std::string root = test::WriteTinySyntheticScene(dir, "scene", 3, 96, 72);
  WorkspaceOptions wo;
  wo.output_path = dir + "/out";
  const Workspace ws = LoadWorkspace(root, wo);
  PatchMatchOptions options;
  DepthStageOptions stage;
  const DepthStageMemory memory = EstimateDepthStageMemory(ws, options, stage);
  EXPECT_EQ(memory.passes, 3 * 3);
  EXPECT_EQ(memory.pass, 1) << "a geometric pass uploads more than the photometric one";
  DeviceInfo device;
  device.name = "Made-up Device";
  device.global_memory = memory.device_bytes;
  device.max_allocation = memory.largest_buffer;
  EXPECT_NO_THROW(CheckDepthStageMemory(memory, ws, options, stage, device)) << "exactly fits";
  const auto message = [&] {
    try {
      CheckDepthStageMemory(memory, ws, options, stage, device);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  device.global_memory = memory.device_bytes - 1;
  std::string m = message();
  EXPECT_NE(m.find("but Made-up Device has "), std::string::npos) << m;
  EXPECT_NE(m.find("(its global memory)"), std::string::npos) << m;
  // One byte short: a slightly smaller image fits (95 would; the advice rounds sizes up by a
  // pixel, so it may say 94).
  std::smatch size;
  ASSERT_TRUE(std::regex_search(m, size, std::regex("--max_image_size ([0-9]+) fits"))) << m;
  EXPECT_GE(std::stoi(size[1].str()), 93) << m;
  EXPECT_LE(std::stoi(size[1].str()), 95) << m;
  EXPECT_NE(m.find("--max_src_images 1 fits"), std::string::npos) << m;
  device.global_memory = memory.device_bytes;
  device.max_allocation = memory.largest_buffer - 1;
  m = message();
  EXPECT_NE(m.find("allows at most"), std::string::npos) << m;
  EXPECT_NE(m.find("CL_DEVICE_MAX_MEM_ALLOC_SIZE"), std::string::npos) << m;
  EXPECT_NE(m.find("--max_image_size"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  // --max_device_memory below the device's memory wins.
  device.max_allocation = memory.largest_buffer;
  stage.max_device_memory = "1K";
  m = message();
  EXPECT_NE(m.find("--max_device_memory 1K allows 0.0 MiB"), std::string::npos) << m;
  EXPECT_NE(m.find("no --max_image_size alone fits"), std::string::npos) << m;
  EXPECT_NE(m.find("no --max_src_images alone fits"), std::string::npos) << m;
}

TEST(MemoryEstimate, FusionHostBytesBoundTheCloud) {
  // 2 views of 10x10 with min_consistent 1: at most 100 points of <= 200 bytes, plus maps.
  Workspace ws;
  for (int i = 0; i < 2; ++i) {
    View v;
    v.camera.width = 10;
    v.camera.height = 10;
    ws.model.views.push_back(v);
  }
  FusionOptions options;
  options.min_consistent = 1;
  const uint64_t bytes = EstimateFusionHostBytes(ws, options);
  EXPECT_GE(bytes, 200u * 20 + 100u * 100);
  EXPECT_LE(bytes, 200u * 20 + 4u * 100 * 23 + 100u * 250);
}

// A limit below the estimate stops `sdmvs depth` before any allocation; both suggested values
// then really run under that limit.
TEST(MemoryEstimate, SmallLimitFailsEarlyWithAdviceThatWorks) {
  const std::vector<DeviceInfo> devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty() || !fs::exists(test::BinaryPath("sdmvs")), "no device or binary");
  const std::string dir = test::TempDir();
  const std::string root = test::WriteTinySyntheticScene(dir, "scene", 3, 96, 72);
  PatchMatchOptions options;
  options.num_geom_passes = 0;
  DepthStageOptions stage;
  WorkspaceOptions wo;
  wo.output_path = dir + "/probe";
  const uint64_t two_sources = EstimateDepthStageMemory(LoadWorkspace(root, wo), options, stage).device_bytes;
  wo.max_src_images = 1;
  const uint64_t one_source = EstimateDepthStageMemory(LoadWorkspace(root, wo), options, stage).device_bytes;
  ASSERT_LT(one_source, two_sources);
  const std::string limit = std::to_string((one_source + two_sources) / 2);

  const std::vector<std::string> base = {test::BinaryPath("sdmvs"), "depth", root, "--max_device_memory", limit,
                                         "--PatchMatch.num_iterations", "1", "--PatchMatch.num_geom_passes", "0"};
  test::ChildOptions in_dir;
  in_dir.cwd = dir;
  auto run = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> argv = base;
    argv.push_back("--output_path");
    argv.push_back(out);
    argv.insert(argv.end(), extra.begin(), extra.end());
    return test::RunChild(argv, in_dir, dir + "/" + out);
  };
  const test::ChildResult refused = run("refused", {});
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_NE(refused.err.find("--max_device_memory " + limit + " allows"), std::string::npos) << refused.err;
  EXPECT_NE(refused.out.find("memory: device up to "), std::string::npos) << "banner: " << refused.out;
  EXPECT_TRUE(test::FilesUnder(dir + "/refused").empty()) << "refused before writing anything";
  std::smatch size, sources;
  ASSERT_TRUE(std::regex_search(refused.err, size, std::regex("--max_image_size ([0-9]+) fits"))) << refused.err;
  ASSERT_TRUE(std::regex_search(refused.err, sources, std::regex("--max_src_images ([0-9]+) fits"))) << refused.err;
  EXPECT_EQ(sources[1].str(), "1");
  EXPECT_LT(std::stoi(size[1].str()), 96);

  const test::ChildResult smaller = run("smaller", {"--max_image_size", size[1].str()});
  EXPECT_EQ(smaller.exit_code, 0) << smaller.err;
  const test::ChildResult fewer = run("fewer", {"--max_src_images", sources[1].str()});
  EXPECT_EQ(fewer.exit_code, 0) << fewer.err;
  // The advice is close to the largest size that fits: it errs by a pixel or two per side (the
  // estimate rounds sizes up), so 8 pixels more must not fit.
  const int more = std::stoi(size[1].str()) + 8;
  if (more < 96) {
    const test::ChildResult larger = run("larger", {"--max_image_size", std::to_string(more)});
    EXPECT_EQ(larger.exit_code, 1) << "the advice is far below the largest fitting size: " << larger.err;
  }
}

// An EM pass keeps every source's C_ms of its init hypotheses so they are scored once
// (PatchMatchBuffers::source_costs). Where that buffer would take a pass over the device's
// budget, the pass scores them three times instead (PatchMatchPassShape::FitToBudget): with
// --max_device_memory between the two, the run must go on, allocate no more than the smaller
// estimate, and write the maps of the unlimited run bit for bit.
TEST(MemoryEstimate, EmPassWithoutRoomForSourceCostsScoresAgainWithTheSameMaps) {
  const std::vector<DeviceInfo> devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  const std::string root = test::WriteTinySyntheticScene(dir, "scene", 3, 160, 120);
  PatchMatchOptions options;
  options.num_iterations = 1;
  options.num_geom_passes = 1;
  options.num_geom_iterations = 1;
  options.em = "on";
  options.weight_pc = 0.2f;
  options.cost_scales = 2;
  const auto bytes_of = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  for (const DeviceInfo& device : devices) {
    SCOPED_TRACE(device.Id());
    DepthStageOptions stage = test::QuietDepthStage(device.Id());
    WorkspaceOptions wo;
    wo.output_path = dir + "/kept_" + device.Id();
    const Workspace kept_ws = LoadWorkspace(root, wo);
    wo.output_path = dir + "/rescored_" + device.Id();
    const Workspace rescored_ws = LoadWorkspace(root, wo);
    const DepthStageMemory kept_estimate = EstimateDepthStageMemory(kept_ws, options, stage);
    ASSERT_EQ(kept_estimate.pass, 1) << "the geometric (M-step) pass is the largest";
    DeviceMemoryBudget tight;
    tight.total = kept_estimate.device_bytes - 1;
    const DepthStageMemory tight_estimate = EstimateDepthStageMemory(rescored_ws, options, stage, tight);
    const uint64_t n = 160 * 120, sources = 2;
    EXPECT_EQ(tight_estimate.device_bytes, kept_estimate.device_bytes - sources * n * sizeof(float));

    const DepthStageReport kept = RunDepthStage(kept_ws, options, stage);
    stage.max_device_memory = std::to_string(tight_estimate.device_bytes);
    const DepthStageReport rescored = RunDepthStage(rescored_ws, options, stage);
    EXPECT_EQ(rescored.memory.device_bytes, tight_estimate.device_bytes);
    EXPECT_LE(rescored.peak_device_bytes, tight_estimate.device_bytes);
    EXPECT_LT(rescored.peak_device_bytes, kept.peak_device_bytes);
    // Two more NCC scorings of the init hypotheses in each geometric pass, nothing else.
    EXPECT_GT(rescored.evaluations, kept.evaluations);
    // The M-step must move the weights (it needs >= 30 reliable pixels, hence 160 x 120), or
    // a pass that skipped the second scoring would pass too.
    int moved = 0;
    ASSERT_EQ(rescored.weights.size(), kept.weights.size());
    for (size_t i = 0; i < kept.weights.size(); ++i) {
      moved += kept.weights[i].pass == 1 && kept.weights[i].w_rp != options.weight_rp;
      EXPECT_EQ(rescored.weights[i].w_rp, kept.weights[i].w_rp);
      EXPECT_EQ(rescored.weights[i].w_pc, kept.weights[i].w_pc);
    }
    EXPECT_GT(moved, 0);
    for (int view = 0; view < 3; ++view) {
      for (const std::string kind : {"photometric", "geometric"}) {
        EXPECT_EQ(bytes_of(rescored_ws.DepthMapPath(view, kind)), bytes_of(kept_ws.DepthMapPath(view, kind)))
            << "view " << view << " " << kind;
        EXPECT_EQ(bytes_of(rescored_ws.NormalMapPath(view, kind)), bytes_of(kept_ws.NormalMapPath(view, kind)));
        EXPECT_EQ(bytes_of(rescored_ws.CostMapPath(view, kind)), bytes_of(kept_ws.CostMapPath(view, kind)));
      }
      EXPECT_FALSE(bytes_of(kept_ws.DepthMapPath(view, "geometric")).empty());
    }
  }
}

}  // namespace
}  // namespace sdmvs
