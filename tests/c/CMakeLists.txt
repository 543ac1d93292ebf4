# The zero-malloc C consumer (tests/test_c_static_buffer.py): a C program against an installed
# tsr_rt, configured with CMAKE_PREFIX_PATH=<prefix> only. It defines the malloc family itself
# (glibc), so every allocation in the process, the library's and libstdc++'s, is counted.
cmake_minimum_required(VERSION 3.18)
project(tsr_rt_static_buffer LANGUAGES C CXX)
find_package(tsr_rt CONFIG REQUIRED)
add_executable(static_buffer static_buffer.c)
target_link_libraries(static_buffer PRIVATE tsr_rt::tsr_rt m)
set_target_properties(static_buffer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(static_buffer PRIVATE -Wall -Wextra -Wpedantic -Werror)
