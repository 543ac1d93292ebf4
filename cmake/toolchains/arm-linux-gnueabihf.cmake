# Cortex-A9/A7 class flight computer (e.g. Zynq-7000), Linux, 32-bit hard float (Debian:
# g++-arm-linux-gnueabihf; run under qemu-arm from qemu-user).
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_target_common.cmake)
tsr_rt_linux_target(arm arm-linux-gnueabihf "-mcpu=cortex-a9 -mfpu=vfpv3-d16 -mfloat-abi=hard" qemu-arm)
