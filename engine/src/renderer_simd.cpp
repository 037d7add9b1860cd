// The approach of DFB's and LEAP's rays, four rays to an AVX2 register and two registers in
// turn, up to each ray's first sample that may have opacity > 0; the scalar march takes over
// there (Renderer::Impl::dfbTile).
//
// Why: a sample of the approach is a chain of dependent steps (position, cell, field read,
// jump, next position), about 130 instructions on one ray; stepping 2-8 rays in turn one at a
// time did not help (docs/bench/experiments.md), the lanes of a register do.
//
// Exactness. This phase only decides where each ray's scalar march starts: every sample it
// passes over must have opacity exactly 0, and it composites nothing. A sample is passed over
// when one of three exact tests says so:
//  (a) The field: dfbFree's bound (renderer_impl.hpp, steps (1)-(5)) at the grid point v nearest
//      to the sample's position P (rounded and clamped into the volume; |P - v| in double from
//      P itself rather than from float fractions, a difference far inside slackMm). free > 0:
//      no visible sample lies within free of P, so the ray jumps floor(free / step) samples (at
//      least one, at most to its end), as jumpOf does; the 3x3x3 block skip is left to the
//      scalar march. LEAP's groups of rays that start in the wall's shell leave (a) out
//      (useField false, see dfbTile): it clears next to nothing there.
//  (b) The cell's visibility bit, and (c) the LUT class of the interpolated HU (kZero: the
//      transfer function is 0 on the whole HU bucket, so alphaOf returns 0). For these the
//      position, fractions and HU are computed operation for operation as locate() and huAt()
//      compute them (double p = o + t*d, xi = p * (1/s), float fraction, the same clamps;
//      float lerps in the same order, no fused multiply-add: engine/CMakeLists.txt turns
//      contraction off for the renderer files), and the cell as min(max(trunc(xi), 0), n-2),
//      which is locate()'s cell for every p (the proof is beside the code), so they are the
//      very cell and HU that PRC evaluates, and an invisible cell or a kZero class means that
//      PRC's opacity there is exactly 0.
// A step where (a) or (b) clears every live ray's sample skips (c), whose HU it does not need,
// and the fractions, which only (c) needs. Measured (2026-12-20, session 14, against the
// version that computed locate()'s two clamps with blends for the cell and the fractions in
// every step, tested visibility through 64-bit masks and counted samples per step; four
// alternating rounds, 256x256, 1 thread, frames 0:30, medians of each run's ratio to ORACLE):
// colon LEAP/ORACLE 1.524 -> 1.422, DFB/ORACLE 1.601 -> 1.534; pipe 1.538 -> 1.492 and 1.662 ->
// 1.591; the same images and counters (docs/bench/experiments.md sec. 21).
// A ray stops at its first sample that none of the three clears (or at its end), and the
// scalar march resumes there. That sample's cell, fractions and HU, computed here, are handed
// to march (ApproachStop) rather than computed again: measured, 256x256, 1 thread, 30 frames,
// three alternating rounds, DFB's and LEAP's times over ORACLE's 3.5-5% lower on the pipe and
// the colon (pipe DFB/ORACLE 1.83 -> 1.75, LEAP/ORACLE 1.69 -> 1.61 in the machine's slow
// phase; colon 1.76 -> 1.70 and 1.69 -> 1.64 in its fast one). Sanitizer builds check every
// handed sample against locate() and huAt() bit for bit (checkApproachStop). So DFB's and
// LEAP's images are PRC's, bit for bit, with or without this phase (tests/engine: DFB with simd on and off against PRC
// on random scenes of all grid kinds; LEAP with it on and off).
#include "renderer_impl.hpp"

#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define VCNAV_HAVE_AVX2_PATH 1
#endif

