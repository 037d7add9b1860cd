// DFB's free-space phase for four rays at once (AVX2); the scalar march takes over at the
// wall's shell (Renderer::Impl::dfbTile).
//
// Why: in free space a DFB sample is a chain of dependent steps (position, nearest voxel,
// field read, jump, next position), about 130 instructions on one ray; stepping 2-8 rays in
// turn did not help (docs/bench/experiments.md), four rays in the lanes of one AVX2 register
// do: colon phantom 256x256, 1 thread, DFB/ORACLE 2.45 -> 2.06 in one pair of runs (README).
//
// Exactness. This phase only decides where each ray's scalar march starts; every sample it
// passes over must have opacity 0, and it evaluates nothing else. It uses dfbFree's bound
// (renderer_impl.hpp, steps (1)-(5)) with its own position of the sample: P' = o/s + t*(d/s)
// per axis in voxel units (s the axis spacing, t = t0 + k*step as in every mode), which differs
// from the P that locate() computes from o + t*d by a few ulps of the coordinates (~1e-13 mm),
// the same order as the rounding step (5) already charges to slackMm (>= 1e-3 mm). v is the
// grid point nearest to P' (rounded, clamped into the volume), |P' - v| is computed in double
// from P' itself, D(v) is the same quantised field value, so free = D(v) - |P' - v| - slack is
// the same bound: no visible sample lies within free of the sample. A jump is floor(free/step)
// samples (at least one, at most to the ray's end), as in jumpOf; the 3x3x3 block skip is left
// to the scalar march. A ray stops at its first sample with free <= 0 (or at its end), and the
// scalar march resumes there, so DFB's and LEAP's images are PRC's, bit for bit, with or without
// this phase (tests/engine: DFB with simd on and off against PRC; LEAP with simd on and off).
#include "renderer_impl.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define VCNAV_HAVE_AVX2_PATH 1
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
__attribute__((target("avx2"))) void Renderer::Impl::freeSpace4(const FrameCtx& c, const Ray* rays, std::int64_t* k,
                                                                 Accum* acc) const {
    alignas(32) double rox[4], roy[4], roz[4], dx[4], dy[4], dz[4], t0[4], kd[4], ke[4];
    for (int r = 0; r < 4; ++r) {
        // The ray in index units of the uniform grid: x_i(t) = o_i + t d_i.
        rox[r] = rays[r].o.x * ax[0].inv;
        roy[r] = rays[r].o.y * ax[1].inv;
        roz[r] = rays[r].o.z * ax[2].inv;
        dx[r] = rays[r].d.x * ax[0].inv;
        dy[r] = rays[r].d.y * ax[1].inv;
        dz[r] = rays[r].d.z * ax[2].inv;
        t0[r] = rays[r].t0;
        kd[r] = static_cast<double>(k[r]);
        ke[r] = static_cast<double>(rays[r].kEnd);
    }
    const __m256d Ox = _mm256_load_pd(rox), Oy = _mm256_load_pd(roy), Oz = _mm256_load_pd(roz);
    const __m256d Dx = _mm256_load_pd(dx), Dy = _mm256_load_pd(dy), Dz = _mm256_load_pd(dz);
    const __m256d T0 = _mm256_load_pd(t0), KE = _mm256_load_pd(ke);
    __m256d K = _mm256_load_pd(kd);
    const __m256d step = _mm256_set1_pd(c.step), inv = _mm256_set1_pd(invStep), slack = _mm256_set1_pd(slackMm);
    const __m256d sx = _mm256_set1_pd(ax[0].gap[0]), sy = _mm256_set1_pd(ax[1].gap[0]), sz = _mm256_set1_pd(ax[2].gap[0]);
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0);
    const __m256d mx = _mm256_set1_pd(nx - 1), my = _mm256_set1_pd(ny - 1), mz = _mm256_set1_pd(nz - 1);
    const __m256d NX = _mm256_set1_pd(nx), NY = _mm256_set1_pd(ny);
    const __m256d q32 = _mm256_set1_pd(1.0 / 32.0);
    const __m128i low16 = _mm_set1_epi32(0xFFFF);
    const int* field = reinterpret_cast<const int*>(distQ.data());
    __m256d samples = zero, jumps = zero;
    for (;;) {
        const __m256d live = _mm256_cmp_pd(K, KE, _CMP_LT_OQ);
        if (_mm256_movemask_pd(live) == 0) break;
        const __m256d t = _mm256_add_pd(T0, _mm256_mul_pd(K, step));
        const __m256d x = _mm256_add_pd(Ox, _mm256_mul_pd(t, Dx));
        const __m256d y = _mm256_add_pd(Oy, _mm256_mul_pd(t, Dy));
        const __m256d z = _mm256_add_pd(Oz, _mm256_mul_pd(t, Dz));
        const int rn = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
        const __m256d vx = _mm256_max_pd(zero, _mm256_min_pd(mx, _mm256_round_pd(x, rn)));
        const __m256d vy = _mm256_max_pd(zero, _mm256_min_pd(my, _mm256_round_pd(y, rn)));
        const __m256d vz = _mm256_max_pd(zero, _mm256_min_pd(mz, _mm256_round_pd(z, rn)));
        const __m256d idx = _mm256_add_pd(vx, _mm256_mul_pd(NX, _mm256_add_pd(vy, _mm256_mul_pd(NY, vz))));
        const __m128i q = _mm_and_si128(_mm_i32gather_epi32(field, _mm256_cvttpd_epi32(idx), 2), low16);
        const __m256d ex = _mm256_mul_pd(_mm256_sub_pd(x, vx), sx);
        const __m256d ey = _mm256_mul_pd(_mm256_sub_pd(y, vy), sy);
        const __m256d ez = _mm256_mul_pd(_mm256_sub_pd(z, vz), sz);
        const __m256d off = _mm256_sqrt_pd(
            _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_add_pd(_mm256_mul_pd(ey, ey), _mm256_mul_pd(ez, ez))));
        const __m256d D = _mm256_mul_pd(_mm256_cvtepi32_pd(q), q32);
        const __m256d free = _mm256_sub_pd(_mm256_sub_pd(D, off), slack);
        const __m256d act = _mm256_and_pd(live, _mm256_cmp_pd(free, zero, _CMP_GT_OQ));
        if (_mm256_movemask_pd(act) == 0) break;
        __m256d dk = _mm256_floor_pd(_mm256_min_pd(_mm256_mul_pd(free, inv), _mm256_sub_pd(KE, K)));
        dk = _mm256_max_pd(dk, one);
        K = _mm256_add_pd(K, _mm256_and_pd(act, dk));
        samples = _mm256_add_pd(samples, _mm256_and_pd(act, one));
        jumps = _mm256_add_pd(jumps, _mm256_and_pd(act, _mm256_and_pd(_mm256_cmp_pd(dk, two, _CMP_GE_OQ), one)));
    }
    alignas(32) double ks[4], ss[4], js[4];
    _mm256_store_pd(ks, K);
    _mm256_store_pd(ss, samples);
    _mm256_store_pd(js, jumps);
    for (int r = 0; r < 4; ++r) {
        k[r] = static_cast<std::int64_t>(ks[r]);
        acc[r].samples += static_cast<std::uint64_t>(ss[r]);
        acc[r].jumps += static_cast<std::uint64_t>(js[r]);
    }
}
#else
void Renderer::Impl::freeSpace4(const FrameCtx&, const Ray*, std::int64_t*, Accum*) const {}
#endif

} // namespace vcnav
