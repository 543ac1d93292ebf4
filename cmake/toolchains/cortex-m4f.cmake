# Cortex-M4F, bare metal (run on qemu-system-arm -M mps2-an386). Its FPU has single precision
# only: every double operation of the controller is soft-float (libgcc's __aeabi_d*) here.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(TSR_RT_BOARD mps2-an386 CACHE STRING "The board support of targets/ (qemu machine)")
set(_tsr_rt_cpu "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_bare_metal.cmake)
