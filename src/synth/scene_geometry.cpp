#include "synth/scene_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sdmvs/core/error.h"

namespace sdmvs::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool IntersectRectangle(const Primitive& p, const Ray& ray, double t_min, double* t) {
  const Eigen::Vector3d n = p.Normal();
  const double denom = n.dot(ray.direction);
  if (denom == 0) return false;
  const double s = n.dot(p.corner - ray.origin) / denom;
  if (!(s > t_min)) return false;
  const Eigen::Vector3d local = ray.origin + s * ray.direction - p.corner;
  const double a = local.dot(p.axis_u), b = local.dot(p.axis_v);
  if (a < 0 || a > p.size_u || b < 0 || b > p.size_v) return false;
  *t = s;
  return true;
}

bool IntersectSphere(const Primitive& p, const Ray& ray, double t_min, double* t) {
  // |o + t d - c|^2 = r^2 with the numerically stable root pair.
  const Eigen::Vector3d oc = ray.origin - p.centre;
  const double a = ray.direction.squaredNorm();
  const double half_b = oc.dot(ray.direction);
  const double c = oc.squaredNorm() - p.radius * p.radius;
  const double disc = half_b * half_b - a * c;
  if (disc < 0) return false;
  const double q = -half_b - std::copysign(std::sqrt(disc), half_b);
  double t0 = q / a, t1 = (q != 0) ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  if (t0 > t_min) {
    *t = t0;
    return true;
  }
  if (t1 > t_min) {
    *t = t1;
    return true;
  }
  return false;
}

Eigen::Vector3d Rgb(double r, double g, double b) { return Eigen::Vector3d(r, g, b); }

Material Textured(const Eigen::Vector3d& base, const Eigen::Vector3d& detail,
                  const Eigen::Vector3d& blob, double cell_size, uint64_t seed, uint64_t id) {
  Material m;
  m.textured = true;
  m.base = base;
  m.detail = detail;
  m.blob = blob;
  m.cell_size = cell_size;
  m.seed = MixBits(seed * 0x100000001b3ULL + id);
  return m;
}

Material Constant(const Eigen::Vector3d& albedo) {
  Material m;
  m.textured = false;
  m.base = albedo;
  return m;
}

// Floor, ceiling and four walls of the closed room, in this label order; open to the sky: no
// ceiling and walls kSkyWallHeight high.
void AddRoom(SceneGeometry* g, int floor, int ceiling, int back, int left, int right, int front,
             bool open_sky) {
  using R = RoomBounds;
  const double sx = R::kMaxX - R::kMinX, sy = R::kMaxY - R::kMinY;
  const double sz = open_sky ? R::kSkyWallHeight : R::kMaxZ - R::kMinZ;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  // Axis pairs are ordered so that axis_u x axis_v points into the room.
  g->AddRectangle("floor", {R::kMinX, R::kMinY, R::kMinZ}, X, Y, sx, sy, floor);
  if (!open_sky) g->AddRectangle("ceiling", {R::kMinX, R::kMinY, R::kMaxZ}, Y, X, sy, sx, ceiling);
  g->AddRectangle("wall.back", {R::kMinX, R::kMinY, R::kMinZ}, Z, X, sz, sx, back);
  g->AddRectangle("wall.left", {R::kMinX, R::kMinY, R::kMinZ}, Y, Z, sy, sz, left);
  g->AddRectangle("wall.right", {R::kMaxX, R::kMinY, R::kMinZ}, Z, Y, sz, sy, right);
  g->AddRectangle("wall.front", {R::kMinX, R::kMaxY, R::kMinZ}, X, Z, sx, sz, front);
}