#ifdef VCNAV_HAVE_AVX2_PATH
namespace {
// Four 32-bit reads at base + S * idx[r], as _mm_i32gather_epi32(base, idx, S) reads them, but
// by four scalar loads. Measured on this project's machine (AMD EPYC with AVX-512; pipe and
// colon 256x256, 1 thread, frames 0:30, three alternating rounds each against the hardware
// gather): DFB 2.04-2.07 -> 1.96-1.98 and LEAP 1.88-1.92 -> 1.81-1.84 times ORACLE's time on
// the pipe, no change beyond noise on the colon (docs/bench/experiments.md sec. 13). The
// same bytes are read either way, so the images are unchanged. Every index passed here is
// non-negative (cells, voxels, words of the cell bits, HU buckets), so it is widened as unsigned
// (a plain move, where a signed one needs a sign extension per lane).
template <int S>
__attribute__((target("avx2"), always_inline)) inline __m128i gather4(const int* base, __m128i idx) {
    const char* b = reinterpret_cast<const char*>(base);
    int v0, v1, v2, v3;
    std::memcpy(&v0, b + static_cast<std::size_t>(static_cast<unsigned>(_mm_cvtsi128_si32(idx))) * S, 4);
    std::memcpy(&v1, b + static_cast<std::size_t>(static_cast<unsigned>(_mm_extract_epi32(idx, 1))) * S, 4);
    std::memcpy(&v2, b + static_cast<std::size_t>(static_cast<unsigned>(_mm_extract_epi32(idx, 2))) * S, 4);
    std::memcpy(&v3, b + static_cast<std::size_t>(static_cast<unsigned>(_mm_extract_epi32(idx, 3))) * S, 4);
    return _mm_setr_epi32(v0, v1, v2, v3);
}

// A uniform grid's sample arithmetic for four rays, shared by approach8 and oracle4, each step
// as march's locate() and huAt() compute it (see the head of this file).
struct Lanes {
    __m256d inv[3], lastC[3], ext[3], NX, NY;
    __m128i offY, offZ;
    const int* voxels;
    // The cell, min(max(trunc(xi), 0), n-2): locate()'s cell for every p (approach8 has the proof).
    __attribute__((target("avx2"), always_inline)) void cells(const __m256d* p, __m256d* xi, __m256d* cell) const {
        for (int q = 0; q < 3; ++q) {
            xi[q] = _mm256_mul_pd(p[q], inv[q]);
            cell[q] = _mm256_min_pd(_mm256_max_pd(_mm256_round_pd(xi[q], _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC),
                                                  _mm256_setzero_pd()),
                                    lastC[q]);
        }
    }
    __attribute__((target("avx2"), always_inline)) __m128i base(const __m256d* cell) const {
        return _mm256_cvttpd_epi32(_mm256_add_pd(cell[0], _mm256_mul_pd(NX, _mm256_add_pd(cell[1], _mm256_mul_pd(NY, cell[2])))));
    }
    // locate()'s fractions, min(float(xi - cell), 1), with its ends: p <= 0 (or NaN) -> 0, p >= extent -> 1;
    // then huAt()'s HU from the cell's corners (two x-neighbours per 32-bit read).
    __attribute__((target("avx2"), always_inline)) __m128 hu(const __m256d* p, const __m256d* xi, const __m256d* cell,
                                                             __m128i b, __m128* f) const {
        const __m128 oneF = _mm_set1_ps(1.0f);
        for (int q = 0; q < 3; ++q) {
            const __m128 fq = _mm_min_ps(_mm256_cvtpd_ps(_mm256_sub_pd(xi[q], cell[q])), oneF);
            const __m256d lo = _mm256_cmp_pd(p[q], _mm256_setzero_pd(), _CMP_NGT_UQ); // !(p > 0), NaN included
            const __m256d hi = _mm256_andnot_pd(lo, _mm256_cmp_pd(p[q], ext[q], _CMP_GE_OQ));
            f[q] = _mm_blendv_ps(_mm_blendv_ps(fq, _mm_setzero_ps(), _mm256_cvtpd_ps(lo)), oneF, _mm256_cvtpd_ps(hi));
        }
        const __m128i g0 = gather4<2>(voxels, b);
        const __m128i g1 = gather4<2>(voxels, _mm_add_epi32(b, offY));
        const __m128i g2 = gather4<2>(voxels, _mm_add_epi32(b, offZ));
        const __m128i g3 = gather4<2>(voxels, _mm_add_epi32(b, _mm_add_epi32(offY, offZ)));
        auto lo16 = [](__m128i g) __attribute__((target("avx2"), always_inline)) { return _mm_cvtepi32_ps(_mm_srai_epi32(_mm_slli_epi32(g, 16), 16)); };
        auto hi16 = [](__m128i g) __attribute__((target("avx2"), always_inline)) { return _mm_cvtepi32_ps(_mm_srai_epi32(g, 16)); };
        const __m128 x00 = lerp(lo16(g0), hi16(g0), f[0]), x10 = lerp(lo16(g1), hi16(g1), f[0]);
        const __m128 x01 = lerp(lo16(g2), hi16(g2), f[0]), x11 = lerp(lo16(g3), hi16(g3), f[0]);
        return lerp(lerp(x00, x10, f[1]), lerp(x01, x11, f[1]), f[2]);
    }
    // a + w (b - a), huAt's and the LUTs' lerp.
    __attribute__((target("avx2"), always_inline)) static __m128 lerp(__m128 a, __m128 b, __m128 w) {
        return _mm_add_ps(a, _mm_mul_ps(w, _mm_sub_ps(b, a)));
    }
};
} // namespace
#endif

