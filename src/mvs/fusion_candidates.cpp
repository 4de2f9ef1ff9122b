// Two-phase fusion (see fusion_candidates.h); the rule itself is fusion_rule.h, shared with
// FuseDepthMaps.
#include "sdmvs/mvs/fusion_candidates.h"

#include <cstring>
#include <fstream>
#include <istream>
#include <ostream>

#include "mvs/fusion_rule.h"
#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"

namespace sdmvs {
namespace {

constexpr char kMagic[8] = {'S', 'D', 'F', 'C', 'A', 'N', 'D', '1'};

template <typename T>
void Put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void PutVector(std::ostream& out, const Eigen::Vector3d& v) {
  out.write(reinterpret_cast<const char*>(v.data()), 3 * sizeof(double));
}

class Reader {
 public:
  Reader(std::istream& in, const std::string& path) : in_(in), path_(path) {}
  template <typename T>
  T Get() {
    T value;
    Read(&value, sizeof(T));
    return value;
  }
  Eigen::Vector3d GetVector() {
    Eigen::Vector3d v;
    Read(v.data(), 3 * sizeof(double));
    return v;
  }
  void Read(void* data, size_t bytes) {
    in_.read(static_cast<char*>(data), static_cast<std::streamsize>(bytes));
    if (!in_) {
      throw Error("fusion candidates '" + path_ + "': truncated at byte " +
                  std::to_string(offset_));
    }
    offset_ += bytes;
  }
  size_t offset() const { return offset_; }

 private:
  std::istream& in_;
  const std::string& path_;
  size_t offset_ = 0;
};

}  // namespace

FusionCandidates FindFusionCandidates(const std::vector<const FusionView*>& views,
                                      const std::vector<Problem>& problems,
                                      const FusionOptions& options, int ref) {
  using namespace fusion_rule;
  options.Check();
  Require(ref >= 0 && static_cast<size_t>(ref) < views.size() && views[ref] != nullptr,
          "fusion: reference view " + std::to_string(ref) + " is not loaded");
  Require(problems.size() == views.size(), "fusion: " + std::to_string(problems.size()) +
                                               " problems for " + std::to_string(views.size()) +
                                               " views");
  FusionCandidates out;
  out.ref = static_cast<uint32_t>(ref);
  const FusionView& rv = *views[ref];
  if (rv.depth.Empty()) return out;
  out.width = rv.depth.width;
  out.height = rv.depth.height;

  struct SourceView {
    uint32_t index;
    const FusionView* view;
    ProjectionCache camera;
  };
  std::vector<SourceView> sources;
  for (int s : problems[ref].srcs) {
    Require(s >= 0 && static_cast<size_t>(s) < views.size(),
            "fusion: view " + std::to_string(ref) + " names source " + std::to_string(s) +
                ", but there are " + std::to_string(views.size()) + " views");
    if (s == ref) continue;
    Require(views[s] != nullptr, "fusion: source view " + std::to_string(s) + " of view " +
                                     std::to_string(ref) + " is not loaded");
    if (views[s]->depth.Empty()) continue;
    sources.push_back({static_cast<uint32_t>(s), views[s],
                       ProjectionCache(views[s]->camera, views[s]->depth.width,
                                       views[s]->depth.height)});
  }
  const ProjectionCache rc(rv.camera, rv.depth.width, rv.depth.height);
  const Thresholds limits(options);

  std::vector<FusionCandidates::Source> agreeing;
  for (int y = 0; y < rv.depth.height; ++y) {
    for (int x = 0; x < rv.depth.width; ++x) {
      RefPixel rp;
      if (!MakeRefPixel(rv, rc, x, y, &rp)) continue;
      agreeing.clear();
      for (const SourceView& s : sources) {
        size_t src_pixel = 0;
        if (!ProjectToSource(s.camera, rp.X, &src_pixel)) continue;
        FusionCandidates::Source match;
        if (!SourceAgrees(rp, rc, *s.view, s.camera, src_pixel, limits, &match.point,
                          &match.normal)) {
          continue;
        }
        match.view = s.index;
        match.pixel = static_cast<uint32_t>(src_pixel);
        if (!s.view->rgb.empty()) {
          std::memcpy(match.rgb.data(), &s.view->rgb[3 * src_pixel], 3);
          match.has_rgb = true;
        }
        agreeing.push_back(match);
      }
      if (static_cast<int>(agreeing.size()) < options.min_consistent) continue;
      FusionCandidates::Pixel pixel;
      const size_t ref_pixel = static_cast<size_t>(y) * rv.depth.width + x;
      pixel.pixel = static_cast<uint32_t>(ref_pixel);
      pixel.depth = rp.depth;
      pixel.point = rp.X;
      pixel.normal = rp.n_w;
      if (!rv.rgb.empty()) {
        std::memcpy(pixel.rgb.data(), &rv.rgb[3 * ref_pixel], 3);
        pixel.has_rgb = true;
      }
      pixel.num_sources = static_cast<uint32_t>(agreeing.size());
      out.pixels.push_back(pixel);
      out.sources.insert(out.sources.end(), agreeing.begin(), agreeing.end());
    }
  }
  return out;
}

void WriteFusionCandidates(const std::string& path, const FusionCandidates& c) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(kMagic, sizeof(kMagic));
    Put(out, c.ref);
    Put(out, static_cast<int32_t>(c.width));
    Put(out, static_cast<int32_t>(c.height));
    Put(out, static_cast<uint64_t>(c.pixels.size()));
    Put(out, static_cast<uint64_t>(c.sources.size()));
    for (const FusionCandidates::Pixel& p : c.pixels) {
      Put(out, p.pixel);
      Put(out, p.depth);
      PutVector(out, p.point);
      PutVector(out, p.normal);
      out.write(reinterpret_cast<const char*>(p.rgb.data()), 3);
      Put(out, static_cast<uint8_t>(p.has_rgb));
      Put(out, p.num_sources);
    }
    for (const FusionCandidates::Source& s : c.sources) {
      Put(out, s.view);
      Put(out, s.pixel);
      PutVector(out, s.point);
      PutVector(out, s.normal);
      out.write(reinterpret_cast<const char*>(s.rgb.data()), 3);
      Put(out, static_cast<uint8_t>(s.has_rgb));
    }
  });
}

