// domains.cl — the propagation search domains and their argmin (DESIGN §3.6, §3.10).
//
// What it computes: for every pixel p of one checkerboard colour, the 8 domain winners — per
// domain the in-image candidate (of the other colour) with the lowest current cost; ties go
// to the lowest candidate index. winners[8 * p + d] = pixel index or -1 (empty domain).
//
// Domains:
//  * PROPAGATION_ACMMP: ACMMP's 4 near V-shapes (7 offsets) and 4 far strips (11 offsets).
//  * PROPAGATION_DEFORMED: SD-MVS's 8 straight branches (up, down, left, right and the four
//    corners of the propagation patch), the patch deformed by the instance mask (rule of
//    §3.3 with side PROP_PATCH_SIDE), opposite branches' candidates split at the midpoint of
//    their combined length; candidates with another label than p are skipped.
//  Both gather candidates from PROP_SCALES levels: a level-l candidate is the level-0 pixel at
//  the level-l offset times 2^l, moved one pixel outward along its major axis where that lands
//  on p's own colour (every candidate must be of the other colour: no read/write race).
//
// Argmin, chosen by -D:
//  * DOMAIN_SEARCH_SERIAL: one work-item per pixel scans its 8 domains; with
//    PROPAGATION_DEFORMED it computes each branch's candidate offsets eight at a time
//    (ScanBranch) and reads them in candidate order.
//  * otherwise (load balanced): a work-group of DOMAIN_TILE pixels flattens its (pixel,
//    domain, candidate) triples with a local-memory prefix sum, splits each round of
//    DOMAIN_CHUNK triples into one contiguous run per work-item, and finds each (pixel, domain)
//    minimum in two levels: every work-item reduces the pieces of the segments in its run, then
//    after a barrier each pixel's work-item folds its segments' pieces from __local memory
//    (OpenCL C 1.2 has no work-group collectives). The two levels pick the same winners as a
//    log-step segmented tree over the whole round (10 barrier steps, each visiting every
//    triple) in 9.8 s instead of 16.5 s for a full-method photometric pass of a full-size
//    temple view on PoCL. Both variants return identical winners
//    (tests/kernels/domains_test.cpp).
//
// Skipped pixels (SKIP_UNMATCHED, see SearchesDomains): no search, every winner -1.
//
// Defines: PROPAGATION_ACMMP or PROPAGATION_DEFORMED; PROP_SCALES (1..3); PROP_PATCH_SIDE
//          (pixels, 47); DOMAIN_SEARCH_SERIAL; DOMAIN_TILE (work-group size, power of two);
//          DOMAIN_CHUNK (triples per round, power of two); SKIP_UNMATCHED (optional).
// Launch: global (ceil(width / 2) rounded up to DOMAIN_TILE, height), local (DOMAIN_TILE, 1).

// Same rounding on every device as the C++ twin (see common.cl).
#pragma OPENCL FP_CONTRACT OFF

#define NUM_DOMAINS 8

// The per-candidate helpers are forced inline: PoCL's inliner left them as calls, and perf put
// ~10 % of the full method's photometric pass in DomainPartOffset alone (call and struct
// traffic around a few integer operations). Inlining changes no value.
#if defined(__has_attribute)
#if __has_attribute(always_inline)
#define CANDIDATE_INLINE inline __attribute__((always_inline))
#endif
#endif
#ifndef CANDIDATE_INLINE
#define CANDIDATE_INLINE inline
#endif
#define MAX_PROP_LEVELS 3

// One domain at one level: candidates [own_start, own_n) of the own branch, then [0, opp_take)
// of the opposite branch. Branch ends are in level-l pixels.
typedef struct {
  float2 own_end;
  float2 opp_end;
  int own_start, own_n, opp_take, level;
} DomainPart;

// Image and per-level geometry the domain search needs.
typedef struct {
  int width, height;                       // level 0
  __global const ushort* labels;           // level 0 labels (deformed propagation)
  __global const uchar4* boundaries;       // all levels back to back: (d_l, d_r, d_u, d_d)
  int level_width[MAX_PROP_LEVELS];
  int level_height[MAX_PROP_LEVELS];
  int level_offset[MAX_PROP_LEVELS];       // into boundaries
} DomainImage;