SceneGeometry TexturedScene(uint64_t seed, bool open_sky) {
  SceneGeometry g;
  Material floor = Textured(Rgb(0.55, 0.42, 0.30), Rgb(0.85, 0.72, 0.55), Rgb(0.20, 0.14, 0.10),
                            0.25, seed, 1);
  Material back = Textured(Rgb(0.35, 0.45, 0.60), Rgb(0.80, 0.85, 0.90), Rgb(0.95, 0.80, 0.30),
                           0.30, seed, 2);
  // A large untextured rectangle on the back wall, left of the objects and above them.
  back.patches.push_back({Eigen::Vector3d(-3.0, -1.7, 1.0), Eigen::Vector3d(-0.9, -1.5, 2.6),
                          Rgb(0.78, 0.76, 0.72)});
  const Material side = Textured(Rgb(0.45, 0.55, 0.40), Rgb(0.85, 0.90, 0.75),
                                 Rgb(0.25, 0.30, 0.60), 0.30, seed, 3);
  Material box = Textured(Rgb(0.75, 0.25, 0.20), Rgb(0.95, 0.80, 0.60), Rgb(0.15, 0.15, 0.35),
                          0.15, seed, 4);
  // The box top is the second untextured region (a whole face of constant colour).
  box.patches.push_back({Eigen::Vector3d(-5, -5, 0.70 - 1e-6), Eigen::Vector3d(5, 5, 0.70 + 1e-6),
                         Rgb(0.90, 0.55, 0.45)});
  const Material sphere = Textured(Rgb(0.20, 0.50, 0.55), Rgb(0.85, 0.95, 0.90),
                                   Rgb(0.90, 0.35, 0.60), 0.12, seed, 5);
  const Material ceiling = Constant(Rgb(0.85, 0.85, 0.85));
  const int m_floor = g.AddMaterial(floor), m_back = g.AddMaterial(back),
            m_side = g.AddMaterial(side), m_box = g.AddMaterial(box),
            m_sphere = g.AddMaterial(sphere), m_ceiling = g.AddMaterial(ceiling);
  AddRoom(&g, m_floor, m_ceiling, m_back, m_side, m_side, m_side, open_sky);
  g.AddBox("box", {-0.55, -0.15, 0.0}, {0.40, 0.40, 0.35}, 30.0, m_box);
  g.AddSphere("sphere", {0.60, 0.25, 0.42}, 0.42, m_sphere);
  return g;
}

SceneGeometry TexturelessScene(uint64_t seed, bool open_sky) {
  SceneGeometry g;
  // Untextured room; the objects in front of it share its colours but stand at other depths.
  const Eigen::Vector3d wall_colour = Rgb(0.70, 0.70, 0.68);
  const Eigen::Vector3d floor_colour = Rgb(0.55, 0.50, 0.45);
  const int m_floor = g.AddMaterial(Constant(floor_colour));
  const int m_wall = g.AddMaterial(Constant(wall_colour));
  const int m_ceiling = g.AddMaterial(Constant(Rgb(0.85, 0.85, 0.85)));
  const int m_box = g.AddMaterial(Textured(Rgb(0.75, 0.25, 0.20), Rgb(0.95, 0.80, 0.60),
                                           Rgb(0.15, 0.15, 0.35), 0.15, seed, 4));
  const int m_sphere = g.AddMaterial(Constant(wall_colour));
  const int m_block = g.AddMaterial(Constant(floor_colour));
  AddRoom(&g, m_floor, m_ceiling, m_wall, m_wall, m_wall, m_wall, open_sky);
  g.AddBox("box", {-0.55, -0.15, 0.0}, {0.40, 0.40, 0.35}, 30.0, m_box);
  g.AddSphere("sphere", {0.60, 0.25, 0.42}, 0.42, m_sphere);
  g.AddBox("block", {0.05, 0.95, 0.0}, {0.22, 0.22, 0.15}, -15.0, m_block);
  return g;
}

}  // namespace

double Primitive::Area() const {
  return shape == Shape::kRectangle ? size_u * size_v : 4 * kPi * radius * radius;
}

uint16_t SceneGeometry::NewLabel(const std::string& name) {
  if (label_names.empty()) label_names.push_back("none");
  label_names.push_back(name);
  return static_cast<uint16_t>(label_names.size() - 1);
}

int SceneGeometry::AddMaterial(const Material& material) {
  materials.push_back(material);
  return static_cast<int>(materials.size()) - 1;
}

void SceneGeometry::AddRectangle(const std::string& name, const Eigen::Vector3d& corner,
                                 const Eigen::Vector3d& axis_u, const Eigen::Vector3d& axis_v,
                                 double size_u, double size_v, int material) {
  Primitive p;
  p.shape = Primitive::Shape::kRectangle;
  p.corner = corner;
  p.axis_u = axis_u.normalized();
  p.axis_v = axis_v.normalized();
  p.size_u = size_u;
  p.size_v = size_v;
  p.material = material;
  p.label = NewLabel(name);
  primitives.push_back(p);
  cumulative_area_.push_back(TotalArea() + p.Area());
}