namespace vcnav {

bool Renderer::Impl::cpuHasAvx2() {
#ifdef VCNAV_HAVE_AVX2_PATH
    return __builtin_cpu_supports("avx2");
#else
    return false;
#endif
}

#ifdef VCNAV_HAVE_AVX2_PATH
namespace {
// (A template: Renderer::Impl is private to Renderer; its members are what it reads.)
template <class Impl>
__attribute__((target("avx2"), always_inline)) inline Lanes lanesOf(const Impl& im) {
    Lanes L;
    for (int q = 0; q < 3; ++q) {
        L.inv[q] = _mm256_set1_pd(im.ax[q].inv);
        L.lastC[q] = _mm256_set1_pd(im.ax[q].n - 2);
        L.ext[q] = _mm256_set1_pd(im.ax[q].extent);
    }
    L.NX = _mm256_set1_pd(im.nx);
    L.NY = _mm256_set1_pd(im.ny);
    L.offY = _mm_set1_epi32(static_cast<int>(im.oy));
    L.offZ = _mm_set1_epi32(static_cast<int>(im.oz));
    L.voxels = reinterpret_cast<const int*>(im.vol->data());
    return L;
}
// The origins, directions and t0 of rays[0 .. m-1] (m <= 4) in AVX2 lanes; lanes m.. are 0.
struct RayLanes {
    __m256d O[3], D[3], T0;
};
__attribute__((target("avx2"), always_inline)) inline RayLanes rayLanes(const detail::Ray* rays, int m) {
    alignas(32) double v[7][4] = {};
    for (int r = 0; r < m; ++r) {
        for (int q = 0; q < 3; ++q) {
            v[q][r] = rays[r].o[q];
            v[3 + q][r] = rays[r].d[q];
        }
        v[6][r] = rays[r].t0;
    }
    RayLanes L;
    for (int q = 0; q < 3; ++q) {
        L.O[q] = _mm256_load_pd(v[q]);
        L.D[q] = _mm256_load_pd(v[3 + q]);
    }
    L.T0 = _mm256_load_pd(v[6]);
    return L;
}
} // namespace

__attribute__((target("avx2"))) void Renderer::Impl::approach8(const FrameCtx& c, const Ray* rays, std::int64_t* k,
                                                                 Accum* acc, bool useField, ApproachStop* stop) const {
    // kGroups groups of four rays, stepped in turn: each group's loop is a chain of dependent
    // steps (the next k needs this sample's field and cell), so two chains keep the core busy.
    struct Group {
        __m256d Ox, Oy, Oz, Dx, Dy, Dz, T0, KE, K, K0, samples, jumps;
        __m256d visCell, visK, visK0, passage; // Accum's passage record (Accum::noteVisible), per lane
        bool active;
        // The group's last step, where none of its rays went on: the live rays' samples there.
        alignas(16) int cell[3][4], base[4];
        alignas(16) float f[3][4], hu[4];
        int stopped = 0; // bit r: ray r stopped there, before its end
    };
    Group grp[kGroups];
    for (int gI = 0; gI < kGroups; ++gI) {
        alignas(32) double kd[4], ke[4];
        for (int r = 0; r < 4; ++r) {
            kd[r] = static_cast<double>(k[4 * gI + r]);
            ke[r] = static_cast<double>(rays[4 * gI + r].kEnd);
        }
        Group& G = grp[gI];
        const RayLanes RL = rayLanes(rays + 4 * gI, 4);
        G.Ox = RL.O[0];
        G.Oy = RL.O[1];
        G.Oz = RL.O[2];
        G.Dx = RL.D[0];
        G.Dy = RL.D[1];
        G.Dz = RL.D[2];
        G.T0 = RL.T0;
        G.KE = _mm256_load_pd(ke);
        G.K = _mm256_load_pd(kd);
        G.K0 = G.K;
        G.samples = _mm256_setzero_pd();
        G.jumps = _mm256_setzero_pd();
        if (recordPassages) {
            alignas(32) double vc[4], vk[4], vk0[4], ps[4];
            for (int r = 0; r < 4; ++r) {
                const Accum& a = acc[4 * gI + r];
                vc[r] = static_cast<double>(a.visCell);
                vk[r] = static_cast<double>(a.visK);
                vk0[r] = static_cast<double>(a.visK0);
                ps[r] = a.passage ? -1.0 : 0.0; // sign bit set: a lane mask for the blends
            }
            G.visCell = _mm256_load_pd(vc);
            G.visK = _mm256_load_pd(vk);
            G.visK0 = _mm256_load_pd(vk0);
            G.passage = _mm256_cmp_pd(_mm256_load_pd(ps), _mm256_setzero_pd(), _CMP_LT_OQ);
        }
        G.active = true;
        G.stopped = 0;
    }
    const __m256d step = _mm256_set1_pd(c.step), invS = _mm256_set1_pd(invStep), slack = _mm256_set1_pd(slackMm);
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0);
    const __m256d NX = _mm256_set1_pd(nx), NY = _mm256_set1_pd(ny);
    const __m256d q32 = _mm256_set1_pd(1.0 / 32.0);
    // Per axis (the field's test): spacing and the last voxel. The cell's and the HU's constants: L.
    __m256d gap[3], lastV[3];
    for (int q = 0; q < 3; ++q) {
        gap[q] = _mm256_set1_pd(ax[q].gap[0]);
        lastV[q] = _mm256_set1_pd(ax[q].n - 1);
    }
    const Lanes L = lanesOf(*this);
    const __m128i low16 = _mm_set1_epi32(0xFFFF), low8 = _mm_set1_epi32(0xFF), bit1 = _mm_set1_epi32(1);
    const __m128i minH = _mm_set1_epi32(minHU), thirtyOne = _mm_set1_epi32(31);
    const int* field = reinterpret_cast<const int*>(distQ.data());
    const int* visibleWords = reinterpret_cast<const int*>(cellVisible.data());
    const int* classes = reinterpret_cast<const int*>(lutClass.data());
    const int rn = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
    // One step of a group; false when none of its rays can go on.
    auto stepGroup = [&]<bool kField, bool kPassages>(Group& G) __attribute__((target("avx2"), always_inline)) -> bool {
        const __m256d K = G.K, KE = G.KE, T0 = G.T0, Ox = G.Ox, Oy = G.Oy, Oz = G.Oz, Dx = G.Dx, Dy = G.Dy, Dz = G.Dz;
        const __m256d live = _mm256_cmp_pd(K, KE, _CMP_LT_OQ);
        const int liveBits = _mm256_movemask_pd(live);
        if (liveBits == 0) return false;
        // The sample's position as march computes it, operation for operation (p = o + t*d with
        // t = t0 + k*step, xi = p/s); locate()'s cell and fractions from it below.
        const __m256d t = _mm256_add_pd(T0, _mm256_mul_pd(K, step));
        const __m256d p[3] = {_mm256_add_pd(Ox, _mm256_mul_pd(t, Dx)), _mm256_add_pd(Oy, _mm256_mul_pd(t, Dy)),
                              _mm256_add_pd(Oz, _mm256_mul_pd(t, Dz))};
        // The cell is min(max(trunc(xi), 0), n-2), which is locate()'s cell for every p: for
        // 0 < p < extent, trunc(xi) >= 0 and this is locate()'s min(trunc(xi), n-2); p <= 0 gives
        // trunc(xi) <= 0 and so 0; NaN gives 0 too (max_pd returns its second operand, 0, when
        // the first is NaN); p >= extent gives xi >= extent/s = n-1 up to an ulp, trunc(xi) >=
        // n-2 and so n-2 (every axis has n >= 2 here). The fractions, which need the two ends'
        // clamps, are only computed where the HU is (below).
        __m256d cell[3], xi[3];
        L.cells(p, xi, cell);
#ifdef VCNAV_CHECK_REUSED_VALUES
        // Sanitizer builds: every live ray's cell, in every step, is the one locate() gives.
        for (int q = 0; q < 3; ++q) {
            alignas(32) double pq[4], cq[4];
            _mm256_store_pd(pq, p[q]);
            _mm256_store_pd(cq, cell[q]);
            for (int r = 0; r < 4; ++r) {
                if (!((liveBits >> r) & 1)) continue;
                int i = 0;
                float fr = 0.0f;
                ax[q].locate(pq[r], i, fr);
                if (static_cast<double>(i) != cq[r]) {
                    std::fprintf(stderr, "approach8's cell is not the one locate() gives\n");
                    std::abort();
                }
            }
        }
#endif
        // (a) The field (the bound at the head of this file) at the voxel nearest to p.
        __m256d free = zero, freeOk = zero;
        if constexpr (kField) {
            __m256d off2 = zero, vox[3];
            for (int q = 0; q < 3; ++q) {
                vox[q] = _mm256_max_pd(zero, _mm256_min_pd(lastV[q], _mm256_round_pd(xi[q], rn)));
                const __m256d e = _mm256_mul_pd(_mm256_sub_pd(xi[q], vox[q]), gap[q]);
                off2 = _mm256_add_pd(off2, _mm256_mul_pd(e, e));
            }
            const __m256d vidx = _mm256_add_pd(vox[0], _mm256_mul_pd(NX, _mm256_add_pd(vox[1], _mm256_mul_pd(NY, vox[2]))));
            const __m128i dq = _mm_and_si128(gather4<2>(field, _mm256_cvttpd_epi32(vidx)), low16);
            free = _mm256_sub_pd(_mm256_sub_pd(_mm256_mul_pd(_mm256_cvtepi32_pd(dq), q32), _mm256_sqrt_pd(off2)), slack);
            freeOk = _mm256_cmp_pd(free, zero, _CMP_GT_OQ);
        }
        // (b) The cell's visibility bit and (c) the LUT class of the interpolated HU, exactly as
        // march computes them: opacity 0 when the cell is invisible or the class is kZero.
        const __m128i base = L.base(cell);
        const __m128i word = gather4<4>(visibleWords, _mm_srli_epi32(base, 5));
        const __m128i visible = _mm_and_si128(_mm_srlv_epi32(word, _mm_and_si128(base, thirtyOne)), bit1);
        const __m128i invisible32 = _mm_cmpeq_epi32(visible, _mm_setzero_si128());
        // Lane r of the four 32-bit lanes is lane r of the four doubles: one bit per ray either way.
        int clearBits = _mm_movemask_ps(_mm_castsi128_ps(invisible32));
        if constexpr (kField) clearBits |= _mm256_movemask_pd(freeOk);
        __m256d adv = live;
        // Every live ray's sample cleared by (a) or (b): all of them go on, and the HU (eight
        // voxel reads and the class lookup per ray) is not needed. Counted over 30 frames at
        // 256x256, every live ray of the register was in an invisible cell in 59% of LEAP's
        // steps on the colon phantom and 53% on the pipe (its rays start among the invisible
        // cells before the wall, where 73% and 74% of its approach samples lie), and in the field
        // or an invisible cell in 67% and 72% of DFB's. Measured (minimum of alternating runs,
        // frames 0:30): colon 256x256 1 thread DFB 26.12 -> 22.04 ms, LEAP 22.47 -> 20.95; pipe
        // 32.33 -> 26.09 and 26.90 -> 23.88; colon 512x512 2 threads 53.36 -> 41.53 and 44.63 ->
        // 39.18; ORACLE, which has no approach, +1.3%, -5.6% and -0.3% in the same runs (the
        // machine's drift). The same decisions either way: the images and counters are bit for
        // bit the same.
        if ((clearBits & liveBits) != liveBits) {
            const __m256d invisible = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(invisible32));
            // Accum::noteVisible for every live ray in a visible cell (only this branch can see
            // one: neither (a) nor (b) clears a sample in a visible cell), before any of them is
            // passed over by (c) or stops. No ray here has hit yet (approach8 composites nothing).
            if constexpr (kPassages) {
                const __m256d vis = _mm256_andnot_pd(invisible, live);
                const __m256d seen = _mm256_cmp_pd(G.visK, zero, _CMP_GE_OQ);
                const __m256d gapped = _mm256_cmp_pd(K, _mm256_add_pd(G.visK, one), _CMP_GT_OQ);
                G.passage = _mm256_or_pd(G.passage, _mm256_and_pd(vis, _mm256_and_pd(seen, gapped)));
                const __m256d first = _mm256_andnot_pd(seen, vis);
                G.visCell = _mm256_blendv_pd(G.visCell, _mm256_cvtepi32_pd(base), first);
                G.visK0 = _mm256_blendv_pd(G.visK0, K, first);
                G.visK = _mm256_blendv_pd(G.visK, K, vis);
            }
            __m128 f[3];
            const __m128 hu = L.hu(p, xi, cell, base, f);
            const __m128i h = _mm_sub_epi32(_mm_cvttps_epi32(_mm_floor_ps(hu)), minH);
            const __m128i cls = _mm_and_si128(gather4<1>(classes, h), low8);
            const __m256d zeroClass = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_cmpeq_epi32(cls, _mm_setzero_si128())));
            adv = _mm256_and_pd(live, _mm256_or_pd(freeOk, _mm256_or_pd(invisible, zeroClass)));
            if (_mm256_movemask_pd(adv) == 0) {
                // Every live ray stops here (march resumes at this very sample): hand over what was
                // computed for it, once per group.
                for (int q = 0; q < 3; ++q) {
                    _mm_store_si128(reinterpret_cast<__m128i*>(G.cell[q]), _mm256_cvttpd_epi32(cell[q]));
                    _mm_store_ps(G.f[q], f[q]);
                }
                _mm_store_si128(reinterpret_cast<__m128i*>(G.base), base);
                _mm_store_ps(G.hu, hu);
                G.stopped = liveBits;
                return false;
            }
        }
        // A field jump (floor(free / step), at least 1, at most to the end) where the field
        // proves the sample empty, else one step past the empty sample.
        if constexpr (kField) {
            const __m256d jump = _mm256_max_pd(_mm256_floor_pd(_mm256_min_pd(_mm256_mul_pd(free, invS), _mm256_sub_pd(KE, K))), one);
            const __m256d dk = _mm256_blendv_pd(one, jump, freeOk);
            G.K = _mm256_add_pd(K, _mm256_and_pd(adv, dk));
            G.samples = _mm256_add_pd(G.samples, _mm256_and_pd(adv, one));
            G.jumps = _mm256_add_pd(G.jumps, _mm256_and_pd(_mm256_and_pd(adv, freeOk), _mm256_and_pd(_mm256_cmp_pd(dk, two, _CMP_GE_OQ), one)));
        } else {
            // Without the field every step that goes on is one sample: the samples passed over
            // are the rise in k (counted once at the end), and there are no jumps.
            G.K = _mm256_add_pd(K, _mm256_and_pd(adv, one));
        }
        return true;
    };
    auto run = [&]<bool kField, bool kPassages>() __attribute__((target("avx2"), always_inline)) {
        for (bool any = true; any;) {
            any = false;
            for (Group& G : grp)
                if (G.active) any |= (G.active = stepGroup.template operator()<kField, kPassages>(G));
        }
    };
    if (recordPassages) {
        if (useField) run.template operator()<true, true>();
        else run.template operator()<false, true>();
    } else {
        if (useField) run.template operator()<true, false>();
        else run.template operator()<false, false>();
    }
    for (int gI = 0; gI < kGroups; ++gI) {
        alignas(32) double ks[4], ss[4], js[4];
        _mm256_store_pd(ks, grp[gI].K);
        _mm256_store_pd(ss, useField ? grp[gI].samples : _mm256_sub_pd(grp[gI].K, grp[gI].K0));
        _mm256_store_pd(js, grp[gI].jumps);
        if (recordPassages) {
            alignas(32) double vc[4], vk[4], vk0[4];
            _mm256_store_pd(vc, grp[gI].visCell);
            _mm256_store_pd(vk, grp[gI].visK);
            _mm256_store_pd(vk0, grp[gI].visK0);
            const int passed = _mm256_movemask_pd(grp[gI].passage);
            for (int r = 0; r < 4; ++r) {
                acc[4 * gI + r].visCell = static_cast<std::int64_t>(vc[r]);
                acc[4 * gI + r].visK = static_cast<std::int64_t>(vk[r]);
                acc[4 * gI + r].visK0 = static_cast<std::int64_t>(vk0[r]);
                acc[4 * gI + r].passage = (passed >> r) & 1;
            }
        }
        for (int r = 0; r < 4; ++r) {
            k[4 * gI + r] = static_cast<std::int64_t>(ks[r]);
            acc[4 * gI + r].samples += static_cast<std::uint64_t>(ss[r]);
            acc[4 * gI + r].jumps += static_cast<std::uint64_t>(js[r]);
            ApproachStop& st = stop[4 * gI + r];
            st.valid = (grp[gI].stopped >> r) & 1;
            if (st.valid) {
                st.s.i = grp[gI].cell[0][r];
                st.s.j = grp[gI].cell[1][r];
                st.s.k = grp[gI].cell[2][r];
                st.s.fx = grp[gI].f[0][r];
                st.s.fy = grp[gI].f[1][r];
                st.s.fz = grp[gI].f[2][r];
                st.s.base = static_cast<std::size_t>(static_cast<unsigned>(grp[gI].base[r]));
                st.hu = grp[gI].hu[r];
            }
        }
    }
}

