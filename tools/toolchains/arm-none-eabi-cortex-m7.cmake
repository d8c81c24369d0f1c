# Bare-metal Cortex-M7 (double-precision FPU), arm-none-eabi from Debian.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_NM arm-none-eabi-nm)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(cfk_cpu "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${cfk_cpu}")
set(CMAKE_CXX_FLAGS_INIT "${cfk_cpu} -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${cfk_cpu}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=rdimon.specs")