__constant int kAcmmpNearUp[7][2] = {{0, -1}, {-1, -2}, {1, -2}, {-2, -3}, {2, -3}, {-3, -4}, {3, -4}};

// ACMMP domain d, candidate k, as an offset in level pixels (0..3 near, 4..7 far).
CANDIDATE_INLINE int2 AcmmpOffset(int d, int k) {
  int a, b;
  if (d < 4) {
    a = kAcmmpNearUp[k][0];
    b = kAcmmpNearUp[k][1];
  } else {
    a = 0;
    b = -(3 + 2 * k);
  }
  switch (d & 3) {
    case 0: return (int2)(a, b);
    case 1: return (int2)(a, -b);
    case 2: return (int2)(b, a);
    default: return (int2)(-b, a);
  }
}

// Number of candidates of a branch ending at e: odd steps 1, 3, 5, ... along its major axis.
CANDIDATE_INLINE int BranchCount(float2 e) {
  const float major = fmax(fabs(e.x), fabs(e.y));
  return major >= 1.0f ? (int)((major + 1.0f) * 0.5f) : 0;
}

// Candidate i of the branch ending at e, as an offset in level pixels.
CANDIDATE_INLINE int2 BranchOffset(float2 e, int i) {
  const float m = (float)(2 * i + 1);
  if (fabs(e.x) >= fabs(e.y)) {
    const int minor = (int)rint(m * e.y / fabs(e.x));
    return (int2)(e.x < 0.0f ? -(2 * i + 1) : 2 * i + 1, minor);
  }
  const int minor = (int)rint(m * e.x / fabs(e.y));
  return (int2)(minor, e.y < 0.0f ? -(2 * i + 1) : 2 * i + 1);
}

// Level-l offset -> level-0 offset of the other colour.
CANDIDATE_INLINE int2 ToLevelZero(int2 o, int level) {
  int2 q = (int2)(o.x << level, o.y << level);
  if (((q.x + q.y) & 1) == 0) {
    if (abs(q.x) >= abs(q.y)) q.x += q.x < 0 ? -1 : 1;
    else q.y += q.y < 0 ? -1 : 1;
  }
  return q;
}

#ifdef PROPAGATION_DEFORMED

// Branch ends of the deformed propagation patch at one level, from p's boundary distances
// there. Order: 0 up, 1 down, 2 left, 3 right, 4 up-left, 5 down-right, 6 up-right,
// 7 down-left; pairs (0,1), (2,3), (4,5), (6,7) are opposite.
inline void BranchEnds(uchar4 b, float2* ends) {
  const float dl = b.x, dr = b.y, du = b.z, dd = b.w;
  const float sum = dl + dr + du + dd;
  const float L = (float)PROP_PATCH_SIDE;
  float Lh = L, Lv = L;
  if (sum > 0.0f) {
    const float2 sides = DeformedSides(b, L, 3.0f);
    Lh = sides.x;
    Lv = sides.y;
  }
  const float ll = dl + dr > 0.0f ? dl / (dl + dr) * Lh : 0.5f * Lh;
  const float lr = Lh - ll;
  const float lu = du + dd > 0.0f ? du / (du + dd) * Lv : 0.5f * Lv;
  const float ld = Lv - lu;
  ends[0] = (float2)(0.0f, -lu);
  ends[1] = (float2)(0.0f, ld);
  ends[2] = (float2)(-ll, 0.0f);
  ends[3] = (float2)(lr, 0.0f);
  ends[4] = (float2)(-ll, -lu);
  ends[5] = (float2)(lr, ld);
  ends[6] = (float2)(lr, -lu);
  ends[7] = (float2)(-ll, ld);
}

// How many of the first candidates of branch e lie within arc length `shift` of p.
inline int CandidatesWithin(float2 e, float shift) {
  const float len = sqrt(e.x * e.x + e.y * e.y);
  const float major = fmax(fabs(e.x), fabs(e.y));
  if (!(len > 0.0f) || !(shift > 0.0f)) return 0;
  // candidate i sits at arc length (2i + 1) * len / major
  const int j = (int)floor((shift * major / len - 1.0f) * 0.5f) + 1;
  return clamp(j, 0, BranchCount(e));
}

