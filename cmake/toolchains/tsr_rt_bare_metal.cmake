# Shared by the arm-none-eabi toolchain files: the compilers, newlib, no host programs in
# try_compile (there is no OS to run them), and the flight build's options.
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CMAKE_C_FLAGS_INIT "${_tsr_rt_cpu}")
set(CMAKE_CXX_FLAGS_INIT "${_tsr_rt_cpu}")
# The board support links with its own startup and linker script (targets/board/);
# -nostartfiles leaves newlib's crt0 out, nothing provides _sbrk, so a heap cannot link.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_tsr_rt_cpu} -nostartfiles -Wl,--gc-sections")
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_target_common.cmake)
tsr_rt_target(/usr/lib/arm-none-eabi)
