// Whole-preprocess benchmark on a synthetic CT colonography (no data files needed):
//
//   bench_preprocess [--dims 512,512,430] [--spacing 0.7,0.7,1.0] [--threads 2] [--no-fluid] [--full-result]
//
// By default the preprocess runs as vcnav-cli preprocess runs it (the result keeps no empty mask
// and releases the navigation field after the centerline); --full-result keeps both (the
// library's defaults, what the GUI and fly use).
//
// The volume: an elliptic body (soft tissue +40 HU, fat -100 HU) in air, a colon of radius
// 18-24 mm with haustral narrowing along a rectum -> sigmoid -> descending -> transverse ->
// ascending -> caecum course, a pool of tagged fluid (+500 HU) in the descending colon, lung
// bases (-860 HU) at the top, CT noise (sigma 20 HU). Peak memory is the process's maximum
// resident set (getrusage), reported against the int16 volume's size.
#include "vcnav/engine/preprocess.hpp"

#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

using namespace vcnav;

namespace {

glm::dvec3 catmullRom(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3, double t) {
    const double t2 = t * t, t3 = t2 * t;
    return 0.5 * ((2.0 * p1) + (-p0 + p2) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3);
}

Volume makeCtc(std::array<int, 3> dims, glm::dvec3 sp, bool fluid) {
    const Grid g = Grid::uniform(dims, sp);
    const glm::dvec3 c = g.extent() * 0.5;
    const double sx = g.extent().x / 358.0, sz = g.extent().z / 430.0; // scale the course to the volume
    const std::vector<glm::dvec3> key = {
        {0, 60, -190}, {0, 50, -130}, {40, 10, -100}, {100, 20, -80}, {110, 20, 20}, {108, 15, 90}, {95, 0, 135},
        {40, -50, 110}, {-40, -50, 110}, {-95, 0, 130}, {-108, 15, 70}, {-108, 20, -20}, {-100, 20, -70}, {-95, 20, -90}};
    std::vector<glm::dvec3> axis;
    for (std::size_t i = 0; i + 1 < key.size(); ++i) {
        const glm::dvec3 p0 = key[i ? i - 1 : 0], p1 = key[i], p2 = key[i + 1], p3 = key[std::min(key.size() - 1, i + 2)];
        const int n = static_cast<int>(glm::length(p2 - p1));
        for (int s = 0; s < n; ++s) {
            glm::dvec3 p = catmullRom(p0, p1, p2, p3, static_cast<double>(s) / n);
            axis.push_back(c + glm::dvec3(p.x * sx, p.y * sx, p.z * sz));
        }
    }
    Mask tube(g, 0);
    Mask pool(g, 0);
    for (std::size_t s = 0; s < axis.size(); ++s) {
        const double r = 21.0 + 3.0 * std::sin(s * 0.05) - 4.0 * std::pow(std::abs(std::sin(s * 0.157)), 8.0); // folds
        const glm::dvec3 lo = g.localToIndex(axis[s] - glm::dvec3(r)), hi = g.localToIndex(axis[s] + glm::dvec3(r));
        const bool inPool = fluid && s > axis.size() * 0.2 && s < axis.size() * 0.35;
        for (int k = std::max(0, int(lo.z)); k <= std::min(dims[2] - 1, int(hi.z) + 1); ++k)
            for (int j = std::max(0, int(lo.y)); j <= std::min(dims[1] - 1, int(hi.y) + 1); ++j)
                for (int i = std::max(0, int(lo.x)); i <= std::min(dims[0] - 1, int(hi.x) + 1); ++i) {
                    const glm::dvec3 p(i * sp.x, j * sp.y, k * sp.z);
                    if (glm::length(p - axis[s]) >= r) continue;
                    tube.at(i, j, k) = 1;
                    if (inPool && p.y > axis[s].y + 6.0) pool.at(i, j, k) = 1;
                }
    }
    Volume v(g, -1000);
#pragma omp parallel
    {
        std::mt19937 rng(static_cast<unsigned>(1 + omp_get_thread_num()));
        std::normal_distribution<double> noise(0.0, 20.0);
#pragma omp for schedule(static)
        for (int k = 0; k < dims[2]; ++k)
            for (int j = 0; j < dims[1]; ++j)
                for (int i = 0; i < dims[0]; ++i) {
                    const glm::dvec3 p = glm::dvec3(i * sp.x, j * sp.y, k * sp.z) - c;
                    const double ex = p.x / (0.45 * g.extent().x), ey = p.y / (0.34 * g.extent().y);
                    const double e = ex * ex + ey * ey;
                    double hu = -1000.0;
                    if (e < 1.0) hu = e > 0.8 ? -100.0 : 40.0; // subcutaneous fat, then tissue
                    if (e < 1.0 && pool.at(i, j, k)) hu = 500.0;
                    else if (e < 1.0 && tube.at(i, j, k)) hu = -1000.0;
                    for (double side : {-1.0, 1.0}) {
                        const glm::dvec3 q = (p - glm::dvec3(side * 0.22 * g.extent().x, 0.0, 0.5 * g.extent().z)) /
                                             glm::dvec3(0.17 * g.extent().x, 0.25 * g.extent().y, 0.16 * g.extent().z);
                        if (glm::dot(q, q) < 1.0 && e < 0.8) hu = -860.0;
                    }
                    v.at(i, j, k) = static_cast<std::int16_t>(std::lround(hu + noise(rng)));
                }
    }
    return v;
}

double rssMiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;
}

} // namespace

