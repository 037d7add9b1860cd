# Strict warnings on vcnav's own targets only (third-party headers are SYSTEM includes).
function(vcnav_strict_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Wunused -Wpedantic
                                           # GCC 12 false positives in libstdc++ string code (GCC PR 105329)
                                           $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  if(VCNAV_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Every module library: sources in src/ (globbed), public headers in include/.
function(vcnav_module target dir)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${dir}/src/*.cpp)
  add_library(${target} STATIC ${_srcs})
  target_include_directories(${target} PUBLIC ${dir}/include)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  vcnav_strict_warnings(${target})
endfunction()