// makeRay for four pixels at once. Every operation is makeRay's own, in its order, in double
// (AVX2 has the same correctly rounded add, multiply, divide and square root; contraction is off
// for this file, so no multiply and add are fused): the direction ((F + a R) - b U, normalised
// by glm's v * (1 / sqrt((vx vx + vy vy) + vz vz))), 1/d, the slab clipping (0 - o, not -o, which
// differs at o = +0; std::max(tNear, t) and std::min(tFar, t) as max_pd(t, tNear) and
// min_pd(t, tFar), which return their second operand exactly where std::max and std::min return
// their first: when neither is greater, NaN included), and the last sample (floor of the
// quotient, then down while past tFar). A ray that misses keeps t0 = 0 and kEnd = 0, as
// makeRay's. A group with a direction component exactly 0 (makeRay's branch for an axis the ray
// runs parallel to) is left to makeRay. Sanitizer builds compare every ray with makeRay's, bit for
// bit (VCNAV_CHECK_REUSED_VALUES).
__attribute__((target("avx2"))) void Renderer::Impl::makeRays4(const FrameCtx& c, const int* px, const int* py, int m,
                                                                 Ray* out) const {
    alignas(32) double a4[4], b4[4];
    for (int r = 0; r < 4; ++r) {
        const int q = r < m ? r : 0; // unused lanes repeat the first ray
        a4[r] = c.colA[px[q]];
        b4[r] = c.rowB[py[q]];
    }
    const __m256d A = _mm256_load_pd(a4), B = _mm256_load_pd(b4);
    __m256d v[3];
    for (int q = 0; q < 3; ++q)
        v[q] = _mm256_sub_pd(_mm256_add_pd(_mm256_set1_pd(c.F[q]), _mm256_mul_pd(A, _mm256_set1_pd(c.R[q]))),
                             _mm256_mul_pd(B, _mm256_set1_pd(c.U[q])));
    const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
    const __m256d len2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(v[0], v[0]), _mm256_mul_pd(v[1], v[1])),
                                       _mm256_mul_pd(v[2], v[2]));
    const __m256d inv = _mm256_div_pd(one, _mm256_sqrt_pd(len2));
    __m256d d[3], invD[3];
    int zeroBits = 0;
    for (int q = 0; q < 3; ++q) {
        d[q] = _mm256_mul_pd(v[q], inv);
        invD[q] = _mm256_div_pd(one, d[q]);
        zeroBits |= _mm256_movemask_pd(_mm256_cmp_pd(d[q], zero, _CMP_EQ_OQ));
    }
    if (zeroBits & ((1 << m) - 1)) {
        for (int r = 0; r < m; ++r) out[r] = makeRay(c, px[r], py[r]);
        return;
    }
    __m256d tNear = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    __m256d tFar = _mm256_set1_pd(std::numeric_limits<double>::infinity());
    for (int q = 0; q < 3; ++q) {
        const __m256d o = _mm256_set1_pd(c.eye[q]);
        const __m256d ta = _mm256_mul_pd(_mm256_sub_pd(zero, o), invD[q]);
        const __m256d tb = _mm256_mul_pd(_mm256_sub_pd(_mm256_set1_pd(extent[q]), o), invD[q]);
        const __m256d swap = _mm256_cmp_pd(ta, tb, _CMP_GT_OQ); // if (ta > tb) std::swap(ta, tb)
        const __m256d lo = _mm256_blendv_pd(ta, tb, swap), hi = _mm256_blendv_pd(tb, ta, swap);
        tNear = _mm256_max_pd(lo, tNear);
        tFar = _mm256_min_pd(hi, tFar);
    }
    const __m256d t0 = _mm256_max_pd(tNear, zero); // std::max(0.0, tNear)
    const __m256d hit = _mm256_cmp_pd(t0, tFar, _CMP_LE_OQ);
    const __m256d step = _mm256_set1_pd(c.step);
    __m256d last = _mm256_floor_pd(_mm256_div_pd(_mm256_sub_pd(tFar, t0), step));
    for (;;) {
        const __m256d back = _mm256_and_pd(
            hit, _mm256_and_pd(_mm256_cmp_pd(last, zero, _CMP_GT_OQ),
                               _mm256_cmp_pd(_mm256_add_pd(t0, _mm256_mul_pd(last, step)), tFar, _CMP_GT_OQ)));
        if (_mm256_movemask_pd(back) == 0) break;
        last = _mm256_sub_pd(last, _mm256_and_pd(back, one));
    }
    alignas(32) double dd[3][4], id[3][4], t0s[4], lasts[4];
    for (int q = 0; q < 3; ++q) {
        _mm256_store_pd(dd[q], d[q]);
        _mm256_store_pd(id[q], invD[q]);
    }
    _mm256_store_pd(t0s, t0);
    _mm256_store_pd(lasts, last);
    const int hits = _mm256_movemask_pd(hit);
    for (int r = 0; r < m; ++r) {
        Ray& ray = out[r];
        ray.o = c.eye;
        ray.d = glm::dvec3(dd[0][r], dd[1][r], dd[2][r]);
        ray.invD = glm::dvec3(id[0][r], id[1][r], id[2][r]);
        const bool h = (hits >> r) & 1;
        ray.t0 = h ? t0s[r] : 0.0;
        ray.kEnd = h ? static_cast<std::int64_t>(lasts[r]) + 1 : 0;
#ifdef VCNAV_CHECK_REUSED_VALUES
        const Ray ref = makeRay(c, px[r], py[r]);
        auto same = [](double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); };
        bool ok = ref.kEnd == ray.kEnd && same(ref.t0, ray.t0);
        for (int q = 0; q < 3; ++q) ok = ok && same(ref.o[q], ray.o[q]) && same(ref.d[q], ray.d[q]) && same(ref.invD[q], ray.invD[q]);
        if (!ok) {
            std::fprintf(stderr, "makeRays4 made a ray that makeRay does not\n");
            std::abort();
        }
