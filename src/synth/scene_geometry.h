// Geometry of the synthetic scenes: rectangles (room planes, box faces) and spheres with an
// instance label and a material each, exact ray casting against them, and uniform area
// sampling of their surfaces. Everything is in double precision so GT depth is exact to
// float rounding.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "synth/procedural_texture.h"
#include "synth/random.h"

namespace sdmvs::synth {

// The closed room every scene stands in (scene units); see synthetic_scene.h.
struct RoomBounds {
  static constexpr double kMinX = -4.0, kMaxX = 4.0;
  static constexpr double kMinY = -1.6, kMaxY = 4.6;
  static constexpr double kMinZ = 0.0, kMaxZ = 3.2;
  // backdrop = sky: the walls' height (below the cameras, so that every view sees sky above
  // the back wall's top edge).
  static constexpr double kSkyWallHeight = 1.2;
};

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // need not be unit length
};

struct Primitive {
  enum class Shape { kRectangle, kSphere };
  Shape shape = Shape::kRectangle;
  // Rectangle: corner + s * axis_u + r * axis_v, s in [0, size_u], r in [0, size_v];
  // outward normal = axis_u x axis_v (axes unit and orthogonal).
  Eigen::Vector3d corner = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_v = Eigen::Vector3d::UnitY();
  double size_u = 1, size_v = 1;  // scene units
  // Sphere.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 1;  // scene units
  uint16_t label = 0;   // instance id, >= 1
  int material = 0;     // index into SceneGeometry::materials

  Eigen::Vector3d Normal() const { return axis_u.cross(axis_v); }  // rectangles only
  double Area() const;
};

struct Hit {
  double t = 0;                 // ray parameter: position = origin + t * direction
  int primitive = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, outward (not flipped to the ray)
};

struct SurfaceSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, outward
  int primitive = -1;
};

class SceneGeometry {
 public:
  std::vector<Primitive> primitives;
  std::vector<Material> materials;
  std::vector<std::string> label_names;  // index = label id; [0] = "none"
  bool open_sky = false;  // rays that miss every surface see the sky (SkyColour)

  // Adds one rectangle with a new label.
  void AddRectangle(const std::string& name, const Eigen::Vector3d& corner,
                    const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
                    double size_u, double size_v, int material);
  // Adds the six faces of a box standing on z = min_z, rotated by yaw_degrees about z, each
  // face with its own label "<name>.+x", "<name>.-x", ... (axes of the box frame).
  void AddBox(const std::string& name, const Eigen::Vector3d& centre,
              const Eigen::Vector3d& half_size, double yaw_degrees, int material);
  void AddSphere(const std::string& name, const Eigen::Vector3d& centre, double radius,
                 int material);
  int AddMaterial(const Material& material);

  // Nearest hit with t > t_min; false when the ray misses everything.
  bool Intersect(const Ray& ray, Hit* hit, double t_min = 1e-9) const;
  // A point uniformly distributed over the total surface area.
  SurfaceSample SampleSurface(SplitMix64& rng) const;
  double TotalArea() const;

 private:
  uint16_t NewLabel(const std::string& name);
  std::vector<double> cumulative_area_;
};

// The named scene ("textured" | "textureless") with textures derived from seed.
// weak_texture: see Material::weak_texture; applied to every untextured material.
// backdrop "sky": no ceiling, walls kSkyWallHeight high, open_sky set.
SceneGeometry BuildSceneGeometry(const std::string& scene, uint64_t seed, double weak_texture = 0,
                                 const std::string& backdrop = "room");

}  // namespace sdmvs::synth
