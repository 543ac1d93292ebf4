# Cortex-M7 with a double-precision FPU, bare metal (Debian: gcc-arm-none-eabi,
# libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib; run on qemu-system-arm -M mps2-an500).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)
set(TSR_RT_BOARD mps2-an500 CACHE STRING "The board support of targets/ (qemu machine)")
set(_tsr_rt_cpu "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_bare_metal.cmake)