#endif
    }
}

// ORACLE's timed pass, four rays to a register (RenderSettings::simd): each ray's recorded
// samples (the k of every sample with opacity > 0 that PRC visits) evaluated as visit()
// evaluates them, operation for operation: the position, cell and fractions as approach8
// computes them (locate()'s), huAt's HU, alphaOf's opacity, the gradient by gradientAt itself
// (per ray), and shadeComposite's light and compositing in the same float operations in the same
// order (no fused multiply-add: engine/CMakeLists.txt); each ray stops where visit's loop stops
// it (its list's end or early termination). So the image, depth, cells and counters are
// visit's, bit for bit (tests/engine/test_renderer.cpp compares it with RenderSettings::simd
// off and with PRC). Measured against the scalar loop, three alternating rounds each, 256x256,
// 1 thread, frames 0:30, ORACLE's time over VTK's frame by frame: colon 0.276-0.288 -> 0.212-0.220,
// pipe 0.266-0.281 -> 0.230-0.250 (docs/bench/experiments.md sec. 24). The same code after
// DFB's and LEAP's approach (a ray leaving the register for march at its first sample of
// opacity 0 or in an invisible cell) took LEAP/VTK from 0.386-0.416 to 0.380-0.385 on the colon
// and from 0.378-0.386 to 0.391-0.408 on the pipe: no gain, so DFB and LEAP keep march.
__attribute__((target("avx2"))) void Renderer::Impl::oracle4(const FrameCtx& c, const Ray* rays, const std::int32_t* ks,
                                                               const std::uint32_t* begin, const std::uint32_t* count,
                                                               Accum* acc, int m) const {
    std::uint32_t it[4] = {};
    int live = 0;
    for (int r = 0; r < m; ++r)
        if (count[r] > 0) live |= 1 << r;
    const RayLanes RL = rayLanes(rays, m);
    const __m256d Ox = RL.O[0], Oy = RL.O[1], Oz = RL.O[2], Dx = RL.D[0], Dy = RL.D[1], Dz = RL.D[2], T0 = RL.T0;
    // shadeComposite's float(d): the same conversion lane for lane.
    const __m128 DFx = _mm256_cvtpd_ps(Dx), DFy = _mm256_cvtpd_ps(Dy), DFz = _mm256_cvtpd_ps(Dz);
    const __m256d step = _mm256_set1_pd(c.step);
    const Lanes L = lanesOf(*this);
    const __m128 oneF = _mm_set1_ps(1.0f), zeroF = _mm_setzero_ps(), signMask = _mm_set1_ps(-0.0f);
    const __m128 et = _mm_set1_ps(c.et), cueInv2 = _mm_set1_ps(c.cueInv2);
    __m128 R = zeroF, G = zeroF, B = zeroF, A = zeroF; // every Accum starts empty
    std::int64_t kk[4] = {};
    while (live != 0) {
        alignas(32) double kd[4] = {};
        for (int r = 0; r < 4; ++r)
            if ((live >> r) & 1) {
                kk[r] = ks[begin[r] + it[r]];
                kd[r] = static_cast<double>(kk[r]);
            }
        // The sample: t = t0 + k*step, p = o + t*d, locate()'s cell and fractions, huAt's HU.
        const __m256d t = _mm256_add_pd(T0, _mm256_mul_pd(_mm256_load_pd(kd), step));
        const __m256d p[3] = {_mm256_add_pd(Ox, _mm256_mul_pd(t, Dx)), _mm256_add_pd(Oy, _mm256_mul_pd(t, Dy)),
                              _mm256_add_pd(Oz, _mm256_mul_pd(t, Dz))};
        __m256d xi[3], cell[3];
        __m128 f[3];
        L.cells(p, xi, cell);
        const __m128i base = L.base(cell);
        const __m128 hu = L.hu(p, xi, cell, base, f);
        Sample smp[4];
        {
            alignas(16) int ci[3][4], bi[4];
            alignas(16) float fi[3][4];
            for (int q = 0; q < 3; ++q) {
                _mm_store_si128(reinterpret_cast<__m128i*>(ci[q]), _mm256_cvttpd_epi32(cell[q]));
                _mm_store_ps(fi[q], f[q]);
            }
            _mm_store_si128(reinterpret_cast<__m128i*>(bi), base);
            for (int r = 0; r < 4; ++r) {
                smp[r].i = ci[0][r];
                smp[r].j = ci[1][r];
                smp[r].k = ci[2][r];
                smp[r].fx = fi[0][r];
                smp[r].fy = fi[1][r];
                smp[r].fz = fi[2][r];
                smp[r].base = static_cast<std::size_t>(static_cast<unsigned>(bi[r]));
            }
        }
        alignas(16) float huA[4], wA[4], aA[4];
        _mm_store_ps(huA, hu);
        alignas(32) double tA[4];
        _mm256_store_pd(tA, t);
#ifdef VCNAV_CHECK_REUSED_VALUES
        // Sanitizer builds: every live ray's sample is the one locate() and huAt() give.
        for (int r = 0; r < 4; ++r) {
            if (!((live >> r) & 1)) continue;
            ApproachStop st;
            st.s = smp[r];
            st.hu = huA[r];
            checkApproachStop(rays[r].o + tA[r] * rays[r].d, st);
        }
#endif
        // The gradient, the opacity (alphaOf itself) and the bookkeeping per ray, as visit has them;
        // the light and compositing in the register.
        alignas(16) float gx[4] = {}, gy[4] = {}, gz[4] = {}, tfl[4] = {}, cr0[4] = {}, cr1[4] = {}, cg0[4] = {},
                          cg1[4] = {}, cb0[4] = {}, cb1[4] = {};
        for (int r = 0; r < 4; ++r) {
            aA[r] = 0.0f;
            wA[r] = 0.0f;
            if (!((live >> r) & 1)) continue;
            int h = 0;
            aA[r] = alphaOf(huA[r], h, wA[r]);
            const std::size_t hh = static_cast<std::size_t>(h);
            Accum& a = acc[r];
            ++a.samples;
            if (a.cell < 0) {
                a.cell = static_cast<std::int64_t>(smp[r].base);
                a.depth = static_cast<float>(tA[r]);
                a.firstK = kk[r];
            }
            ++a.shaded;
            float g[3];
            gradientAt(smp[r], g);
            gx[r] = g[0];
            gy[r] = g[1];
            gz[r] = g[2];
            tfl[r] = static_cast<float>(tA[r]);
            cr0[r] = lutR[hh];
            cr1[r] = lutR[hh + 1];
            cg0[r] = lutG[hh];
            cg1[r] = lutG[hh + 1];
            cb0[r] = lutB[hh];
            cb1[r] = lutB[hh + 1];
        }
        const __m128 Gx = _mm_load_ps(gx), Gy = _mm_load_ps(gy), Gz = _mm_load_ps(gz);
        const __m128 len2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(Gx, Gx), _mm_mul_ps(Gy, Gy)), _mm_mul_ps(Gz, Gz));
        const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(Gx, DFx), _mm_mul_ps(Gy, DFy)), _mm_mul_ps(Gz, DFz));
        // std::min(1.0f, q) is (q < 1) ? q : 1, which is _mm_min_ps(q, 1) (NaN included); len2 == 0: 1.
        const __m128 q = _mm_min_ps(_mm_div_ps(_mm_andnot_ps(signMask, dot), _mm_sqrt_ps(len2)), oneF);
        const __m128 ndl = _mm_blendv_ps(oneF, q, _mm_cmpgt_ps(len2, zeroF));
        const __m128 n2 = _mm_mul_ps(ndl, ndl), n4 = _mm_mul_ps(n2, n2), n8 = _mm_mul_ps(n4, n4), n16 = _mm_mul_ps(n8, n8);
        const __m128 spec = _mm_mul_ps(n16, n4);
        const __m128 T = _mm_load_ps(tfl);
        const __m128 cue = _mm_div_ps(oneF, _mm_add_ps(oneF, _mm_mul_ps(_mm_mul_ps(T, T), cueInv2)));
        const __m128 w = _mm_load_ps(wA);
        const __m128 cr = Lanes::lerp(_mm_load_ps(cr0), _mm_load_ps(cr1), w);
        const __m128 cg = Lanes::lerp(_mm_load_ps(cg0), _mm_load_ps(cg1), w);
        const __m128 cb = Lanes::lerp(_mm_load_ps(cb0), _mm_load_ps(cb1), w);
        const __m128 lit = _mm_mul_ps(_mm_add_ps(_mm_set1_ps(0.15f), _mm_mul_ps(_mm_set1_ps(0.85f), ndl)), cue);
        const __m128 sp = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(0.25f), spec), cue);
        const __m128 wgt = _mm_mul_ps(_mm_sub_ps(oneF, A), _mm_load_ps(aA));
        const __m128 mask = _mm_castsi128_ps(_mm_setr_epi32(live & 1 ? -1 : 0, live & 2 ? -1 : 0, live & 4 ? -1 : 0, live & 8 ? -1 : 0));
        R = _mm_blendv_ps(R, _mm_add_ps(R, _mm_mul_ps(wgt, _mm_add_ps(_mm_mul_ps(cr, lit), sp))), mask);
        G = _mm_blendv_ps(G, _mm_add_ps(G, _mm_mul_ps(wgt, _mm_add_ps(_mm_mul_ps(cg, lit), sp))), mask);
        B = _mm_blendv_ps(B, _mm_add_ps(B, _mm_mul_ps(wgt, _mm_add_ps(_mm_mul_ps(cb, lit), sp))), mask);
        A = _mm_blendv_ps(A, _mm_add_ps(A, wgt), mask);
        const int terminated = _mm_movemask_ps(_mm_cmpge_ps(A, et)) & live;
        for (int r = 0; r < 4; ++r)
            if (((live >> r) & 1) && (((terminated >> r) & 1) || ++it[r] >= count[r])) live &= ~(1 << r);
    }
    alignas(16) float rr[4], gg[4], bb[4], aa[4];
    _mm_store_ps(rr, R);
    _mm_store_ps(gg, G);
    _mm_store_ps(bb, B);
    _mm_store_ps(aa, A);
    for (int r = 0; r < m; ++r) {
        acc[r].r = rr[r];
        acc[r].g = gg[r];
        acc[r].b = bb[r];
        acc[r].a = aa[r];
    }
}
#else
void Renderer::Impl::approach8(const FrameCtx&, const Ray*, std::int64_t*, Accum*, bool, ApproachStop*) const {}
void Renderer::Impl::makeRays4(const FrameCtx& c, const int* px, const int* py, int m, Ray* out) const {
    for (int r = 0; r < m; ++r) out[r] = makeRay(c, px[r], py[r]);
}
void Renderer::Impl::oracle4(const FrameCtx&, const Ray*, const std::int32_t*, const std::uint32_t*, const std::uint32_t*,
                             Accum*, int) const {}
#endif

} // namespace vcnav