void SceneGeometry::AddBox(const std::string& name, const Eigen::Vector3d& centre,
                           const Eigen::Vector3d& half_size, double yaw_degrees, int material) {
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(yaw_degrees * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d ex = rot.col(0), ey = rot.col(1), ez = rot.col(2);
  const Eigen::Vector3d c(centre.x(), centre.y(), centre.z() + half_size.z());
  const double hx = half_size.x(), hy = half_size.y(), hz = half_size.z();
  // Per face: corner, axis_u, axis_v with axis_u x axis_v = outward normal.
  AddRectangle(name + ".+x", c + hx * ex - hy * ey - hz * ez, ey, ez, 2 * hy, 2 * hz, material);
  AddRectangle(name + ".-x", c - hx * ex - hy * ey - hz * ez, ez, ey, 2 * hz, 2 * hy, material);
  AddRectangle(name + ".+y", c - hx * ex + hy * ey - hz * ez, ez, ex, 2 * hz, 2 * hx, material);
  AddRectangle(name + ".-y", c - hx * ex - hy * ey - hz * ez, ex, ez, 2 * hx, 2 * hz, material);
  AddRectangle(name + ".+z", c - hx * ex - hy * ey + hz * ez, ex, ey, 2 * hx, 2 * hy, material);
  AddRectangle(name + ".-z", c - hx * ex - hy * ey - hz * ez, ey, ex, 2 * hy, 2 * hx, material);
}

void SceneGeometry::AddSphere(const std::string& name, const Eigen::Vector3d& centre,
                              double radius, int material) {
  Primitive p;
  p.shape = Primitive::Shape::kSphere;
  p.centre = centre;
  p.radius = radius;
  p.material = material;
  p.label = NewLabel(name);
  primitives.push_back(p);
  cumulative_area_.push_back(TotalArea() + p.Area());
}

double SceneGeometry::TotalArea() const {
  return cumulative_area_.empty() ? 0.0 : cumulative_area_.back();
}

bool SceneGeometry::Intersect(const Ray& ray, Hit* hit, double t_min) const {
  double best = std::numeric_limits<double>::infinity();
  int best_index = -1;
  for (size_t i = 0; i < primitives.size(); ++i) {
    const Primitive& p = primitives[i];
    double t;
    const bool found = p.shape == Primitive::Shape::kRectangle
                           ? IntersectRectangle(p, ray, t_min, &t)
                           : IntersectSphere(p, ray, t_min, &t);
    if (found && t < best) {
      best = t;
      best_index = static_cast<int>(i);
    }
  }
  if (best_index < 0) return false;
  const Primitive& p = primitives[best_index];
  hit->t = best;
  hit->primitive = best_index;
  hit->position = ray.origin + best * ray.direction;
  hit->normal = p.shape == Primitive::Shape::kRectangle
                    ? p.Normal()
                    : Eigen::Vector3d((hit->position - p.centre) / p.radius);
  return true;
}

SurfaceSample SceneGeometry::SampleSurface(SplitMix64& rng) const {
  Require(!primitives.empty(), "synthetic scene has no surfaces to sample");
  const double a = rng.Uniform() * TotalArea();
  const size_t i = std::min<size_t>(
      std::upper_bound(cumulative_area_.begin(), cumulative_area_.end(), a) -
          cumulative_area_.begin(),
      primitives.size() - 1);
  const Primitive& p = primitives[i];
  SurfaceSample s;
  s.primitive = static_cast<int>(i);
  if (p.shape == Primitive::Shape::kRectangle) {
    s.position = p.corner + rng.Uniform() * p.size_u * p.axis_u + rng.Uniform() * p.size_v * p.axis_v;
    s.normal = p.Normal();
  } else {
    // Archimedes: z uniform in [-1, 1] and azimuth uniform give area-uniform points.
    const double z = rng.Uniform(-1.0, 1.0), phi = rng.Uniform(0.0, 2 * kPi);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    s.normal = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
    s.position = p.centre + p.radius * s.normal;
  }
  return s;
}

SceneGeometry BuildSceneGeometry(const std::string& scene, uint64_t seed, double weak_texture,
                                 const std::string& backdrop) {
  if (backdrop != "room" && backdrop != "sky") {
    throw Error("unknown synthetic backdrop '" + backdrop + "' (allowed: room, sky)");
  }
  const bool open_sky = backdrop == "sky";
  SceneGeometry g;
  if (scene == "textured") {
    g = TexturedScene(seed, open_sky);
  } else if (scene == "textureless") {
    g = TexturelessScene(seed, open_sky);
  } else {
    throw Error("unknown synthetic scene '" + scene + "' (allowed: textured, textureless)");
  }
  g.open_sky = open_sky;
  for (Material& m : g.materials) {
    if (!m.textured) m.weak_texture = weak_texture;
  }
  return g;
}

}  // namespace sdmvs::synth
