# C consumers against an installed tsr_rt, configured with CMAKE_PREFIX_PATH=<prefix> only: the
# zero-malloc one (tests/test_c_static_buffer.py), and the check of a build on a specialised
# model (fixed_model, tests/test_fixed_model.py). It defines the malloc family itself
# (glibc), so every allocation in the process, the library's and libstdc++'s, is counted.
cmake_minimum_required(VERSION 3.18)
project(tsr_rt_static_buffer LANGUAGES C CXX)
find_package(tsr_rt CONFIG REQUIRED)
add_executable(static_buffer static_buffer.c)
target_link_libraries(static_buffer PRIVATE tsr_rt::tsr_rt m)
set_target_properties(static_buffer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(static_buffer PRIVATE -Wall -Wextra -Wpedantic -Werror)
add_executable(fixed_model fixed_model.c)
target_link_libraries(fixed_model PRIVATE tsr_rt::tsr_rt m)
set_target_properties(fixed_model PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(fixed_model PRIVATE -Wall -Wextra -Wpedantic -Werror)
