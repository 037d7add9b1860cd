// ThreadSanitizer's options and suppressions for the stage 4 tests, built into the executables
// so that a test run by hand checks what ctest checks (ThreadSanitizer calls these at start-up).
//
// LLVM's OpenMP runtime is not instrumented. Its barriers, reductions and task queues reach
// ThreadSanitizer through Archer (libarcher, linked into the tests: OpenMP finds its
// ompt_start_tool in the address space); ignore_noninstrumented_modules drops the runtime's own
// memory accesses. What that leaves are the runtime's calls of intercepted functions (memset,
// free, pthread_mutex_*) on its internal buffers (the dynamic schedule's dispatch buffers, thread
// descriptors), reported as races between the runtime's threads: interceptors called from the
// runtime are ignored. vcnav's code and the C++ library's are checked.
extern "C" const char* __tsan_default_options() {
    return "halt_on_error=1:abort_on_error=0:ignore_noninstrumented_modules=1:second_deadlock_stack=1";
}
extern "C" const char* __tsan_default_suppressions() {
    return "called_from_lib:libomp.so\n";
}
