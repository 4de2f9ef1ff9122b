// The reader behind each fuzz target (shared by fuzz/fuzz_target.cpp and
// tests/fuzzregress/): a function per target that feeds one input's bytes to a reader. A reader
// may throw sdmvs::Error on bad input and nothing else; anything else that escapes (another
// exception, a sanitizer report, a crash, a hang) is a bug in the reader.
#pragma once
#include <sstream>
#include <string>
#include <vector>

#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/mvsnet.h"
#include "sdmvs/io/ply.h"

namespace sdmvs::fuzz {

struct FuzzTarget {
  const char* name;  // fuzz_<name> executable, fuzz/seeds/<name>/, tests/fuzz_corpus/<name>/
  void (*read)(const std::string& bytes);
};

// A COLMAP file is fuzzed alone, with fixed valid text companions for the other two files, so
// that the fuzzed file's cross references (image -> camera, point -> image) can resolve.
// Cameras 1..3 and images 1..3 (on cameras 1..3); the seeds refer to these ids.
inline ColmapFileBytes CompanionCameras() {
  return {"cameras.txt",
          "# fixed companion\n1 PINHOLE 64 48 60 61 32 24\n2 PINHOLE 64 48 60 61 32 24\n"
          "3 SIMPLE_PINHOLE 64 48 60 32 24\n"};
}
inline ColmapFileBytes CompanionImages() {
  return {"images.txt",
          "1 1 0 0 0 0 0 0 1 a.png\n\n2 0 1 0 0 1 0 0 2 b.png\n\n3 0 0 1 0 0 1 0 3 c.png\n\n"};
}
inline ColmapFileBytes EmptyPoints() { return {"points3D.txt", ""}; }
inline ColmapFileBytes EmptyImages() { return {"images.txt", ""}; }

inline void ReadColmapCameras(const std::string& bytes, const char* name) {
  ReadColmapModel(ColmapModelBytes{{name, bytes}, EmptyImages(), EmptyPoints()}, "images");
}
inline void ReadColmapImages(const std::string& bytes, const char* name) {
  ReadColmapModel(ColmapModelBytes{CompanionCameras(), {name, bytes}, EmptyPoints()}, "images");
}
inline void ReadColmapPoints(const std::string& bytes, const char* name) {
  ReadColmapModel(ColmapModelBytes{CompanionCameras(), CompanionImages(), {name, bytes}}, "images");
}

// Views 0, 1, 2 and 5 exist for the pair reader (a gap, so ids and indices differ).
inline std::vector<int64_t> PairViewIds() { return {0, 1, 2, 5}; }

inline const std::vector<FuzzTarget>& Targets() {
  static const std::vector<FuzzTarget> targets = {
      {"colmap_cameras_txt", [](const std::string& b) { ReadColmapCameras(b, "cameras.txt"); }},
      {"colmap_images_txt", [](const std::string& b) { ReadColmapImages(b, "images.txt"); }},
      {"colmap_points3d_txt", [](const std::string& b) { ReadColmapPoints(b, "points3D.txt"); }},
      {"colmap_cameras_bin", [](const std::string& b) { ReadColmapCameras(b, "cameras.bin"); }},
      {"colmap_images_bin", [](const std::string& b) { ReadColmapImages(b, "images.bin"); }},
      {"colmap_points3d_bin", [](const std::string& b) { ReadColmapPoints(b, "points3D.bin"); }},
      {"mvsnet_cam",
       [](const std::string& b) {
         std::istringstream in(b);
         ReadMvsnetCam(in, "00000000_cam.txt");
       }},
      {"mvsnet_pair",
       [](const std::string& b) {
         std::istringstream in(b);
         ReadMvsnetPairs(in, "pair.txt", PairViewIds());
       }},
      {"dense_map",
       [](const std::string& b) {
         std::istringstream in(b);
         ReadDenseMap(in, "map.bin");
       }},
      {"ply", [](const std::string& b) { ReadPlyFromBytes(b, "cloud.ply"); }},
  };
  return targets;
}

// The target called `name`, or nullptr.
inline const FuzzTarget* FindTarget(const std::string& name) {
  for (const FuzzTarget& t : Targets()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace sdmvs::fuzz