inline DomainPart MakeDomainPart(const float2* ends, int d, int level) {
  const int opp = d ^ 1;
  const float a = sqrt(ends[d].x * ends[d].x + ends[d].y * ends[d].y);
  const float b = sqrt(ends[opp].x * ends[opp].x + ends[opp].y * ends[opp].y);
  DomainPart part;
  part.own_end = ends[d];
  part.opp_end = ends[opp];
  part.level = level;
  part.own_n = BranchCount(ends[d]);
  // The longer branch gives its near part to the shorter one's domain.
  part.own_start = a > b ? CandidatesWithin(ends[d], 0.5f * (a - b)) : 0;
  part.opp_take = b > a ? CandidatesWithin(ends[opp], 0.5f * (b - a)) : 0;
  return part;
}

CANDIDATE_INLINE int DomainPartCount(const DomainPart* part) {
  return part->own_n - part->own_start + part->opp_take;
}

CANDIDATE_INLINE int2 DomainPartOffset(const DomainPart* part, int k) {
  const int own = part->own_n - part->own_start;
  const int2 o = k < own ? BranchOffset(part->own_end, part->own_start + k)
                         : BranchOffset(part->opp_end, k - own);
  return ToLevelZero(o, part->level);
}

// Candidates [first, first + count) of the branch ending at e, at `level`, around (x, y),
// folded into (*best_cost, *best) in candidate order (the first lowest cost wins, as in the
// scalar scan). The offsets are computed eight at a time: BranchOffset then ToLevelZero with
// the same operations per lane (the division is correctly rounded on either path, and this
// file is compiled without contraction), so every lane holds the scalar path's offset. perf
// put most of the serial scan's time in the per-candidate offset arithmetic, one division
// each, not in the two reads.
inline void ScanBranch(const DomainImage* img, __global const float* costs, float2 e, int first,
                       int count, int level, int x, int y, ushort label, float* best_cost,
                       int* best) {
  const bool horizontal = fabs(e.x) >= fabs(e.y);
  const float major_len = horizontal ? fabs(e.x) : fabs(e.y);
  const float minor_end = horizontal ? e.y : e.x;
  const int major_sign = (horizontal ? e.x : e.y) < 0.0f ? -1 : 1;
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  float low = *best_cost;  // kept in registers across the lanes, stored once at the end
  int winner = *best;
  for (int base = 0; base < count; base += 8) {
    const int8 odd = 2 * ((int8)(first + base) + lane) + 1;
    const int8 minor = convert_int8(rint(convert_float8(odd) * minor_end / major_len));
    const int8 major = odd * major_sign;
    int8 qx = (horizontal ? major : minor) << level;
    int8 qy = (horizontal ? minor : major) << level;
    const int8 same_colour = ((qx + qy) & 1) == 0;
    const int8 x_major = abs(qx) >= abs(qy);
    qx += select((int8)0, select((int8)1, (int8)-1, qx < 0), same_colour & x_major);
    qy += select((int8)0, select((int8)1, (int8)-1, qy < 0), same_colour & ~x_major);
    const int8 xx = (int8)x + qx, yy = (int8)y + qy;
    const int8 inside = xx >= 0 & xx < img->width & yy >= 0 & yy < img->height;
    int index[8];
    vstore8(select((int8)-1, yy * img->width + xx, inside), 0, index);
    const int lanes = min(8, count - base);
    for (int l = 0; l < lanes; ++l) {
      const int c = index[l];
      if (c < 0 || img->labels[c] != label) continue;
      const float v = costs[c];
      if (v < low) {
        low = v;
        winner = c;
      }
    }
  }
  *best_cost = low;
  *best = winner;
}

#else  // PROPAGATION_ACMMP

inline DomainPart MakeDomainPart(const float2* ends, int d, int level) {
  DomainPart part;
  part.own_end = (float2)(0.0f, 0.0f);
  part.opp_end = (float2)(0.0f, 0.0f);
  part.own_start = d;  // the domain index
  part.own_n = d < 4 ? 7 : 11;
  part.opp_take = 0;
  part.level = level;
  (void)ends;
  return part;
}

CANDIDATE_INLINE int DomainPartCount(const DomainPart* part) { return part->own_n; }

CANDIDATE_INLINE int2 DomainPartOffset(const DomainPart* part, int k) {
  return ToLevelZero(AcmmpOffset(part->own_start, k), part->level);
}

#endif