FusionCandidates ReadFusionCandidates(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("fusion candidates '" + path + "': cannot open");
  Reader r(in, path);
  char magic[sizeof(kMagic)];
  r.Read(magic, sizeof(magic));
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    throw Error("fusion candidates '" + path + "': not a candidates file (bad magic at byte 0)");
  }
  FusionCandidates c;
  c.ref = r.Get<uint32_t>();
  c.width = r.Get<int32_t>();
  c.height = r.Get<int32_t>();
  const uint64_t num_pixels = r.Get<uint64_t>();
  const uint64_t num_sources = r.Get<uint64_t>();
  const uint64_t map_pixels = static_cast<uint64_t>(std::max(0, c.width)) * std::max(0, c.height);
  if (c.width < 0 || c.height < 0 || num_pixels > map_pixels || num_sources > num_pixels * 64) {
    throw Error("fusion candidates '" + path + "': implausible header (" +
                std::to_string(c.width) + "x" + std::to_string(c.height) + ", " +
                std::to_string(num_pixels) + " pixels, " + std::to_string(num_sources) +
                " sources)");
  }
  c.pixels.resize(num_pixels);
  uint64_t listed = 0;
  for (FusionCandidates::Pixel& p : c.pixels) {
    p.pixel = r.Get<uint32_t>();
    p.depth = r.Get<double>();
    p.point = r.GetVector();
    p.normal = r.GetVector();
    r.Read(p.rgb.data(), 3);
    p.has_rgb = r.Get<uint8_t>() != 0;
    p.num_sources = r.Get<uint32_t>();
    if (p.pixel >= map_pixels) {
      throw Error("fusion candidates '" + path + "': pixel " + std::to_string(p.pixel) +
                  " outside the map at byte " + std::to_string(r.offset()));
    }
    listed += p.num_sources;
  }
  if (listed != num_sources) {
    throw Error("fusion candidates '" + path + "': the pixels list " + std::to_string(listed) +
                " sources, the header " + std::to_string(num_sources));
  }
  c.sources.resize(num_sources);
  for (FusionCandidates::Source& s : c.sources) {
    s.view = r.Get<uint32_t>();
    s.pixel = r.Get<uint32_t>();
    s.point = r.GetVector();
    s.normal = r.GetVector();
    r.Read(s.rgb.data(), 3);
    s.has_rgb = r.Get<uint8_t>() != 0;
  }
  return c;
}

FusionMerger::FusionMerger(const std::vector<size_t>& map_pixels, const FusionOptions& options)
    : min_consistent_(options.min_consistent) {
  options.Check();
  consumed_.resize(map_pixels.size());
  for (size_t i = 0; i < map_pixels.size(); ++i) consumed_[i].assign(map_pixels[i], 0);
}

void FusionMerger::Add(const FusionCandidates& c) {
  using namespace fusion_rule;
  Require(c.ref == static_cast<uint32_t>(next_ref_),
          "fusion merge: candidates of view " + std::to_string(c.ref) + " where view " +
              std::to_string(next_ref_) + " is next");
  ++next_ref_;
  std::vector<uint8_t>& ref_consumed = consumed_[c.ref];
  Require(ref_consumed.size() == static_cast<size_t>(c.width) * c.height,
          "fusion merge: view " + std::to_string(c.ref) + " has " +
              std::to_string(c.width) + "x" + std::to_string(c.height) + " candidates but " +
              std::to_string(ref_consumed.size()) + " map pixels");
  std::vector<Agreement> agreements;
  std::vector<const FusionCandidates::Source*> kept;
  size_t first = 0;
  for (const FusionCandidates::Pixel& p : c.pixels) {
    const size_t end = first + p.num_sources;
    const size_t begin = first;
    first = end;
    if (ref_consumed[p.pixel]) continue;
    kept.clear();
    for (size_t i = begin; i < end; ++i) {
      const FusionCandidates::Source& s = c.sources[i];
      Require(s.view < consumed_.size() && s.pixel < consumed_[s.view].size(),
              "fusion merge: view " + std::to_string(c.ref) + " names pixel " +
                  std::to_string(s.pixel) + " of view " + std::to_string(s.view) +
                  ", which has no such pixel");
      if (!consumed_[s.view][s.pixel]) kept.push_back(&s);
    }
    if (static_cast<int>(kept.size()) < min_consistent_) continue;
    agreements.clear();
    for (const FusionCandidates::Source* s : kept) {
      agreements.push_back({s->view, s->point, s->normal, s->has_rgb ? s->rgb.data() : nullptr});
      consumed_[s->view][s->pixel] = 1;
    }
    ref_consumed[p.pixel] = 1;
    RefPixel rp;
    rp.depth = p.depth;
    rp.X = p.point;
    rp.n_w = p.normal;
    AppendFusedPoint(rp, c.ref, p.has_rgb ? p.rgb.data() : nullptr, agreements, &cloud_);
  }
}

PointCloud FusionMerger::Take() { return std::move(cloud_); }

}  // namespace sdmvs
