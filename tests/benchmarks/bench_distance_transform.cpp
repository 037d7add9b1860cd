// Distance transform benchmark: vcnav's exact separable EDT against ITK's
// SignedMaurerDistanceMapImageFilter on the same mask, in the same run, with the same number of
// threads. Plain timing main (best of N repetitions), so the numbers need no extra library.
//
//   bench_distance_transform [--dims 512,512,411] [--spacing 0.7,0.7,1.0] [--threads 2] [--reps 3]
//
// The mask is a CT-colonography-like "non-empty" set: an elliptic body with a curved air tube
// (the colon) and two air blobs (lungs) carved out, plus scattered small air bubbles; the
// distance is taken to the non-empty voxels, as for the render field.
#include "vcnav/engine/distance_transform.hpp"

#include <itkImage.h>
#include <itkImportImageFilter.h>
#include <itkMultiThreaderBase.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

using namespace vcnav;

namespace {

Mask makeMask(std::array<int, 3> dims, glm::dvec3 sp) {
    Mask m(Grid::uniform(dims, sp));
    const double cx = dims[0] * 0.5, cy = dims[1] * 0.5;
    std::mt19937 rng(5);
    std::vector<glm::dvec3> bubbles(2000);
    for (auto& b : bubbles)
        b = {std::uniform_real_distribution<double>(0, dims[0])(rng), std::uniform_real_distribution<double>(0, dims[1])(rng),
             std::uniform_real_distribution<double>(0, dims[2])(rng)};
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < dims[2]; ++k)
        for (int j = 0; j < dims[1]; ++j)
            for (int i = 0; i < dims[0]; ++i) {
                const double ex = (i - cx) / (0.45 * dims[0]), ey = (j - cy) / (0.35 * dims[1]);
                bool feature = ex * ex + ey * ey < 1.0; // body
                const double t = static_cast<double>(k) / dims[2];
                const double tx = cx + 0.25 * dims[0] * std::cos(6.0 * t), ty = cy + 0.15 * dims[1] * std::sin(6.0 * t);
                const double r2 = (i - tx) * (i - tx) + (j - ty) * (j - ty);
                if (r2 < 25.0 * 25.0) feature = false; // colon lumen
                if (t > 0.75) {
                    for (double side : {-1.0, 1.0}) {
                        const double lx = (i - cx - side * 0.2 * dims[0]) / (0.15 * dims[0]),
                                     ly = (j - cy) / (0.25 * dims[1]), lz = (t - 1.0) / 0.25;
                        if (lx * lx + ly * ly + lz * lz < 1.0) feature = false; // lungs
                    }
                }
                m.at(i, j, k) = feature ? 1 : 0;
            }
    for (const auto& b : bubbles) // small air bubbles
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    const int i = static_cast<int>(b.x) + di, j = static_cast<int>(b.y) + dj, k = static_cast<int>(b.z) + dk;
                    if (i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2]) m.at(i, j, k) = 0;
                }
    return m;
}

using ItkMask = itk::Image<unsigned char, 3>;
using ItkField = itk::Image<float, 3>;

ItkMask::Pointer toItk(const Mask& m) {
    auto img = ItkMask::New();
    ItkMask::RegionType region;
    ItkMask::SizeType size;
    for (int a = 0; a < 3; ++a) size[static_cast<unsigned>(a)] = static_cast<itk::SizeValueType>(m.grid().dim(a));
    region.SetSize(size);
    img->SetRegions(region);
    ItkMask::SpacingType sp;
    for (int a = 0; a < 3; ++a) sp[static_cast<unsigned>(a)] = m.grid().spacing(a);
    img->SetSpacing(sp);
    img->Allocate();
    std::memcpy(img->GetBufferPointer(), m.data(), m.size());
    return img;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

// CPU time of the process (all threads): on a loaded machine wall time measures the load.
double cpuNow() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

} // namespace