// A part with no candidate (DomainPartCount 0 in either variant).
inline DomainPart EmptyDomainPart(int level) {
  DomainPart part;
  part.own_end = (float2)(0.0f, 0.0f);
  part.opp_end = (float2)(0.0f, 0.0f);
  part.own_start = 0;
  part.own_n = 0;
  part.opp_take = 0;
  part.level = level;
  return part;
}

// The parts of all 8 domains at every level for pixel (x, y): parts[level * 8 + d].
inline void PixelDomains(const DomainImage* img, int x, int y, DomainPart* parts) {
  for (int level = 0; level < PROP_SCALES; ++level) {
    float2 ends[NUM_DOMAINS];
#ifdef PROPAGATION_DEFORMED
    const int lx = min(x >> level, img->level_width[level] - 1);
    const int ly = min(y >> level, img->level_height[level] - 1);
    BranchEnds(img->boundaries[img->level_offset[level] + ly * img->level_width[level] + lx], ends);
#endif
    for (int d = 0; d < NUM_DOMAINS; ++d) parts[level * NUM_DOMAINS + d] = MakeDomainPart(ends, d, level);
  }
}

// Level-0 pixel index of candidate k of `part` around (x, y), or -1 when it is outside the
// image or (deformed propagation) carries another label than the centre.
CANDIDATE_INLINE int CandidatePixel(const DomainImage* img, const DomainPart* part, int k, int x, int y,
                          ushort label) {
  const int2 o = DomainPartOffset(part, k);
  const int xx = x + o.x, yy = y + o.y;
  if (xx < 0 || xx >= img->width || yy < 0 || yy >= img->height) return -1;
  const int index = yy * img->width + xx;
#ifdef PROPAGATION_DEFORMED
  if (img->labels[index] != label) return -1;
#else
  (void)label;
#endif
  return index;
}

// The centre's label for the same-instance test. Without PROPAGATION_DEFORMED the host may
// bind a one-element labels buffer (no instance masks), so it must not be read.
inline ushort PixelLabel(__global const ushort* labels, int index) {
#ifdef PROPAGATION_DEFORMED
  return labels[index];
#else
  (void)labels;
  (void)index;
  return (ushort)0;
#endif
}

#define DOMAIN_ARGS                                                                       \
  __global const float *costs, int width, int height, __global const ushort *labels,      \
      __global const uchar4 *boundaries, int4 level_width, int4 level_height,             \
      int4 level_offset, int color, __global int *winners, __global const uint *evaluations

// Whether the pixel's domains are searched. With SKIP_UNMATCHED (the host defines it for
// PatchMatchOptions::SkipsUnmatchedPixels) CheckerboardUpdate leaves a pixel whose window is
// flat at every level as it is, so its winners would go unread. Such a pixel is known by its
// evaluation counter: InitHypotheses counts NUM_SOURCES at every matched pixel and nothing
// at an unmatched one, and nothing counts there later, so a counter still 0 after the init
// means unmatched, without building the window here. Otherwise `evaluations` is not read.
inline bool SearchesDomains(__global const uint* evaluations, int index) {
#ifdef SKIP_UNMATCHED
  return evaluations[index] != 0u;
#else
  (void)evaluations;
  (void)index;
  return true;
#endif
}

#define MAKE_DOMAIN_IMAGE(img)                                                            \
  DomainImage img;                                                                        \
  img.width = width; img.height = height; img.labels = labels; img.boundaries = boundaries; \
  img.level_width[0] = level_width.x; img.level_width[1] = level_width.y;                 \
  img.level_width[2] = level_width.z;                                                     \
  img.level_height[0] = level_height.x; img.level_height[1] = level_height.y;             \
  img.level_height[2] = level_height.z;                                                   \
  img.level_offset[0] = level_offset.x; img.level_offset[1] = level_offset.y;             \
  img.level_offset[2] = level_offset.z

#ifdef DOMAIN_SEARCH_SERIAL

