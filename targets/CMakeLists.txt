# The flight-target programs, a consumer of an installed tsr_rt built with one of
# cmake/toolchains/ (the same toolchain file here):
#   cmake -S targets -B build/pil -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/<target>.cmake \
#         -DCMAKE_PREFIX_PATH=<prefix> -DPIL_SCENARIOS=<dir of pil_*.h>
# One processor-in-the-loop program pil_<name> per scenario header <dir>/pil_<name>.h (written
# by tests/targets.py from a tsr_rt.Scenario). On a bare-metal target each links with the
# board support (board/: startup, semihosting, linker script) and no heap.
cmake_minimum_required(VERSION 3.18)
project(tsr_rt_targets LANGUAGES C CXX)
find_package(tsr_rt CONFIG REQUIRED)

set(PIL_SCENARIOS "" CACHE PATH "Directory of the scenario headers pil_<name>.h")
file(GLOB _scenarios "${PIL_SCENARIOS}/pil_*.h")
if(NOT _scenarios)
  message(FATAL_ERROR "no scenario header pil_<name>.h in PIL_SCENARIOS='${PIL_SCENARIOS}'")
endif()

set(_dir ${CMAKE_CURRENT_SOURCE_DIR})
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_library(tsr_board STATIC board/startup.c)
  target_include_directories(tsr_board PUBLIC board)
  target_compile_options(tsr_board PRIVATE -Wall -Wextra -ffunction-sections)
endif()

foreach(_h IN LISTS _scenarios)
  get_filename_component(_name ${_h} NAME_WE)
  add_executable(${_name} pil/pil.c)
  set_target_properties(${_name} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
  target_compile_definitions(${_name} PRIVATE PIL_SCENARIO="${_h}")
  target_include_directories(${_name} PRIVATE pil ${_dir}/../examples/flight_loop)
  target_compile_options(${_name} PRIVATE -Wall -Wextra -ffunction-sections -fdata-sections)
  # -Map: the sizes of what the image holds, per section (bench targets reads it).
  target_link_options(${_name} PRIVATE -Wl,--gc-sections -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${_name}.map)
  target_link_libraries(${_name} PRIVATE tsr_rt::tsr_rt m)
  if(TARGET tsr_board)
    target_link_options(${_name} PRIVATE -T${_dir}/board/mps2.ld)
    target_link_libraries(${_name} PRIVATE tsr_board)
  endif()
endforeach()
