// Two-phase fusion (see fusion_candidates.h); the rule itself is fusion_rule.h, shared with
// FuseDepthMaps.
#include "sdmvs/mvs/fusion/fusion_candidates.h"

#include <cstring>
#include <memory>
#include <ostream>

#include "mvs/fusion/fusion_rule.h"
#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"

namespace sdmvs {
namespace {

constexpr char kMagic[8] = {'S', 'D', 'F', 'C', 'A', 'N', 'D', '1'};
// Bytes per entry on disk: pixel (u32 pixel, f32 depth, 3 f32 normal, rgb, has_rgb, u32 count)
// and source (u32 view, u32 pixel, f32 depth, 3 f32 normal, rgb, has_rgb).
constexpr size_t kPixelBytes = 4 + 4 + 12 + 3 + 1 + 4;
constexpr size_t kSourceBytes = 4 + 4 + 4 + 12 + 3 + 1;

void AppendNormal(std::string* out, const std::array<float, 3>& n) {
  for (float value : n) binary::Append(out, value);
}

void AppendColour(std::string* out, const std::array<uint8_t, 3>& rgb, bool has_rgb) {
  for (uint8_t c : rgb) binary::Append(out, c);
  binary::Append(out, static_cast<uint8_t>(has_rgb));
}

std::array<float, 3> ReadNormal(binary::Reader& r, const char* what) {
  std::array<float, 3> n;
  for (float& value : n) value = r.Read<float>(what);
  return n;
}

bool ReadColour(binary::Reader& r, std::array<uint8_t, 3>* rgb) {
  for (uint8_t& c : *rgb) c = r.Read<uint8_t>("colour");
  return r.Read<uint8_t>("colour flag") != 0;
}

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
    sources.push_back(
        {static_cast<uint32_t>(s), views[s],
         ProjectionCache(views[s]->camera, views[s]->depth.width, views[s]->depth.height)});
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
        Eigen::Vector3d point, normal;
        if (!SourceAgrees(rp, rc, *s.view, s.camera, src_pixel, limits, &point, &normal)) {
          continue;
        }
        FusionCandidates::Source match;
        match.view = s.index;
        match.pixel = static_cast<uint32_t>(src_pixel);
        match.depth = s.view->depth.data[src_pixel];
        const size_t plane = static_cast<size_t>(s.camera.width) * s.camera.height;
        for (int c = 0; c < 3; ++c) match.normal[c] = s.view->normal.data[c * plane + src_pixel];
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
      pixel.depth = rv.depth.data[ref_pixel];
      for (int c = 0; c < 3; ++c) pixel.normal[c] = rv.normal.At(x, y, c);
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
  std::string bytes(kMagic, sizeof(kMagic));
  bytes.reserve(sizeof(kMagic) + 28 + c.pixels.size() * kPixelBytes +
                c.sources.size() * kSourceBytes);
  binary::Append(&bytes, c.ref);
  binary::Append(&bytes, static_cast<int32_t>(c.width));
  binary::Append(&bytes, static_cast<int32_t>(c.height));
  binary::Append(&bytes, static_cast<uint64_t>(c.pixels.size()));
  binary::Append(&bytes, static_cast<uint64_t>(c.sources.size()));
  for (const FusionCandidates::Pixel& p : c.pixels) {
    binary::Append(&bytes, p.pixel);
    binary::Append(&bytes, p.depth);
    AppendNormal(&bytes, p.normal);
    AppendColour(&bytes, p.rgb, p.has_rgb);
    binary::Append(&bytes, p.num_sources);
  }
  for (const FusionCandidates::Source& s : c.sources) {
    binary::Append(&bytes, s.view);
    binary::Append(&bytes, s.pixel);
    binary::Append(&bytes, s.depth);
    AppendNormal(&bytes, s.normal);
    AppendColour(&bytes, s.rgb, s.has_rgb);
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

FusionCandidates ReadFusionCandidates(const std::string& path) {
  const std::string bytes = binary::ReadWholeFile(path);
  binary::Reader r(bytes, path);
  r.Need(sizeof(kMagic), "magic");
  if (bytes.compare(0, sizeof(kMagic), kMagic, sizeof(kMagic)) != 0) {
    r.Fail("not a fusion candidates file (expected magic SDFCAND1)");
  }
  r.Read<uint64_t>("magic");
  FusionCandidates c;
  c.ref = r.Read<uint32_t>("reference view");
  c.width = r.Read<int32_t>("width");
  c.height = r.Read<int32_t>("height");
  const uint64_t num_pixels = r.Read<uint64_t>("pixel count");
  const uint64_t num_sources = r.Read<uint64_t>("source count");
  if (c.width < 0 || c.height < 0) r.Fail("negative map size");
  const uint64_t map_pixels = static_cast<uint64_t>(c.width) * static_cast<uint64_t>(c.height);
  if (num_pixels > map_pixels) r.Fail("more candidate pixels than the map has");
  r.NeedItems(num_pixels, kPixelBytes, "pixels");
  c.pixels.resize(num_pixels);
  uint64_t listed = 0;
  for (FusionCandidates::Pixel& p : c.pixels) {
    const size_t at = r.Offset();
    p.pixel = r.Read<uint32_t>("pixel");
    if (p.pixel >= map_pixels)
      r.FailAt(at, "pixel " + std::to_string(p.pixel) + " outside the map");
    p.depth = r.Read<float>("depth");
    p.normal = ReadNormal(r, "normal");
    p.has_rgb = ReadColour(r, &p.rgb);
    p.num_sources = r.Read<uint32_t>("source count of a pixel");
    listed += p.num_sources;
  }
  if (listed != num_sources) {
    r.Fail("the pixels list " + std::to_string(listed) + " sources, the header " +
           std::to_string(num_sources));
  }
  r.NeedItems(num_sources, kSourceBytes, "sources");
  c.sources.resize(num_sources);
  for (FusionCandidates::Source& s : c.sources) {
    s.view = r.Read<uint32_t>("source view");
    s.pixel = r.Read<uint32_t>("source pixel");
    s.depth = r.Read<float>("source depth");
    s.normal = ReadNormal(r, "source normal");
    s.has_rgb = ReadColour(r, &s.rgb);
  }
  if (!r.AtEnd()) r.Fail("unexpected bytes after the last source");
  return c;
}

FusionMerger::FusionMerger(const std::vector<FusionMapFrame>& frames, const FusionOptions& options)
    : frames_(frames), min_consistent_(options.min_consistent) {
  options.Check();
  consumed_.resize(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    consumed_[i].assign(static_cast<size_t>(frames[i].width) * frames[i].height, 0);
  }
}

void FusionMerger::Add(const FusionCandidates& c) {
  using namespace fusion_rule;
  Require(c.ref == static_cast<uint32_t>(next_ref_) && c.ref < frames_.size(),
          "fusion merge: candidates of view " + std::to_string(c.ref) + " where view " +
              std::to_string(next_ref_) + " is next");
  ++next_ref_;
  const FusionMapFrame& frame = frames_[c.ref];
  Require(c.width == frame.width && c.height == frame.height,
          "fusion merge: view " + std::to_string(c.ref) + " has " + std::to_string(c.width) + "x" +
              std::to_string(c.height) + " candidates but " + std::to_string(frame.width) + "x" +
              std::to_string(frame.height) + " maps");
  if (c.pixels.empty()) return;
  // Projections of the reference and of every view it names, made once per reference.
  std::vector<std::unique_ptr<ProjectionCache>> cameras(frames_.size());
  auto camera = [&](uint32_t view) -> const ProjectionCache& {
    if (!cameras[view]) {
      cameras[view] = std::make_unique<ProjectionCache>(frames_[view].camera, frames_[view].width,
                                                        frames_[view].height);
    }
    return *cameras[view];
  };
  const ProjectionCache& rc = camera(c.ref);
  std::vector<uint8_t>& ref_consumed = consumed_[c.ref];
  std::vector<Agreement> agreements;
  std::vector<const FusionCandidates::Source*> kept;
  size_t first = 0;
  for (const FusionCandidates::Pixel& p : c.pixels) {
    const size_t begin = first;
    const size_t end = first + p.num_sources;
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
    RefPixel rp;
    rp.depth = p.depth;
    rp.X = PixelPoint(rc, p.pixel, p.depth);
    Require(PixelNormal(rc, p.normal.data(), &rp.n_w),
            "fusion merge: view " + std::to_string(c.ref) + " pixel " + std::to_string(p.pixel) +
                " has no normal");
    agreements.clear();
    for (const FusionCandidates::Source* s : kept) {
      const ProjectionCache& sc = camera(s->view);
      Agreement a{
          s->view, PixelPoint(sc, s->pixel, s->depth), {}, s->has_rgb ? s->rgb.data() : nullptr};
      Require(PixelNormal(sc, s->normal.data(), &a.normal),
              "fusion merge: view " + std::to_string(s->view) + " pixel " +
                  std::to_string(s->pixel) + " has no normal");
      agreements.push_back(a);
      consumed_[s->view][s->pixel] = 1;
    }
    ref_consumed[p.pixel] = 1;
    AppendFusedPoint(rp, c.ref, p.has_rgb ? p.rgb.data() : nullptr, agreements, &cloud_);
  }
}

PointCloud FusionMerger::Take() { return std::move(cloud_); }

}  // namespace sdmvs
