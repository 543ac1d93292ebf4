# libFuzzer harness over the C API (fuzz_c_api.c), and the C++ suites on the same instrumented
# library. Needs clang (libFuzzer, ASan, UBSan):
#   cmake -S fuzz -B build/fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#         -DCMAKE_PREFIX_PATH="$(python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
#   cmake --build build/fuzz -j
# The library is built from the top CMakeLists (add_subdirectory), so it is the same target
# the package ships, compiled here with coverage instrumentation and both sanitizers.
cmake_minimum_required(VERSION 3.18)
project(tsr_rt_fuzz C CXX)

if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz harness needs clang (libFuzzer): configure with "
                      "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "
                      "(Debian: apt-get install clang libclang-rt-14-dev)")
endif()

# Optimised, with debug info, and WITHOUT NDEBUG so Eigen's own range/size assertions stay
# on. A build type of our own keeps the top CMakeLists from choosing Release (-DNDEBUG).
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Fuzz)
endif()
set(TSR_FUZZ_FLAGS "-O2 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all")
# Every object (the library and the generated model too) gets coverage instrumentation.
string(APPEND CMAKE_C_FLAGS " ${TSR_FUZZ_FLAGS} -fsanitize=fuzzer-no-link")
string(APPEND CMAKE_CXX_FLAGS " ${TSR_FUZZ_FLAGS} -fsanitize=fuzzer-no-link")

# The C++ suites (tests/cpp) on this same instrumented library, built only when asked for
# (EXCLUDE_FROM_ALL): the campaign tier runs them under the sanitizers without compiling the
# library a second time. Needs doctest (Debian's doctest-dev).
option(TSR_RT_FUZZ_WITH_SUITES "Also the C++ suites, on the instrumented library" ON)
set(TSR_RT_BUILD_TESTS ${TSR_RT_FUZZ_WITH_SUITES} CACHE BOOL "Build the C++ tests (needs doctest)" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. tsr_rt EXCLUDE_FROM_ALL)

add_executable(tsr_rt_fuzz fuzz_c_api.c)
target_link_libraries(tsr_rt_fuzz PRIVATE tsr_rt)
target_compile_options(tsr_rt_fuzz PRIVATE -Wall -Wextra)
target_link_options(tsr_rt_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
# tsr_rt is C++: the C harness links the C++ runtime (the top CMakeLists adds it for C).
set_target_properties(tsr_rt_fuzz PROPERTIES LINKER_LANGUAGE CXX)