__kernel void DomainArgmin(DOMAIN_ARGS) {
  MAKE_DOMAIN_IMAGE(img);
  const int y = get_global_id(1);
  const int x = 2 * get_global_id(0) + ((y & 1) ^ color);
  if (y >= height || x >= width) return;
  const int center = y * width + x;
  if (!SearchesDomains(evaluations, center)) {
    for (int d = 0; d < NUM_DOMAINS; ++d) winners[NUM_DOMAINS * center + d] = -1;
    return;
  }
  const ushort label = PixelLabel(labels, center);
  DomainPart parts[PROP_SCALES * NUM_DOMAINS];
  PixelDomains(&img, x, y, parts);
  for (int d = 0; d < NUM_DOMAINS; ++d) {
    int best = -1;
    float best_cost = FLT_MAX;
    for (int level = 0; level < PROP_SCALES; ++level) {
      const DomainPart part = parts[level * NUM_DOMAINS + d];
#ifdef PROPAGATION_DEFORMED
      // DomainPartOffset's order: the own branch's candidates from own_start, then the first
      // opp_take of the opposite branch.
      ScanBranch(&img, costs, part.own_end, part.own_start, part.own_n - part.own_start,
                 part.level, x, y, label, &best_cost, &best);
      ScanBranch(&img, costs, part.opp_end, 0, part.opp_take, part.level, x, y, label,
                 &best_cost, &best);
#else
      const int n = DomainPartCount(&part);
      for (int k = 0; k < n; ++k) {
        const int c = CandidatePixel(&img, &part, k, x, y, label);
        if (c < 0) continue;
        const float v = costs[c];
        if (v < best_cost) {
          best_cost = v;
          best = c;
        }
      }
#endif
    }
    winners[NUM_DOMAINS * center + d] = best;
  }
}

#else  // load-balanced search

#define SEGMENTS (DOMAIN_TILE * NUM_DOMAINS)

