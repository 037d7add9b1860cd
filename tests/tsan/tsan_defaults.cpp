// ThreadSanitizer's options for the stage 4 tests, and the OpenMP team they run with, built into
// the executables so that a test run by hand checks what ctest checks.
//
// LLVM's OpenMP runtime is not instrumented. Its barriers, reductions and task queues reach
// ThreadSanitizer through Archer (libarcher, linked into the tests: the runtime finds its
// ompt_start_tool in the address space). ignore_noninstrumented_modules makes the interceptors
// (memset, free, pthread_mutex_*) that an uninstrumented library calls ignore those accesses:
// without it the runtime's work on its own buffers (the dynamic schedule's dispatch buffers,
// thread descriptors) reads as races between its threads. Its cost is a blind spot: Debian's
// libstdc++ is not instrumented either, so what its out-of-line code does to memory (a
// std::string's reallocation, std::filesystem internals) is not checked; what vcnav's code and
// the library's inline code (most of the containers, std::atomic) do is.
#include <cstdlib>

extern "C" const char* __tsan_default_options() {
    return "halt_on_error=1:abort_on_error=0:ignore_noninstrumented_modules=1:second_deadlock_stack=1";
}

namespace {
// Before main, so before the OpenMP runtime reads its environment (at the first parallel
// region): three threads, so that the loops that take the default team (the preprocessing's)
// run on more than one thread on any machine; and the variable Archer checks (it warns when
// TSAN_OPTIONS lacks ignore_noninstrumented_modules, which the defaults above already set).
// A value the caller set wins.
const int kEnvironment = [] {
    ::setenv("OMP_NUM_THREADS", "3", 0);
    ::setenv("TSAN_OPTIONS", "ignore_noninstrumented_modules=1", 0);
    return 0;
}();
} // namespace