int main(int argc, char** argv) {
    std::array<int, 3> dims{512, 512, 430};
    glm::dvec3 sp(0.7, 0.7, 1.0);
    int threads = 2;
    bool fluid = true;
    bool fullResult = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--no-fluid") fluid = false;
        else if (a == "--full-result") fullResult = true;
        else if (a == "--dims" && i + 1 < argc) std::sscanf(argv[++i], "%d,%d,%d", &dims[0], &dims[1], &dims[2]);
        else if (a == "--spacing" && i + 1 < argc) std::sscanf(argv[++i], "%lf,%lf,%lf", &sp.x, &sp.y, &sp.z);
        else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
        else {
            std::fprintf(stderr, "unknown option %s\n", a.c_str());
            return 2;
        }
    }
    omp_set_num_threads(threads);
    Volume ct = makeCtc(dims, sp, fluid);
    const double volMiB = static_cast<double>(ct.size() * 2) / (1 << 20);
    const double genRss = rssMiB();
    std::printf("synthetic CTC %dx%dx%d, %.2gx%.2gx%.2g mm, %d threads; int16 volume %.0f MiB; RSS after generation %.0f MiB\n",
                dims[0], dims[1], dims[2], sp.x, sp.y, sp.z, threads, volMiB, genRss);
    const auto t0 = std::chrono::steady_clock::now();
    std::printf("result: %s\n", fullResult ? "full (library defaults: empty mask and navigation field kept)"
                                            : "as vcnav-cli preprocess (no empty mask, navigation field released)");
    PreprocessOptions opts;
    opts.keepEmptyMask = fullResult;
    opts.keepNavigationField = fullResult;
    const PreprocessResult r = preprocess(std::move(ct), opts);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double cpu = 0.0;
    for (const auto& t : r.timings) {
        const double peak = static_cast<double>(t.peakMemoryBytesAfter) / (1 << 20);
        std::printf("  %-18s %.3f s wall  %.3f s CPU  peak after %5.0f MiB = %.2fx\n", t.stage.c_str(), t.seconds,
                    t.cpuSeconds, peak, peak / volMiB);
        cpu += t.cpuSeconds;
    }
    std::printf("preprocess CPU     %.3f s (all threads)\n", cpu);
    std::printf("preprocess total   %.3f s\npeak memory        %.0f MiB = %.2fx the int16 volume\n", total, rssMiB(),
                rssMiB() / volMiB);
    std::printf("lumen %.0f ml in %d component(s), fluid voxels %zu, centerline %.0f mm, min clearance %.2f voxels\n",
                r.lumenVolumeMl, r.lumenComponents, r.fluidVoxels, r.centerlineLengthMm, r.centerlineMinClearanceVoxels);
    for (const auto& n : r.notes) std::printf("note: %s\n", n.c_str());
    return 0;
}