__kernel __attribute__((reqd_work_group_size(DOMAIN_TILE, 1, 1))) void DomainArgmin(DOMAIN_ARGS) {
  MAKE_DOMAIN_IMAGE(img);
  __local DomainPart parts[DOMAIN_TILE * PROP_SCALES * NUM_DOMAINS];
  __local int seg_begin[SEGMENTS + 1];  // exclusive prefix sum of the segment sizes
  __local int partial[DOMAIN_TILE];
  __local int pixel_x[DOMAIN_TILE], pixel_y[DOMAIN_TILE];
  __local ushort pixel_label[DOMAIN_TILE];
  __local float chunk_cost[DOMAIN_CHUNK];
  __local int chunk_pixel[DOMAIN_CHUNK];
  __local float best_cost[SEGMENTS];
  __local int best_pixel[SEGMENTS];

  const int lid = get_local_id(0);
  const int y = get_global_id(1);
  const int x = 2 * get_global_id(0) + ((y & 1) ^ color);
  const bool valid = y < height && x < width;
  const bool searched = valid && SearchesDomains(evaluations, y * width + x);

  // 1. Geometry and segment sizes of this work-item's pixel (a segment = one pixel's domain).
  //    A pixel not searched has empty segments (parts of no candidate, so the walk below
  //    steps over them) and keeps the initial -1 winners.
  int sizes[NUM_DOMAINS];
  pixel_x[lid] = x;
  pixel_y[lid] = y;
  pixel_label[lid] = searched ? PixelLabel(labels, y * width + x) : (ushort)0;
  {
    DomainPart mine[PROP_SCALES * NUM_DOMAINS];
    if (searched) PixelDomains(&img, x, y, mine);
    for (int d = 0; d < NUM_DOMAINS; ++d) sizes[d] = 0;
    for (int level = 0; level < PROP_SCALES; ++level) {
      for (int d = 0; d < NUM_DOMAINS; ++d) {
        const int i = level * NUM_DOMAINS + d;
        if (searched) {
          parts[lid * PROP_SCALES * NUM_DOMAINS + i] = mine[i];
          sizes[d] += DomainPartCount(&mine[i]);
        } else if (valid) {
          parts[lid * PROP_SCALES * NUM_DOMAINS + i] = EmptyDomainPart(level);
        }
      }
    }
  }
  int own_total = 0;
  for (int d = 0; d < NUM_DOMAINS; ++d) own_total += sizes[d];
  partial[lid] = own_total;
  for (int d = 0; d < NUM_DOMAINS; ++d) {
    best_cost[lid * NUM_DOMAINS + d] = FLT_MAX;
    best_pixel[lid * NUM_DOMAINS + d] = -1;
  }
  barrier(CLK_LOCAL_MEM_FENCE);

  // 2. Inclusive Hillis-Steele scan of the per-pixel totals, then per-domain offsets.
  for (int stride = 1; stride < DOMAIN_TILE; stride <<= 1) {
    const int add = lid >= stride ? partial[lid - stride] : 0;
    barrier(CLK_LOCAL_MEM_FENCE);
    partial[lid] += add;
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  int running = partial[lid] - own_total;
  for (int d = 0; d < NUM_DOMAINS; ++d) {
    seg_begin[lid * NUM_DOMAINS + d] = running;
    running += sizes[d];
  }
  if (lid == DOMAIN_TILE - 1) seg_begin[SEGMENTS] = partial[lid];
  barrier(CLK_LOCAL_MEM_FENCE);
  const int total = seg_begin[SEGMENTS];

  // 3. Rounds of DOMAIN_CHUNK triples, split evenly over the work-items: each takes one
  //    contiguous run of the round's triples, finds where its first triple lies (the segment
  //    by binary search, then the level and the candidate) and walks on from there. It reduces
  //    every segment's piece of the run as it goes (the first lowest cost wins) and leaves the
  //    piece's minimum at the piece's first element.
  for (int base = 0; base < total; base += DOMAIN_CHUNK) {
    const int n = min(DOMAIN_CHUNK, total - base);
    const int per = (n + DOMAIN_TILE - 1) / DOMAIN_TILE;
    const int run_begin = min(lid * per, n), run_end = min(run_begin + per, n);
    if (run_begin < run_end) {
      const int t = base + run_begin;
      int lo = 0, hi = SEGMENTS - 1;  // last segment whose begin <= t
      while (lo < hi) {
        const int mid = (lo + hi + 1) >> 1;
        if (seg_begin[mid] <= t) lo = mid; else hi = mid - 1;
      }
      int seg = lo, level = 0, k = t - seg_begin[seg];
      DomainPart part = parts[(seg / NUM_DOMAINS) * PROP_SCALES * NUM_DOMAINS + seg % NUM_DOMAINS];
      int count = DomainPartCount(&part);
      int piece = run_begin, piece_seg = seg, piece_pixel = -1;
      float piece_cost = FLT_MAX;
      for (int i = run_begin; i < run_end; ++i) {
        // Move to the part that holds candidate k: the segment's next level, or the next
        // non-empty segment (every triple < total lies in one).
        while (k >= count) {
          k -= count;
          if (++level == PROP_SCALES) {
            level = 0;
            ++seg;
          }
          part = parts[(seg / NUM_DOMAINS) * PROP_SCALES * NUM_DOMAINS + level * NUM_DOMAINS + seg % NUM_DOMAINS];
          count = DomainPartCount(&part);
        }
        if (seg != piece_seg) {
          chunk_cost[piece] = piece_cost;
          chunk_pixel[piece] = piece_pixel;
          piece = i;
          piece_seg = seg;
          piece_cost = FLT_MAX;
          piece_pixel = -1;
        }
        const int owner = seg / NUM_DOMAINS;
        const int c = CandidatePixel(&img, &part, k, pixel_x[owner], pixel_y[owner], pixel_label[owner]);
        const float v = c >= 0 ? costs[c] : FLT_MAX;
        if (v < piece_cost) {
          piece_cost = v;
          piece_pixel = c;
        }
        ++k;
      }
      chunk_cost[piece] = piece_cost;
      chunk_pixel[piece] = piece_pixel;
    }
    barrier(CLK_LOCAL_MEM_FENCE);

    // 4. Each pixel's work-item folds its segments' pieces into their running best, in order
    //    (earlier pieces and chunks win ties): a segment's pieces start at its first triple in
    //    this round and at every run start inside it.
    for (int d = 0; d < NUM_DOMAINS; ++d) {
      const int seg = lid * NUM_DOMAINS + d;
      const int b = seg_begin[seg], e = seg_begin[seg + 1];
      if (b < base + n && e > base && b < e) {
        const int end = min(e, base + n) - base;
        for (int p = max(b, base) - base; p < end; p = (p / per + 1) * per) {
          if (chunk_cost[p] < best_cost[seg]) {
            best_cost[seg] = chunk_cost[p];
            best_pixel[seg] = chunk_pixel[p];
          }
        }
      }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }

  if (valid) {
    const int center = y * width + x;
    for (int d = 0; d < NUM_DOMAINS; ++d) winners[NUM_DOMAINS * center + d] = best_pixel[lid * NUM_DOMAINS + d];
  }
}

#endif