int main(int argc, char** argv) {
    std::array<int, 3> dims{512, 512, 411};
    glm::dvec3 sp(0.7, 0.7, 1.0);
    int threads = 2, reps = 3;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--dims") std::sscanf(argv[i + 1], "%d,%d,%d", &dims[0], &dims[1], &dims[2]);
        else if (a == "--spacing") std::sscanf(argv[i + 1], "%lf,%lf,%lf", &sp.x, &sp.y, &sp.z);
        else if (a == "--threads") threads = std::atoi(argv[i + 1]);
        else if (a == "--reps") reps = std::atoi(argv[i + 1]);
        else {
            std::fprintf(stderr, "unknown option %s\n", argv[i]);
            return 2;
        }
    }
    omp_set_num_threads(threads);
    itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(static_cast<itk::ThreadIdType>(threads));
    itk::MultiThreaderBase::SetGlobalMaximumNumberOfThreads(static_cast<itk::ThreadIdType>(threads));

    const Mask mask = makeMask(dims, sp);
    std::printf("volume %dx%dx%d spacing %.3gx%.3gx%.3g mm, %d threads, best of %d\n", dims[0], dims[1], dims[2], sp.x,
                sp.y, sp.z, threads, reps);

    double best = 1e30, bestCpu = 1e30;
    FloatField ours;
    for (int r = 0; r < reps; ++r) {
        ours = FloatField(); // free first: each repetition allocates (and faults in) its output
        const double c0 = cpuNow();
        const auto t0 = std::chrono::steady_clock::now();
        ours = distanceTransform(mask);
        best = std::min(best, seconds(t0, std::chrono::steady_clock::now()));
        bestCpu = std::min(bestCpu, cpuNow() - c0);
    }

    const ItkMask::Pointer img = toItk(mask);
    using Filter = itk::SignedMaurerDistanceMapImageFilter<ItkMask, ItkField>;
    double bestItk = 1e30, bestItkCpu = 1e30;
    ItkField::Pointer ref;
    for (int r = 0; r < reps; ++r) {
        ref = nullptr;
        auto f = Filter::New();
        f->SetInput(img);
        f->SetUseImageSpacing(true);
        f->SetSquaredDistance(false);
        f->SetInsideIsPositive(false);
        f->SetBackgroundValue(0);
        f->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(threads));
        const double c0 = cpuNow();
        const auto t0 = std::chrono::steady_clock::now();
        f->Update();
        bestItk = std::min(bestItk, seconds(t0, std::chrono::steady_clock::now()));
        bestItkCpu = std::min(bestItkCpu, cpuNow() - c0);
        ref = f->GetOutput();
    }

    // Same field? Outside the feature set Maurer's value is the distance to the nearest feature
    // voxel, inside it is negative (ours is 0 there).
    // Maurer with float output computes in float (its parabola intersections cancel badly), so
    // it is off by up to ~1e-5 relative; with double output it agrees with ours to ~2e-7
    // (tests/itkref checks that). The timing uses float output, what a user would pick.
    double maxDiff = 0.0, maxAbs = 0.0;
    const float* rp = ref->GetBufferPointer();
    for (std::size_t i = 0; i < ours.size(); ++i) {
        const double r = static_cast<double>(std::max(0.0f, rp[i]));
        const double a = std::abs(r - static_cast<double>(ours.values()[i]));
        maxAbs = std::max(maxAbs, a);
        maxDiff = std::max(maxDiff, a / std::max(1.0, r));
    }
    std::printf("vcnav EDT      %.3f s wall  %.3f s CPU\nITK Maurer     %.3f s wall  %.3f s CPU\n"
                "ratio          %.2fx faster (wall), %.2fx (CPU)\nmax diff       %.2e mm (relative %.2e)\n",
                best, bestCpu, bestItk, bestItkCpu, bestItk / best, bestItkCpu / bestCpu, maxAbs, maxDiff);
    return maxDiff < 1e-4 ? 0 : 1;
}
