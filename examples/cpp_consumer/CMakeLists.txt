# A C++ consumer of an installed tsr_rt (the C++ API: tsr_rt::Controller, Eigen types):
#   cmake -S examples/cpp_consumer -B build/cpp_consumer -DCMAKE_PREFIX_PATH=<prefix>
# tsr_rtConfig.cmake finds Eigen the way the library's build did; COMPONENTS cxx makes a
# missing Eigen a configure error instead of a missing header at compile time.
cmake_minimum_required(VERSION 3.18)
project(cpp_consumer LANGUAGES CXX)
find_package(tsr_rt CONFIG REQUIRED COMPONENTS cxx)
add_executable(cpp_consumer main.cpp)
target_link_libraries(cpp_consumer PRIVATE tsr_rt::tsr_rt)
target_compile_features(cpp_consumer PRIVATE cxx_std_17)
