# A flight-software-style consumer of an installed tsr_rt: cmake -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.18)
project(flight_loop LANGUAGES C CXX)
find_package(tsr_rt CONFIG REQUIRED)
add_executable(flight_loop main.c)
target_link_libraries(flight_loop PRIVATE tsr_rt::tsr_rt m)
set_target_properties(flight_loop PROPERTIES C_STANDARD 99)
